// Syllable timings from a real recording and its known text (issue 4, item 4:
// `innermouth plan --audio WAV --text ...`).
//
// Method
//  1. The WAV is read: RIFF/WAVE, PCM (format 1, or WAVE_FORMAT_EXTENSIBLE
//     with the PCM sub-format), 16-bit, mono or stereo (stereo is averaged to
//     mono). The acoustic model wants 16 kHz; other rates from 8 kHz to
//     192 kHz are resampled linearly (box-averaged when downsampling, so
//     44.1/48 kHz input does not alias badly). Anything else is refused.
//  2. The text goes through flite exactly as in syllables_from_text
//     (phonetics/flite_timing.h): flite normalises it into words ("1990" ->
//     "nineteen ninety", "Dr." -> "doctor"), gives each word its syllables and
//     the phones' synthetic durations. flite's words, lowercased, are the word
//     sequence to align, so the syllables and the aligned words always agree.
//  3. pocketsphinx (0.8 / 5prealpha, en-us acoustic model and CMU dictionary
//     under /usr/share/pocketsphinx/model/en-us) decodes the whole recording
//     with a finite-state grammar that accepts exactly that word sequence
//     (optional silences and fillers between words, alternate dictionary
//     pronunciations allowed): a forced alignment. A word missing from the
//     CMU dictionary is added with flite's phones for it (flite's phone set
//     is the dictionary's, lowercase and without stress). The recogniser's
//     word segments give each word's [start, end) at 100 frames/s.
//  4. Each word's flite syllables are placed inside its aligned span in
//     proportion to their synthetic start times within the word: a syllable
//     starting a fraction r through the word in flite's timing starts at
//     start + r * (end - start). frame = round(t * fps); frames strictly
//     ascending (a syllable that would share the previous frame moves to the
//     next one). SyllableLine::text is the same as syllables_from_text(text)
//     gives (same flite analysis); SyllableLine::line is the 1-based position.
//
// Limits
//  - Alignment is at word level only; syllable boundaries inside a word are
//    flite's predicted proportions, not measured. Expect word starts within a
//    few centiseconds on clean read speech, syllable starts inside long words
//    less exact.
//  - English only (the en-us model); the text must be what is said. A text
//    far from the speech fails ("could not align"), but a wrong word in an
//    otherwise right text is force-fitted onto whatever is said there (a
//    forced alignment always finds a path): there is no confidence check
//    beyond "all words found".
//  - The model files are looked for at the Debian paths above; the
//    environment variable INNERMOUTH_PS_MODEL_DIR overrides the directory
//    (it must contain en-us/ and cmudict-en-us.dict).
//  - The decoder is loaded once (about a quarter of a second: model and the
//    130k-word dictionary) and reused; calls are serialised by a mutex. The
//    flite pass uses its own mutex, not flite_timing's, so running this
//    concurrently with syllables_from_text relies on flite's voice being
//    read-only during analysis.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "phonetics/syllables.h"

namespace im::phon {

// The syllables of `text` as spoken in `wav`, frames at `fps`.
// Errors (InputError), all naming the file: "WAV: cannot open", a short or
// malformed RIFF ("WAV: FIELD: expected ..."), a non-PCM / non-16-bit /
// more than 2 channels / unsupported rate format, a data chunk running past
// the end of the file (truncated), no samples; empty text -> "--text: ...";
// fps <= 0 -> "--fps: ..."; "WAV: could not align the text to the recording
// (N of M words found)" when the decode does not reach every word.
std::vector<SyllableLine> syllables_from_audio(const std::filesystem::path& wav, const std::string& text,
                                               double fps);

// One aligned word (for tests and diagnostics): the word as aligned and its
// [start_s, end_s) in the recording.
struct AlignedWord {
  std::string word;
  double start_s = 0.0;
  double end_s = 0.0;
};
// The word alignment step alone (steps 1-3 above); same errors.
std::vector<AlignedWord> align_words(const std::filesystem::path& wav, const std::string& text);

// Reads the WAV as 16 kHz mono 16-bit samples (step 1 above); `rate_in`,
// when given, receives the file's own sample rate. Same WAV errors.
std::vector<std::int16_t> read_wav_16k(const std::filesystem::path& wav, int* rate_in = nullptr);

}  // namespace im::phon
