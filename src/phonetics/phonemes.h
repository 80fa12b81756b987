// The phoneme inventory of the tongue planner (paper 5.2, Tables 1 and 2;
// method.md "Tongue (paper 5.2)") and the tokeniser of a syllable's text.
//
// Visibility class (1 = the tongue shows from the front, 0 = hidden):
//   vowels      e 1 (front vowel); i 0 (front, close); a o u 0 (back vowels)
//   consonants  bilabial p b m 0, labio-dental f v 0, dental θ ð 1,
//               alveolar t d s z n l 1, palato-alveolar tʃ dʒ ʃ ʒ r 1,
//               palatal j 1, velar k g ŋ 0, glottal h 0,
//               w 0, counted as bilabial (the labio-velar approximant: rounded
//               lips, tongue back; so "we" is C(pe), "wa" is D).
//
// Spellings (docs/formats.md "Syllable file" has the table). Each phoneme has
// its IPA letter as the paper writes it and an ASCII spelling:
//   th = θ, dh = ð, sh = ʃ, zh = ʒ, ch = tʃ, jh = dʒ, ng = ŋ, y = j (palatal);
//   the other letters are the same in both (a e i o u p b m w f v t d s z n l
//   r j k g h). IPA and ASCII may be mixed in one syllable.
// Aliases (the nearest phoneme of the same class; the same mapping as
// textgrid.h's table): ɛ æ -> e; ə ʌ ɑ ɐ -> a; ɔ ɒ -> o; ɪ ɨ -> i; ʊ ʉ -> u;
// ɜ ɝ ɚ -> a r (two phonemes); ʧ -> tʃ; ʤ -> dʒ; ɹ ɻ -> r; ɡ ɟ -> g; ɾ -> t;
// ɫ ʎ -> l; ɲ -> n; ɱ -> m; ʔ ç -> h; ʍ -> w; ʋ -> v; the paper's stressed
// vowels á é í ó ú -> a e i o u.
// Ignored marks: stress ˈ ˌ, length ː ˑ, ʰ ʷ ʲ, combining marks U+0300..U+036F
// (acute, dental, syllabic, nasal, tie, ...), and '.', which separates
// phonemes where the greedy reading would join them ("t.h" is t h, "n.g" is
// n g). ASCII letters are case-insensitive ("TE" = "te").
// Tokenising is greedy, longest spelling first: "th" is θ, "ng" is ŋ,
// "tʃ" is one phoneme.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace im::phon {

enum class Phoneme : uint8_t {
  // vowels
  kA, kE, kI, kO, kU,
  // consonants
  kP, kB, kM, kW, kF, kV, kTh, kDh, kT, kD, kS, kZ, kN, kL, kCh, kJh, kSh, kZh, kR, kJ, kK, kG, kNg, kH,
};
inline constexpr int kPhonemeCount = 29;

// Place of articulation (Tables 1 and 2).
enum class Place : uint8_t {
  kFrontVowel,      // e (1), i (0)
  kBackVowel,       // a o u (0)
  kBilabial,        // p b m w (0)
  kLabioDental,     // f v (0)
  kDental,          // θ ð (1)
  kAlveolar,        // t d s z n l (1)
  kPalatoAlveolar,  // tʃ dʒ ʃ ʒ r (1)
  kPalatal,         // j (1)
  kVelar,           // k g ŋ (0)
  kGlottal,         // h (0)
};
std::string_view place_name(Place p);  // "front vowel", "alveolar", ...

struct PhonemeInfo {
  Phoneme phoneme;
  bool vowel;
  Place place;
  bool visible;            // the class of Tables 1-2: true = 1
  std::string_view ipa;    // "θ", "tʃ" (UTF-8)
  std::string_view ascii;  // "th", "ch"
};
const PhonemeInfo& phoneme_info(Phoneme p);
inline bool is_vowel(Phoneme p) { return phoneme_info(p).vowel; }
inline bool is_visible(Phoneme p) { return phoneme_info(p).visible; }
inline Place place_of(Phoneme p) { return phoneme_info(p).place; }
// All phonemes, in enum order.
std::span<const PhonemeInfo> all_phonemes();

struct PhonemeParse {
  std::vector<Phoneme> phonemes;
  std::vector<uint32_t> offsets;  // byte offset in the text where each phoneme's spelling starts
  bool ok = true;
  // When !ok: the first character that starts no known spelling.
  size_t error_byte = 0;    // its byte offset in the text
  int error_column = 0;     // its 1-based character (code point) column in the text
  std::string error_text;   // the character itself (UTF-8; "\\xNN" for an invalid byte)
};
// Tokenises one syllable (UTF-8; greedy longest match, see above). An empty
// or marks-only text gives ok with no phonemes.
PhonemeParse parse_syllable_phonemes(std::string_view text);

// The ASCII spelling of a phoneme sequence ("strɛŋθ" -> "strength").
std::string ascii_spelling(std::span<const Phoneme> ps);

// A syllable with its start frame and phonemes: what the planner reads.
// text "_" is a pause (silence: no phonemes, no tongue; docs/formats.md).
struct ParsedSyllable {
  std::string text;   // UTF-8 as written
  int frame = 0;      // first frame
  int line = 0;       // 1-based line in its file (0: not from a file)
  bool pause = false;
  std::vector<Phoneme> phonemes;  // empty iff pause
  std::vector<uint32_t> offsets;  // byte offset of each phoneme in text (may be empty: then
                                  // the planner spells units in ASCII)
};
inline constexpr std::string_view kPauseText = "_";

// Tokenises `text` into a ParsedSyllable; throws InputError
// "CONTEXT: syllable "x": unknown phoneme "q" at character N (expected ...)"
// or "CONTEXT: syllable "x" has no phonemes" (CONTEXT is `context`, e.g.
// "s.txt:3"; omitted when empty).
ParsedSyllable make_syllable(std::string text, int frame, int line = 0, const std::string& context = "");

// What a phoneme error message says is expected (the spelling list).
std::string_view expected_phonemes_hint();

}  // namespace im::phon
