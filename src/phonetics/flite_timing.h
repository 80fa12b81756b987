// Syllable timings from plain text through flite (issue 4): a user with only
// a sentence gets the paper's syllable list ("te: 79") without a recording.
//
// flite (libflite 2.2, the cmu_us_kal diphone voice) tokenizes the text,
// looks the words up in the CMU lexicon (letter-to-sound rules for unknown
// words), syllabifies them and predicts phone durations (CART duration model,
// no waveform is synthesized). Each flite syllable becomes one SyllableLine:
// its text is its phones in the project's ASCII spelling (the table in
// phonetics/textgrid.h; flite's phones are lowercase ARPAbet, "pau" is a
// pause), its frame round((start_s + start of its first phone) * fps).
// flite puts a pause of about 0.22 s before the first word, so the first
// syllable starts near frame 7 at 30 fps. Frames are strictly ascending (a
// syllable that would share the previous one's frame moves to the next
// frame). SyllableLine::line is the syllable's 1-based position.
//
// "I take a yellow book and" gives ai teik a ye lou buk end (the paper's
// transcription, with "ye" for its "je": y is the ASCII of the palatal /j/).
//
// Thread-safe: flite is initialised once (std::call_once); its synthesis
// state is global, so calls are serialised by a mutex.
#pragma once
#include <string>
#include <vector>

#include "phonetics/syllables.h"

namespace im::phon {

// Errors (InputError): empty text or text without words -> "--text: ...";
// fps <= 0 -> "--fps: ..."; start_s < 0 -> "--start: ...".
std::vector<SyllableLine> syllables_from_text(const std::string& text, double fps, double start_s = 0.0);

// flite's analysis of `text` down to words: each word (lowercased, as flite
// normalised it: numbers and abbreviations expanded) with its syllables (the
// ASCII spelling, start times) and its phones in the CMU dictionary's
// upper-case ARPAbet (flite's "ax" written AH), for the audio alignment.
// InputError "--text: ..." for empty text or text without words.
struct FliteSyllable {
  std::string text;  // project ASCII spelling
  double begin_s = 0.0;
};
struct FliteWord {
  std::string word;    // lowercased flite word name
  std::string phones;  // "HH IY" (the dictionary's phone set), for words missing from the dictionary
  std::vector<FliteSyllable> syls;
  double begin_s = 0.0, end_s = 0.0;
};

std::vector<FliteWord> flite_words(const std::string& text);

}  // namespace im::phon
