// The tongue planner (paper 5.2.1-5.2.2; method.md "Tongue (paper 5.2)"):
// timed syllables -> units -> Table 4 combinations -> for every animation
// frame the tongue image to show (or none). Linear in syllables + frames.
//
// THE RULES (tests/test_planner.cpp checks each).
// 1. Time. Syllable k occupies frames [frame_k, frame_{k+1}); the last one
//    runs to the animation's end `frames`. Frames before the first syllable
//    show no tongue. A pause "_" is silence: no tongue on its frames, and no
//    transition crosses it (rule 6).
// 2. Units (Table 3 and the consonant-cluster rule). A syllable's phonemes
//    split into vowel runs ("ei", "ou" are one run) and consonant runs. Each
//    vowel run gives a CORE: the run's first vowel plus the one consonant
//    just before it, if any ("te" of "teik", "re" of "strɛŋθ"). Everything
//    else is invisible: the other consonants of an onset cluster ("st"),
//    the rest of the vowel run and the coda ("ik" of "teik", "ŋθ"), a
//    syllable without a vowel ("nd"). Maximal runs of invisible phonemes
//    and D cores within a syllable are one D unit. So "strɛŋθ" is
//    [D "st", A(re) "rɛ", D "ŋθ"], "teik" [A(te) "te", D "ik"],
//    "lou" [B(ta) "lo", D "u"], "buk" [D], "ai" [D].
// 3. Core patterns (consonant class, vowel class; Tables 1-2):
//    (-, 1) A(e); (1, 1) A by the consonant's place: dental A(θe), alveolar
//    A(te), palato-alveolar A(re), palatal A(je); (1, 0) B(θa|ta|ra|ja);
//    (0, 1) C by place: bilabial (and w) C(pe), labio-dental C(fe), velar
//    C(ke), glottal C(he); (-, 0) and (0, 0) D. A syllable's class/pattern
//    is that of its first non-D unit (D when none; a pause is D).
// 4. Unit frames. A syllable of L frames and T phonemes: each D unit of n
//    phonemes gets floor(L n / T) frames; the non-D units share the rest R
//    (>= 1) in proportion to their phoneme counts (cumulative floor); units
//    follow in order. Units with 0 frames are dropped from scheduling.
//    Visible frames of a unit: A all its frames; B (tongue visible then
//    hidden) its first ceil(L/2) frames; C (hidden then visible) its last
//    ceil(L/2) frames; D none. A frame is VISIBLE iff it is a visible frame
//    of some unit; exactly these frames get part "peak".
// 5. Segmentation (Table 4). The visible frames form chains: consecutive
//    units (with frames) stay in one chain iff the first ends visible (A, C)
//    and the next starts visible (A, B). A chain is [C] A* [B]. A chain with
//    two or more A is cut before each A after the first (UNCOVERED-SEQUENCE
//    RULE: "C A A B" -> C-A-D, D-A-B; "A A" -> D-A-D, D-A-D; the two
//    combinations meet with no invisible frame between them, images jump
//    from one peak to the next). Each chain is one combination: first term C
//    if the chain starts with a C unit, else D; the A, if any; last term B
//    if the chain ends with a B unit, else D. Every chain is thus in Table 4
//    (C-B|D, C-A-B|D, D-B, D-A-B|D). So "C C" is C-D, C-D (the second C's
//    hidden start is the join), "B A" is D-B, D-A-D, an utterance starting
//    visible (A or B first) gets a D first term with no frames before it.
// 6. Transitions. Between two chains lies an invisible STRETCH (frames that
//    are neither visible nor pause; B's hidden end, D units, C's hidden
//    start). A stretch of G frames shared by two combinations (no pause
//    inside, combinations on both sides) gives its first floor(G/2) frames
//    to the earlier one's "out" and the rest to the later one's "in". A
//    stretch with a combination on one side only (utterance start/end, or a
//    pause on the other side) gives the ceil(G/2) frames next to that
//    combination; the far frames show no tongue. So in = the leading
//    invisible term's last part, peak = the visible frames, out = the
//    trailing term's first part; a combination's frames are contiguous
//    [first_frame, last_frame] and combinations never overlap.
// 7. Time scaling. A part (in / peak / out) of n images on len frames shows,
//    on its i-th frame (0-based), image floor((2i+1) n / (2 len)) of the part
//    (centre sampling: stretched when len > n, squeezed when len < n; a part
//    with 0 frames is skipped). Plan frame `image` is 0-based over the set's
//    in + peak + out images; `part_image` within the part.
// 8. Texts of the terms (the paper's groups "[ai, te, ik a]"): a D lead is
//    the D units of its stretch, preceded by the B unit whose hidden end
//    starts it; a B trail is the B unit and the D units after it; a D trail
//    the D units after the chain; C and A terms are their unit. Units of one
//    syllable are written together, syllables apart: "lou buk".
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "phonetics/combinations.h"
#include "phonetics/phonemes.h"

namespace im::phon {

// Images per part of each combination's tongue set.
struct SetShapes {
  // [combination index][0 in, 1 peak, 2 out]; 0 = the set is missing.
  std::array<std::array<int, 3>, kCombinationCount> parts{};
};
SetShapes uniform_shapes(int in, int peak, int out);

enum class FramePart : uint8_t { kNone, kIn, kPeak, kOut };
const char* frame_part_name(FramePart p);  // "none", "in", "peak", "out"

struct PlanUnit {
  std::string text;   // its part of the syllable's text ("te", "ik")
  Pattern pattern = Pattern::kD;
  int syllable = 0;   // index in Plan::syllables
  int first_phoneme = 0, phoneme_count = 0;
  int first_frame = 0, end_frame = 0;        // [first, end)
  int visible_first = 0, visible_end = 0;    // visible frames [first, end) (empty for D)
  bool pause = false;
};

struct PlanSyllable {
  std::string text;
  int frame = 0, end_frame = 0;  // [frame, end_frame)
  int line = 0;
  char cls = 'D';                // 'A'..'D' of `pattern`
  Pattern pattern = Pattern::kD;
  bool pause = false;
  int first_unit = 0, unit_count = 0;  // in Plan::units
};

struct PlanCombination {
  std::string name;  // "D-A(te)-D"
  int index = 0;     // in all_combinations() (the tongue set c000..c148)
  int first_unit = 0, last_unit = 0;  // the chain's visible units (inclusive, Plan::units)
  // in [in_first, peak_first), peak [peak_first, out_first), out [out_first, end).
  int in_first = 0, peak_first = 0, out_first = 0, end = 0;
  int first_frame() const { return in_first; }
  int last_frame() const { return end - 1; }
  std::vector<std::string> terms;  // 2 or 3 texts, one per pattern (rule 8)
};

struct PlanFrame {
  int frame = 0;
  int combination = -1;  // position in Plan::combinations, -1: no tongue
  int image = -1;        // 0-based over in + peak + out of the set, -1: none
  int part_image = -1;   // 0-based within the part
  FramePart part = FramePart::kNone;
};

struct Plan {
  int frame_count = 0;
  std::vector<PlanSyllable> syllables;
  std::vector<PlanUnit> units;
  std::vector<PlanCombination> combinations;
  std::vector<PlanFrame> frames;  // exactly frame_count entries, frame i at [i]
};

// Plans the tongue. Syllables ascend strictly, frames within [0, frames);
// frames >= 1. Throws InputError for syllables out of order or range, and
// for a combination the plan needs whose set has a part with 0 images in
// `shapes` (a missing set).
Plan plan_tongue(const std::vector<ParsedSyllable>& syl, int frames, const SetShapes& shapes);

// {"frame_count", "syllables": [{"text", "frame", "end_frame", "line", "class", "pattern",
//   "units": [{"text", "pattern", "first_frame", "end_frame"}]}],
//  "combinations": [{"name", "set", "first_frame", "last_frame", "in": [a, b), "peak", "out",
//   "terms"}],
//  "frames": [{"frame", "combination" (name or null), "combination_no" (position or null),
//   "set" (or null), "image" (or null), "part_image" (or null), "part"}]}
// One line per frame entry; UTF-8.
std::string plan_to_json(const Plan& p);
// A readable table: syllables with units, combinations with their frames,
// then the frames (runs of no-tongue frames collapsed to one line).
std::string plan_to_table(const Plan& p);

}  // namespace im::phon
