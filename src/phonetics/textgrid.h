// Syllable timings from a Praat TextGrid (issue 4, "timings from text and
// audio"): the phone tier of a forced alignment, as the Montreal Forced
// Aligner (MFA) writes it, becomes the paper's syllable list ("te: 79").
//
// Files. Praat's "ooTextFile" text formats, long ("xmin = 0", "item [1]:",
// "intervals [1]:", "text = \"...\"") and short (the same values, one per
// line, without labels). Both are read as one stream of values (numbers,
// "strings" with "" for a quote, <exists>/<absent> flags); labels before "="
// are checked against what is expected where present, "[n]" indices and
// "!" comments are skipped. Encodings: UTF-8 (with or without BOM) and UTF-16
// LE/BE with BOM (converted to UTF-8). IntervalTiers and TextTiers are read;
// only IntervalTiers are used.
//
// Tiers. The phone tier is the one named by the caller, else the one named
// "phones" (case-insensitive; MFA's multi-speaker "SPEAKER - phones" too),
// else the only IntervalTier. The word tier ("words" / "SPEAKER - words"),
// when present, gives the word boundaries: a phone belongs to the word
// interval that contains its midpoint. Without a word tier, a word is a run
// of phones between silences.
//
// Syllables. Within a word (a run of non-silent phones of the same word
// interval): a vowel nucleus with the consonants before it (after the
// previous vowel of the word) is a syllable; consonants after the word's last
// vowel join the last syllable; a word without a vowel is one consonant-only
// syllable (the paper's "nd"). So "yellow" Y EH1 L OW0 -> "ye" "lou" and
// "take" T EY1 K -> "teik". A syllable's text is its phones' ASCII spellings
// joined; its frame is round(xmin of its first phone * fps). Frames are made
// strictly ascending: a syllable whose frame is <= the previous syllable's
// (two syllables starting within one frame) is moved to the previous frame
// + 1 (later ones move along only if they would collide in turn).
// SyllableLine::line is the file line of the first phone's interval text.
//
// Silence: an empty interval, or (case-insensitive) "sil", "sp", "spn"
// (MFA's spoken noise / unknown word), "pau", "h#", "brth", "<eps>", "<sil>".
//
// THE ASCII SPELLING (the project's phoneme spelling; the planner parses it).
//   ASCII  IPA                  ARPAbet (stress digits 0/1/2 ignored)
//   Vowels
//   a      ɑ ɑː a ʌ ə ɐ          AA AH AX          ("a", "but", schwa)
//   e      ɛ ɛː æ e eː           EH AE             (the paper writes "and" "end")
//   i      ɪ i iː ɨ              IH IY IX
//   o      ɔ ɔː ɒ ɒː o oː        AO
//   u      ʊ u uː ʉ ʉː           UH UW UX
//   ar     ɝ ɚ ɜ ɜː ɝː           ER AXR
//   ai     aɪ aj                 AY
//   au     aʊ aw                 AW
//   ei     eɪ ej                 EY                (the paper's "teik")
//   ou     oʊ ow əʊ əw           OW                ("yellow" -> "ye" "lou")
//   oi     ɔɪ ɔj oɪ              OY
//   (British centring diphthongs keep their first part: ɪə -> i, ɛə eə -> e,
//    ʊə -> u.)
//   Consonants
//   p b m f v                    P B M F V
//   th     θ                     TH
//   dh     ð                     DH
//   t d s z n l                  T D S Z N L
//   ch     tʃ ʧ                  CH
//   jh     dʒ ʤ                  JH
//   sh     ʃ                     SH
//   zh     ʒ                     ZH
//   r      ɹ r ɻ                 R
//   y      j (the palatal)       Y
//   k g    k g ɡ                 K G
//   ng     ŋ                     NG
//   h      h                     HH HV
//   w      w ʍ                   W WH
//   Allophones and extended sets, mapped to the nearest phoneme of the same
//   place (so the same visibility class, method.md Table 2):
//   t      ɾ ɾ̃ (flap), ARPAbet DX     n   ɲ, ARPAbet NX, EN (syllabic n)
//   l      ɫ ʎ, ARPAbet EL            m   ɱ, ARPAbet EM
//   k      c (palatal k of MFA)       g   ɟ
//   h      ʔ ç x, ARPAbet Q (glottal stop: glottal, invisible, like /h/)
//   v      ʋ
//   IPA modifiers are ignored: aspiration ʰ, labialisation ʷ, palatalisation ʲ,
//   length ː ˑ, dental ̪, syllabic ̩ (a syllabic consonant is a consonant:
//   "button" ... n̩ joins the syllable before it), nasal ̃, stress ˈ ˌ, tie ͡.
//
// Joining phones into a syllable's text could read two ways: "t"+"h" would
// read as "th" (θ) and "n"+"g" as "ng" (ŋ), since the syllable reader
// (phonetics/phonemes.h) is greedy. Where a phone ending in t, d, s or z is
// followed by one starting with h, or n by one starting with g, a '.' is put
// between them (the reader's separator): D HH -> "d.h", N G -> "n.g".
//
// Errors are InputError, one line: "FILE:LINE: what was expected" for a
// malformed file, an unknown phone (named, with its line), an interval that
// goes backward (xmax < xmin) or overlaps the one before; "FILE: tier: ..."
// when no phone tier can be chosen or it has no phones.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "phonetics/syllables.h"

namespace im::phon {

struct TextGridInterval {
  double xmin = 0.0, xmax = 0.0;
  std::string text;  // UTF-8
  int line = 0;      // line of the text value
};

struct TextGridTier {
  std::string name;
  bool interval_tier = true;  // false: a TextTier (points: xmin == xmax)
  double xmin = 0.0, xmax = 0.0;
  std::vector<TextGridInterval> intervals;  // or points
  int line = 0;  // line of the class value
};

struct TextGrid {
  double xmin = 0.0, xmax = 0.0;
  std::vector<TextGridTier> tiers;
};

// Parses a TextGrid's bytes (any of the encodings above); `name` is used in
// messages. Intervals of an IntervalTier are checked: xmin <= xmax, and each
// starts at or after the previous one's end (gaps are allowed).
TextGrid parse_textgrid(const std::string& bytes, const std::string& name);
TextGrid load_textgrid(const std::filesystem::path& path);

enum class PhoneKind { Silence, Vowel, Consonant };
struct AsciiPhone {
  std::string ascii;  // "" for silence
  PhoneKind kind = PhoneKind::Silence;
};

// One phone label (ARPAbet of any case with optional stress digit, or IPA as
// MFA writes it, or a silence label) in the ASCII spelling; nullopt when the
// label is none of these.
std::optional<AsciiPhone> map_phone(std::string_view label);

// The syllables of a TextGrid's phone tier (see above). `tier_name` picks the
// phone tier by name ("" = automatic); `tier_used`, when given, receives the
// chosen tier's name. fps > 0.
std::vector<SyllableLine> syllables_from_textgrid(const std::filesystem::path& path, double fps,
                                                  std::string* tier_used = nullptr,
                                                  const std::string& tier_name = "");
std::vector<SyllableLine> syllables_from_textgrid_text(const std::string& bytes, const std::string& name,
                                                       double fps, std::string* tier_used = nullptr,
                                                       const std::string& tier_name = "");

// Appends one phone's ASCII spelling to a syllable's text, with the '.'
// separator where the join would read as a digraph (above).
void append_phone(std::string& syllable, std::string_view ascii);

// Shared with flite_timing: syllables from timed phones, one entry per phone.
struct TimedPhone {
  std::string ascii;
  PhoneKind kind = PhoneKind::Consonant;
  double start_s = 0.0;
  int word = 0;  // phones of one word share the id (consecutive)
  int line = 0;
};
// Groups into syllables by the rule above, frames strictly ascending.
// `name` names the source in errors (a frame past INT range).
std::vector<SyllableLine> group_syllables(const std::vector<TimedPhone>& phones, double fps,
                                          const std::string& name);

}  // namespace im::phon
