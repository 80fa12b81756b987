// Tongue movement patterns and the 149 phoneme combinations of the tongue set
// database (paper 5.2.1, Tables 3 and 4; method.md "Tongue (paper 5.2)").
//
// A pattern is a syllable's tongue movement class (A 1->1, B 1->0, C 0->1,
// D 0->0) with a representative syllable of its place of articulation:
//   A(e), A(θe), A(te), A(re), A(je); B(θa), B(ta), B(ra), B(ja);
//   C(pe), C(fe), C(ke), C(he); D          (θ is UTF-8, U+03B8)
// A combination joins its patterns with "-": "C(pe)-A(te)-B(ta)", "D-A(je)-D".
//
// all_combinations() lists the 149 combinations of Table 4 in this fixed
// order (the tongue database numbers its directories c000..c148 by it):
//   [C, B|D]     indices   0..19   (4 x 5)
//   [C, A, B|D]  indices  20..119  (4 x 5 x 5)
//   [D, B]       indices 120..123  (4)
//   [D, A, B|D]  indices 124..148  (5 x 5)
// Within a group the first pattern varies slowest; C runs pe, fe, ke, he; A
// runs e, θe, te, re, je; "B|D" runs B(θa), B(ta), B(ra), B(ja), D (the
// order of the Pattern enum). So index = group base + lexicographic rank.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace im::phon {

// The four visibility classes of Table 3 (start -> end visibility).
enum class TongueClass : uint8_t { A, B, C, D };

// 'A', 'B', 'C' or 'D'.
char class_letter(TongueClass c);
// Tongue visible at the start / at the end of a syllable of this class.
bool starts_visible(TongueClass c);  // A, B
bool ends_visible(TongueClass c);    // A, C

// The 14 patterns, in the order the combinations are enumerated.
enum class Pattern : uint8_t {
  kAe, kAthe, kAte, kAre, kAje,  // A: front vowel; dental, alveolar, palato-alveolar, palatal + front vowel
  kBtha, kBta, kBra, kBja,       // B: dental, alveolar, palato-alveolar, palatal + back vowel
  kCpe, kCfe, kCke, kChe,        // C: bilabial, labio-dental, velar, glottal + front vowel
  kD,                            // D: tongue invisible throughout
};
inline constexpr int kPatternCount = 14;

struct PatternInfo {
  Pattern pattern;
  TongueClass cls;
  std::string_view name;      // "A(θe)", "D" (UTF-8)
  std::string_view syllable;  // representative syllable without the class: "θe", "" for D
  std::string_view place;     // "front vowel", "dental", "alveolar", ..., "invisible" for D
};

const PatternInfo& pattern_info(Pattern p);
inline std::string_view pattern_name(Pattern p) { return pattern_info(p).name; }
inline TongueClass pattern_class(Pattern p) { return pattern_info(p).cls; }
// A pattern with the tongue visible at some point (A, B, C; not D): it has
// peak images in a set.
inline bool pattern_visible(Pattern p) { return pattern_class(p) != TongueClass::D; }
// The exact name ("A(te)", "D"); nullopt if it is not one of the 14.
std::optional<Pattern> parse_pattern(std::string_view name);
// The patterns of one class in enumeration order (A: 5, B: 4, C: 4, D: 1).
std::span<const Pattern> patterns_of(TongueClass c);

// The four groups of Table 4, in enumeration order.
enum class CombinationGroup : uint8_t { kCBD, kCABD, kDB, kDABD };

struct Combination {
  int index = 0;                  // position in all_combinations()
  CombinationGroup group{};
  std::string name;               // patterns joined with "-"
  std::vector<Pattern> patterns;  // 2 or 3: first is C or D, last B or D, an optional A between
  // Patterns whose tongue is visible (the set's peak has images for each).
  int visible_count() const;
};

inline constexpr int kCombinationCount = 149;
inline constexpr int kGroupBase[4] = {0, 20, 120, 124};  // first index of each group
inline constexpr int kGroupSize[4] = {20, 100, 4, 25};

// The 149 combinations in the order documented above. Built once, thread-safe.
const std::vector<Combination>& all_combinations();

// Index in all_combinations() of an exact name (UTF-8), or -1.
int combination_index(std::string_view name);
// Index of a pattern sequence, or -1 if Table 4 does not list it.
int combination_index(std::span<const Pattern> patterns);
// The patterns joined with "-" (for any sequence, listed or not).
std::string join_patterns(std::span<const Pattern> patterns);

// Why a name is not a combination, for error messages: names the part that
// is not one of the 14 patterns, or says which rule the sequence breaks.
// Empty if `name` is a valid combination.
std::string explain_unknown_combination(std::string_view name);

}  // namespace im::phon
