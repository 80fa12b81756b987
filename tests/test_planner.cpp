// The phoneme inventory and tokeniser (src/phonetics/phonemes.h) and the
// tongue planner (src/phonetics/planner.h): the paper's examples, the rules
// documented at the top of planner.h, and invariants on random scripts.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "phonetics/syllables.h"
#include "phonetics/combinations.h"
#include "phonetics/phonemes.h"
#include "phonetics/planner.h"
#include "synth/sentence.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"

using namespace im::phon;

namespace {

std::vector<Phoneme> phon(const std::string& s) {
  const PhonemeParse p = parse_syllable_phonemes(s);
  EXPECT_TRUE(p.ok) << s << ": bad at column " << p.error_column;
  return p.phonemes;
}

std::string spelled(const std::string& s) { return ascii_spelling(phon(s)); }

// Syllables from "text@frame" pairs.
std::vector<ParsedSyllable> syls(const std::vector<std::pair<std::string, int>>& v) {
  std::vector<ParsedSyllable> out;
  for (const auto& [t, f] : v) out.push_back(make_syllable(t, f));
  return out;
}

std::vector<std::string> names(const Plan& p) {
  std::vector<std::string> n;
  for (const auto& c : p.combinations) n.push_back(c.name);
  return n;
}

std::string pattern_of(const std::string& syllable) {
  const Plan p = plan_tongue(syls({{syllable, 0}}), 10, uniform_shapes(1, 1, 1));
  return std::string(pattern_name(p.syllables[0].pattern));
}

std::vector<std::string> unit_patterns(const Plan& p, int syllable) {
  std::vector<std::string> v;
  const PlanSyllable& s = p.syllables[size_t(syllable)];
  for (int i = 0; i < s.unit_count; ++i) v.emplace_back(pattern_name(p.units[size_t(s.first_unit + i)].pattern));
  return v;
}

std::vector<ParsedSyllable> demo() {
  std::vector<ParsedSyllable> v;
  for (const auto& s : im::synth::demo_sentence()) v.push_back(make_syllable(s.text, s.frame));
  return v;
}

// Visible frames computed from the units (planner.h rule 4), independently
// of the combinations.
std::vector<char> visible_frames(const Plan& p) {
  std::vector<char> vis(size_t(p.frame_count), 0);
  for (const PlanUnit& u : p.units) {
    const int len = u.end_frame - u.first_frame, half = (len + 1) / 2;
    int a = 0, b = 0;
    switch (pattern_class(u.pattern)) {
      case TongueClass::A: a = u.first_frame, b = u.end_frame; break;
      case TongueClass::B: a = u.first_frame, b = u.first_frame + half; break;
      case TongueClass::C: a = u.end_frame - half, b = u.end_frame; break;
      case TongueClass::D: break;
    }
    for (int f = a; f < b; ++f) vis[size_t(f)] = 1;
  }
  return vis;
}

// Every invariant of planner.h on one plan.
void check_invariants(const std::vector<ParsedSyllable>& in, const Plan& p, const SetShapes& sh) {
  const int N = p.frame_count;
  ASSERT_EQ(p.frames.size(), size_t(N));
  for (int f = 0; f < N; ++f) ASSERT_EQ(p.frames[size_t(f)].frame, f);
  // Syllables and units tile [first syllable, N) in order.
  ASSERT_EQ(p.syllables.size(), in.size());
  int expect = in.empty() ? N : in[0].frame;
  int unit = 0;
  for (size_t k = 0; k < p.syllables.size(); ++k) {
    const PlanSyllable& s = p.syllables[k];
    ASSERT_EQ(s.frame, expect);
    ASSERT_EQ(s.frame, in[k].frame);
    ASSERT_GT(s.end_frame, s.frame);
    ASSERT_EQ(s.first_unit, unit);
    ASSERT_GE(s.unit_count, 1);
    int f = s.frame;
    bool has_visible_unit = false;
    for (int i = 0; i < s.unit_count; ++i) {
      const PlanUnit& u = p.units[size_t(unit + i)];
      ASSERT_EQ(u.first_frame, f);
      ASSERT_GE(u.end_frame, u.first_frame);
      f = u.end_frame;
      if (u.pattern != Pattern::kD) has_visible_unit = true;
      if (i > 0) {
        ASSERT_FALSE(u.pattern == Pattern::kD && p.units[size_t(unit + i - 1)].pattern == Pattern::kD);
      }
    }
    // A syllable with one core: the core gets >= 1 frame.
    int cores = 0;
    for (int i = 0; i < s.unit_count; ++i) cores += p.units[size_t(unit + i)].pattern != Pattern::kD;
    if (cores == 1)
      for (int i = 0; i < s.unit_count; ++i)
        if (p.units[size_t(unit + i)].pattern != Pattern::kD) {
          ASSERT_GT(p.units[size_t(unit + i)].end_frame, p.units[size_t(unit + i)].first_frame);
        }
    ASSERT_EQ(f, s.end_frame);
    ASSERT_EQ(s.pattern != Pattern::kD, has_visible_unit);
    unit += s.unit_count;
    expect = s.end_frame;
  }
  ASSERT_EQ(expect, N);
  ASSERT_EQ(unit, int(p.units.size()));

  const std::vector<char> vis = visible_frames(p);
  std::vector<char> pause(size_t(N), 0);
  for (const PlanUnit& u : p.units)
    if (u.pause)
      for (int f = u.first_frame; f < u.end_frame; ++f) pause[size_t(f)] = 1;

  // Combinations: Table 4 shape, contiguous non-overlapping frames.
  int prev_end = 0;
  for (size_t k = 0; k < p.combinations.size(); ++k) {
    const PlanCombination& c = p.combinations[k];
    ASSERT_GE(c.index, 0);
    ASSERT_LT(c.index, kCombinationCount);
    const Combination& tc = all_combinations()[size_t(c.index)];
    ASSERT_EQ(c.name, tc.name);
    const TongueClass first = pattern_class(tc.patterns.front()), last = pattern_class(tc.patterns.back());
    ASSERT_TRUE(first == TongueClass::C || first == TongueClass::D) << c.name;
    ASSERT_TRUE(last == TongueClass::B || last == TongueClass::D) << c.name;
    ASSERT_EQ(c.terms.size(), tc.patterns.size());
    ASSERT_LE(c.in_first, c.peak_first);
    ASSERT_LT(c.peak_first, c.out_first);  // at least one peak frame
    ASSERT_LE(c.out_first, c.end);
    ASSERT_GE(c.in_first, prev_end);  // never overlaps, never goes back
    prev_end = c.end;
    // The chain's units: [C] A? [B], consistent with the name.
    int n_a = 0;
    for (int i = c.first_unit; i <= c.last_unit; ++i) {
      if (p.units[size_t(i)].end_frame == p.units[size_t(i)].first_frame) continue;  // dropped (rule 4)
      const TongueClass cl = pattern_class(p.units[size_t(i)].pattern);
      if (cl == TongueClass::A) ++n_a;
      if (cl == TongueClass::C) {
        ASSERT_EQ(i, c.first_unit);
      }
      if (cl == TongueClass::B) {
        ASSERT_EQ(i, c.last_unit);
      }
    }
    ASSERT_LE(n_a, 1);
    ASSERT_EQ(n_a == 1, tc.patterns.size() == 3);
    // Joins: consecutive combinations meet through invisible frames; when
    // none lies between them, the units that meet are a hidden end / hidden
    // start (B's end, C's start rounded to 0 frames) or two A (the cut rule).
    if (k > 0) {
      const PlanCombination& b = p.combinations[k - 1];
      for (int f = b.out_first; f < c.peak_first; ++f) ASSERT_FALSE(vis[size_t(f)]) << f;
      if (b.out_first == c.peak_first) {
        const Pattern x = p.units[size_t(b.last_unit)].pattern, y = p.units[size_t(c.first_unit)].pattern;
        const bool hidden_join = !ends_visible(pattern_class(x)) || !starts_visible(pattern_class(y));
        const bool aa = pattern_class(x) == TongueClass::A && pattern_class(y) == TongueClass::A;
        ASSERT_TRUE(hidden_join || aa) << b.name << " | " << c.name;
      }
    }
  }
  // Frames: each combination's frames are exactly [first, last], in then
  // peak then out; peak exactly on the visible frames; in/out only on
  // invisible non-pause frames; images ascend within a combination.
  int last_comb = -1, last_image = -1;
  for (int f = 0; f < N; ++f) {
    const PlanFrame& fr = p.frames[size_t(f)];
    ASSERT_EQ(fr.part == FramePart::kPeak, bool(vis[size_t(f)])) << "frame " << f;
    if (fr.combination < 0) {
      ASSERT_EQ(fr.part, FramePart::kNone);
      ASSERT_EQ(fr.image, -1);
      continue;
    }
    ASSERT_NE(fr.part, FramePart::kNone);
    if (fr.part != FramePart::kPeak) {
      ASSERT_FALSE(pause[size_t(f)]);
    }
    const PlanCombination& c = p.combinations[size_t(fr.combination)];
    ASSERT_GE(f, c.first_frame());
    ASSERT_LE(f, c.last_frame());
    const FramePart want = f < c.peak_first ? FramePart::kIn : f < c.out_first ? FramePart::kPeak : FramePart::kOut;
    ASSERT_EQ(fr.part, want);
    const auto& s = sh.parts[size_t(c.index)];
    ASSERT_GE(fr.image, 0);
    ASSERT_LT(fr.image, s[0] + s[1] + s[2]);
    const int base = fr.part == FramePart::kIn ? 0 : fr.part == FramePart::kPeak ? s[0] : s[0] + s[1];
    ASSERT_EQ(fr.image, base + fr.part_image);
    ASSERT_LT(fr.part_image, s[size_t(int(fr.part) - 1)]);
    if (fr.combination == last_comb) {
      ASSERT_GE(fr.image, last_image);
    } else {
      ASSERT_GT(fr.combination, last_comb);
    }
    last_comb = fr.combination;
    last_image = fr.image;
  }
  for (const PlanCombination& c : p.combinations)
    for (int f = c.first_frame(); f <= c.last_frame(); ++f)
      ASSERT_EQ(p.frames[size_t(f)].combination, &c - p.combinations.data());
}

// A random script: syllables of 0-2 onset consonants, 0-2 vowels, 0-2 coda
// consonants (IPA joined with '.', so no digraph forms by accident), some
// pauses, 1-12 frames each.
std::vector<ParsedSyllable> random_script(uint32_t seed, int n, int& frames) {
  std::mt19937 rng(seed);
  std::vector<std::string> cons, vows;
  for (const PhonemeInfo& i : all_phonemes()) (i.vowel ? vows : cons).emplace_back(i.ipa);
  std::vector<ParsedSyllable> out;
  int f = int(rng() % 5);
  for (int k = 0; k < n; ++k) {
    std::string t;
    if (rng() % 25 == 0) {
      t = "_";
    } else {
      const int on = int(rng() % 3), nv = int(rng() % 3), co = int(rng() % 3);
      auto add = [&](const std::string& x) { t += t.empty() ? x : "." + x; };
      for (int i = 0; i < on; ++i) add(cons[rng() % cons.size()]);
      for (int i = 0; i < nv; ++i) add(vows[rng() % vows.size()]);
      for (int i = 0; i < co; ++i) add(cons[rng() % cons.size()]);
      if (t.empty()) add(vows[rng() % vows.size()]);
      // Bias toward visible syllables (e and alveolars) so chains are common.
      if (rng() % 3 == 0) add("t.e");
    }
    out.push_back(make_syllable(t, f));
    f += 1 + int(rng() % 12);
  }
  frames = f + int(rng() % 20);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------
// Phonemes

TEST(Phonemes, InventoryAndTableClasses) {
  auto vis = [](const std::string& s) {
    const auto p = phon(s);
    EXPECT_EQ(p.size(), 1u) << s;
    return p.empty() ? false : is_visible(p[0]);
  };
  // Table 1.
  EXPECT_TRUE(vis("e"));
  for (const char* v : {"i", "a", "o", "u"}) EXPECT_FALSE(vis(v)) << v;
  // Table 2.
  for (const char* c : {"p", "b", "m", "f", "v", "k", "g", "ŋ", "h", "w"}) EXPECT_FALSE(vis(c)) << c;
  for (const char* c : {"θ", "ð", "t", "d", "s", "z", "n", "l", "tʃ", "dʒ", "ʃ", "ʒ", "r", "j"}) EXPECT_TRUE(vis(c)) << c;
  EXPECT_EQ(place_of(phon("w")[0]), Place::kBilabial);
  EXPECT_EQ(place_of(phon("tʃ")[0]), Place::kPalatoAlveolar);
  EXPECT_EQ(place_of(phon("y")[0]), Place::kPalatal);
  EXPECT_EQ(all_phonemes().size(), size_t(kPhonemeCount));
  for (size_t i = 0; i < all_phonemes().size(); ++i) EXPECT_EQ(size_t(all_phonemes()[i].phoneme), i);
}

TEST(Phonemes, AsciiAndIpaSpellingsGreedyAndMixed) {
  EXPECT_EQ(phon("th"), phon("θ"));
  EXPECT_EQ(phon("dh"), phon("ð"));
  EXPECT_EQ(phon("sh"), phon("ʃ"));
  EXPECT_EQ(phon("zh"), phon("ʒ"));
  EXPECT_EQ(phon("ch"), phon("tʃ"));
  EXPECT_EQ(phon("jh"), phon("dʒ"));
  EXPECT_EQ(phon("ng"), phon("ŋ"));
  EXPECT_EQ(phon("y"), phon("j"));
  EXPECT_EQ(spelled("strɛŋθ"), "strength");
  EXPECT_EQ(phon("strɛŋθ").size(), 6u);
  EXPECT_EQ(phon("strength"), phon("strɛŋθ"));
  EXPECT_EQ(phon("θe"), phon("the"));  // mixed: both read θ e
  EXPECT_EQ(spelled("tʃeth"), "cheth");
  EXPECT_EQ(spelled("t.h"), "th");       // '.' separates: t h, two phonemes
  EXPECT_EQ(phon("t.h").size(), 2u);
  EXPECT_EQ(phon("n.g").size(), 2u);
  EXPECT_EQ(phon("TeIK"), phon("teik"));  // ASCII case-insensitive
  EXPECT_EQ(phon("téik"), phon("teik"));  // the paper's stressed vowels
  EXPECT_EQ(phon("ˈteɪk"), phon("teik"));
  EXPECT_EQ(phon("ʧe"), phon("che"));
  EXPECT_EQ(phon("ɹɛd"), phon("red"));
  EXPECT_EQ(phon("bɝd"), phon("bard"));  // ɝ = a r
  EXPECT_EQ(phon("æ"), phon("e"));
  EXPECT_EQ(phon("ʌ"), phon("a"));
  EXPECT_EQ(phon("ɔɪ"), phon("oi"));
  EXPECT_EQ(phon("ʊ"), phon("u"));
  EXPECT_TRUE(parse_syllable_phonemes("").ok);
  EXPECT_TRUE(parse_syllable_phonemes("ˈ").phonemes.empty());
}

TEST(Phonemes, UnknownPhonemeColumn) {
  auto bad = [](const std::string& s, int col, const std::string& what) {
    const PhonemeParse p = parse_syllable_phonemes(s);
    EXPECT_FALSE(p.ok) << s;
    EXPECT_EQ(p.error_column, col) << s;
    EXPECT_EQ(p.error_text, what) << s;
  };
  bad("qe", 1, "q");
  bad("teq", 3, "q");
  bad("θeq", 3, "q");    // columns count characters, not bytes
  bad("tʃx", 3, "x");    // a two-character phoneme advances two columns
  bad("te\xff", 3, "\\xFF");
  bad("te€", 3, "€");
  EXPECT_EQ(parse_syllable_phonemes("θeq").error_byte, 3u);
  try {
    make_syllable("tex", 5, 2, "s.txt:2");
    ADD_FAILURE();
  } catch (const im::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("s.txt:2: syllable \"tex\": unknown phoneme \"x\" at character 3", 0), 0u)
        << e.what();
  }
  EXPECT_THROW(make_syllable("ˈ", 0), im::InputError);
  EXPECT_TRUE(make_syllable("_", 0).pause);
}

// ---------------------------------------------------------------------------
// Planner: the paper's examples

TEST(Planner, PaperExampleIGroupsAndNames) {
  const auto in = demo();
  const SetShapes sh = uniform_shapes(4, 3, 5);
  const Plan p = plan_tongue(in, im::synth::kFrames, sh);
  ASSERT_EQ(names(p), (std::vector<std::string>{"D-A(te)-D", "D-A(je)-B(ta)", "D-A(e)-D"}));
  ASSERT_EQ(p.combinations.size(), 3u);
  EXPECT_EQ(p.combinations[0].terms, (std::vector<std::string>{"ai", "te", "ik a"}));
  EXPECT_EQ(p.combinations[1].terms, (std::vector<std::string>{"ik a", "je", "lou buk"}));
  EXPECT_EQ(p.combinations[2].terms, (std::vector<std::string>{"lou buk", "e", "nd"}));
  EXPECT_EQ(p.combinations[0].index, combination_index("D-A(te)-D"));
  // Syllable classes.
  std::string cls;
  for (const auto& s : p.syllables) cls += s.cls;
  EXPECT_EQ(cls, "DADDABDAD");
  EXPECT_EQ(pattern_name(p.syllables[5].pattern), "B(ta)");  // lou
  check_invariants(in, p, sh);
}

TEST(Planner, PaperExampleIFramesExactly) {
  // ai 12, te 20, ik 28, a 34, je 40, lou 48, buk 57, e 66, nd 74; 120 frames.
  const SetShapes sh = uniform_shapes(4, 3, 5);
  const Plan p = plan_tongue(demo(), im::synth::kFrames, sh);
  const auto& c = p.combinations;
  // te [20,28) visible; stretch before it [12,20) (unshared: 4 frames of in).
  EXPECT_EQ(c[0].in_first, 16);
  EXPECT_EQ(c[0].peak_first, 20);
  EXPECT_EQ(c[0].out_first, 28);
  // ik a [28,40): 12 frames shared 6 / 6.
  EXPECT_EQ(c[0].end, 34);
  EXPECT_EQ(c[1].in_first, 34);
  // je [40,48) + lou's visible start: lou [48,57) is "lo" [48,54) B + "u" [54,57) D;
  // B shows its first ceil(6/2) = 3 frames.
  EXPECT_EQ(c[1].peak_first, 40);
  EXPECT_EQ(c[1].out_first, 51);
  // stretch [51,66) of 15 frames: out 7, in 8.
  EXPECT_EQ(c[1].end, 58);
  EXPECT_EQ(c[2].in_first, 58);
  EXPECT_EQ(c[2].peak_first, 66);
  EXPECT_EQ(c[2].out_first, 74);
  // nd [74,120): unshared, 23 frames of out.
  EXPECT_EQ(c[2].end, 97);
  // Frames 0..15 and 97..119 show no tongue.
  for (int f : {0, 11, 15, 97, 119}) EXPECT_EQ(p.frames[size_t(f)].part, FramePart::kNone) << f;
  // Time scaling, centre sampling: in 4 images on 4 frames; peak 3 images on
  // 8 frames; out 5 images on 6 frames.
  std::vector<int> img;
  for (int f = 16; f < 34; ++f) img.push_back(p.frames[size_t(f)].image);
  EXPECT_EQ(img, (std::vector<int>{0, 1, 2, 3, 4, 4, 4, 5, 5, 6, 6, 6, 7, 8, 9, 9, 10, 11}));
  EXPECT_EQ(p.frames[16].part, FramePart::kIn);
  EXPECT_EQ(p.frames[20].part, FramePart::kPeak);
  EXPECT_EQ(p.frames[28].part, FramePart::kOut);
  EXPECT_EQ(p.frames[34].combination, 1);
  EXPECT_EQ(p.frames[34].image, 0);
  // Squeezed: 23 out frames of combination 2 with 5 images -> 0..4 each shown.
  EXPECT_EQ(p.frames[74].part_image, 0);
  EXPECT_EQ(p.frames[96].part_image, 4);
}

TEST(Planner, StrengthIsDAreD) {
  const Plan p = plan_tongue(syls({{"strɛŋθ", 0}}), 9, uniform_shapes(2, 2, 2));
  EXPECT_EQ(unit_patterns(p, 0), (std::vector<std::string>{"D", "A(re)", "D"}));
  EXPECT_EQ(p.units[0].text, "st");
  EXPECT_EQ(p.units[1].text, "rɛ");
  EXPECT_EQ(p.units[2].text, "ŋθ");
  EXPECT_EQ(pattern_name(p.syllables[0].pattern), "A(re)");
  EXPECT_EQ(p.syllables[0].cls, 'A');
  // 9 frames, 6 phonemes: st floor(9*2/6) = 3, ŋθ 3, rɛ the rest 3.
  EXPECT_EQ(p.units[1].first_frame, 3);
  EXPECT_EQ(p.units[1].end_frame, 6);
  ASSERT_EQ(names(p), (std::vector<std::string>{"D-A(re)-D"}));
  EXPECT_EQ(p.combinations[0].terms, (std::vector<std::string>{"st", "rɛ", "ŋθ"}));
  // ASCII "strength" is the same.
  const Plan q = plan_tongue(syls({{"strength", 0}}), 9, uniform_shapes(2, 2, 2));
  EXPECT_EQ(unit_patterns(q, 0), (std::vector<std::string>{"D", "A(re)", "D"}));
  // One frame: the visible core keeps it.
  const Plan r = plan_tongue(syls({{"strength", 0}}), 1, uniform_shapes(2, 2, 2));
  EXPECT_EQ(r.units[1].end_frame - r.units[1].first_frame, 1);
  EXPECT_EQ(r.frames[0].part, FramePart::kPeak);
}

TEST(Planner, PatternNamingConvention) {
  for (const char* s : {"te", "de", "se", "le", "ne", "ze"}) EXPECT_EQ(pattern_of(s), "A(te)") << s;
  EXPECT_EQ(pattern_of("lou"), "B(ta)");
  EXPECT_EQ(pattern_of("bu"), "D");
  EXPECT_EQ(pattern_of("e"), "A(e)");
  EXPECT_EQ(pattern_of("θe"), "A(θe)");
  EXPECT_EQ(pattern_of("dhe"), "A(θe)");
  EXPECT_EQ(pattern_of("re"), "A(re)");
  EXPECT_EQ(pattern_of("she"), "A(re)");
  EXPECT_EQ(pattern_of("che"), "A(re)");
  EXPECT_EQ(pattern_of("je"), "A(je)");
  EXPECT_EQ(pattern_of("ye"), "A(je)");
  EXPECT_EQ(pattern_of("θa"), "B(θa)");
  EXPECT_EQ(pattern_of("ta"), "B(ta)");
  EXPECT_EQ(pattern_of("ti"), "B(ta)");  // /i/ is class 0
  EXPECT_EQ(pattern_of("ra"), "B(ra)");
  EXPECT_EQ(pattern_of("ja"), "B(ja)");
  EXPECT_EQ(pattern_of("pe"), "C(pe)");
  EXPECT_EQ(pattern_of("me"), "C(pe)");
  EXPECT_EQ(pattern_of("we"), "C(pe)");  // w: bilabial, invisible
  EXPECT_EQ(pattern_of("fe"), "C(fe)");
  EXPECT_EQ(pattern_of("ve"), "C(fe)");
  EXPECT_EQ(pattern_of("ke"), "C(ke)");
  EXPECT_EQ(pattern_of("nge"), "C(ke)");
  EXPECT_EQ(pattern_of("he"), "C(he)");
  for (const char* s : {"a", "o", "u", "i", "pa", "fa", "ka", "ha", "wa", "nd", "n", "ai", "buk"})
    EXPECT_EQ(pattern_of(s), "D") << s;
  // Units: the coda is its own invisible unit.
  const Plan p = plan_tongue(syls({{"teik", 0}, {"end", 8}}), 16, uniform_shapes(1, 1, 1));
  EXPECT_EQ(unit_patterns(p, 0), (std::vector<std::string>{"A(te)", "D"}));
  EXPECT_EQ(p.units[1].text, "ik");
  EXPECT_EQ(unit_patterns(p, 1), (std::vector<std::string>{"A(e)", "D"}));
  // "teik" 8 frames, 4 phonemes: ik floor(8*2/4) = 4, te 4.
  EXPECT_EQ(p.units[0].end_frame, 4);
  // Two vowel runs in one syllable: two cores, the consonant between goes to the second.
  const Plan q = plan_tongue(syls({{"teste", 0}}), 10, uniform_shapes(1, 1, 1));
  EXPECT_EQ(unit_patterns(q, 0), (std::vector<std::string>{"A(te)", "D", "A(te)"}));
  EXPECT_EQ(q.units[1].text, "s");
}

// ---------------------------------------------------------------------------
// Planner: sequences Table 4 does not cover (rule 5)

TEST(Planner, UncoveredSequencesRule) {
  const SetShapes sh = uniform_shapes(2, 2, 2);
  auto plan = [&](const std::vector<std::pair<std::string, int>>& v, int frames) {
    const auto in = syls(v);
    Plan p = plan_tongue(in, frames, sh);
    check_invariants(in, p, sh);
    return p;
  };
  // Two A in a row: cut; the peaks meet with no frame between.
  Plan p = plan({{"a", 0}, {"te", 4}, {"re", 8}, {"a", 12}}, 16);
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-A(te)-D", "D-A(re)-D"}));
  EXPECT_EQ(p.combinations[0].end, 8);
  EXPECT_EQ(p.combinations[0].out_first, 8);  // no out frames
  EXPECT_EQ(p.combinations[1].in_first, 8);   // no in frames
  EXPECT_EQ(p.combinations[1].terms[0], "");
  // C A A B.
  p = plan({{"pe", 0}, {"te", 4}, {"re", 8}, {"ta", 12}, {"a", 16}}, 20);
  EXPECT_EQ(names(p), (std::vector<std::string>{"C(pe)-A(te)-D", "D-A(re)-B(ta)"}));
  // Three A.
  p = plan({{"e", 0}, {"e", 4}, {"e", 8}}, 12);
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-A(e)-D", "D-A(e)-D", "D-A(e)-D"}));
  // C followed by C: each its own combination, joined through the second C's hidden start.
  p = plan({{"pe", 0}, {"pe", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"C(pe)-D", "C(pe)-D"}));
  EXPECT_EQ(p.combinations[0].in_first, 1);    // stretch [0,2), unshared: 1 frame
  EXPECT_EQ(p.combinations[0].peak_first, 2);  // pe: p hidden [0,2), e visible [2,4)
  EXPECT_EQ(p.combinations[0].end, 5);         // stretch [4,6): out 1, in 1
  EXPECT_EQ(p.combinations[1].in_first, 5);
  // B followed by A.
  p = plan({{"ta", 0}, {"te", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-B(ta)", "D-A(te)-D"}));
  EXPECT_EQ(p.combinations[0].terms, (std::vector<std::string>{"", "ta"}));
  EXPECT_EQ(p.combinations[1].terms, (std::vector<std::string>{"ta", "te", ""}));
  // An utterance that starts visible: in has no frames.
  p = plan({{"te", 0}, {"a", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-A(te)-D"}));
  EXPECT_EQ(p.combinations[0].in_first, 0);
  EXPECT_EQ(p.combinations[0].peak_first, 0);
  EXPECT_EQ(p.frames[0].image, 2);  // the first peak image
  // Covered shapes.
  p = plan({{"pe", 0}, {"te", 4}, {"ta", 8}, {"a", 12}}, 16);
  EXPECT_EQ(names(p), (std::vector<std::string>{"C(pe)-A(te)-B(ta)"}));
  p = plan({{"ke", 0}, {"ja", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"C(ke)-B(ja)"}));
  p = plan({{"a", 0}, {"ra", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-B(ra)"}));
  p = plan({{"fe", 0}, {"ba", 4}}, 8);
  EXPECT_EQ(names(p), (std::vector<std::string>{"C(fe)-D"}));
  // Nothing visible: no combination, every frame none.
  p = plan({{"pa", 0}, {"buk", 3}}, 8);
  EXPECT_TRUE(p.combinations.empty());
  for (const auto& f : p.frames) EXPECT_EQ(f.part, FramePart::kNone);
  // No syllables at all.
  p = plan({}, 5);
  EXPECT_EQ(p.frames.size(), 5u);
}

TEST(Planner, PausesStopTransitions) {
  const SetShapes sh = uniform_shapes(2, 2, 2);
  // te [0,4) nd [4,14) _ [14,30) a [30,40) te [40,44) end 50.
  const auto in = syls({{"te", 0}, {"nd", 4}, {"_", 14}, {"a", 30}, {"te", 40}});
  const Plan p = plan_tongue(in, 50, sh);
  check_invariants(in, p, sh);
  ASSERT_EQ(p.combinations.size(), 2u);
  EXPECT_EQ(p.combinations[0].end, 9);          // nd: 10 frames, unshared: 5
  EXPECT_EQ(p.combinations[1].in_first, 35);    // a: 10 frames, unshared: 5
  EXPECT_EQ(p.combinations[0].terms[2], "nd");  // the stretch stops at the pause
  EXPECT_EQ(p.combinations[1].terms[0], "a");
  for (int f = 9; f < 35; ++f) EXPECT_EQ(p.frames[size_t(f)].part, FramePart::kNone) << f;
  EXPECT_EQ(p.syllables[2].cls, 'D');
  EXPECT_TRUE(p.syllables[2].pause);
}

// ---------------------------------------------------------------------------
// Planner: invariants on random scripts

TEST(Planner, InvariantsOnRandomScripts) {
  for (uint32_t seed = 1; seed <= 60; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    int frames = 0;
    const auto in = random_script(seed, 5 + int(seed * 7 % 120), frames);
    std::mt19937 rng(seed * 31u);
    SetShapes sh;
    for (auto& s : sh.parts) s = {1 + int(rng() % 6), 1 + int(rng() % 9), 1 + int(rng() % 6)};
    const Plan p = plan_tongue(in, frames, sh);
    check_invariants(in, p, sh);
    if (HasFatalFailure()) return;
  }
}

TEST(Planner, TenMinuteScript) {
  int frames = 0;
  const auto in = random_script(2024, 9000, frames);
  const SetShapes sh = uniform_shapes(5, 4, 5);
  const Plan p = plan_tongue(in, frames, sh);
  EXPECT_EQ(p.syllables.size(), 9000u);
  EXPECT_GT(p.combinations.size(), 1000u);
  check_invariants(in, p, sh);
  // Every combination name is one of the 149, and many different ones occur.
  std::vector<int> seen(kCombinationCount, 0);
  for (const auto& c : p.combinations) seen[size_t(c.index)] = 1;
  int distinct = 0;
  for (int s : seen) distinct += s;
  EXPECT_GT(distinct, 30);
}

TEST(Planner, ShapesFromDbAndMissingSets) {
  im::TongueDb db;
  im::TongueDb::Set s;
  s.combination = combination_index("D-A(te)-D");
  s.name = "D-A(te)-D";
  s.in = {"a", "b"};
  s.peak = {"c"};
  s.out = {"d", "e", "f"};
  db.sets.push_back(s);
  const SetShapes sh = shapes_from_db(db);
  EXPECT_EQ(sh.parts[size_t(s.combination)], (std::array<int, 3>{2, 1, 3}));
  EXPECT_EQ(sh.parts[0], (std::array<int, 3>{0, 0, 0}));
  const Plan p = plan_tongue(syls({{"a", 0}, {"te", 2}, {"a", 6}}), 10, sh);
  EXPECT_EQ(p.frames[2].image, 2);  // the peak's only image after 2 in images
  try {
    plan_tongue(syls({{"a", 0}, {"ta", 2}}), 10, sh);
    ADD_FAILURE();
  } catch (const im::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("D-B(ta)"), std::string::npos) << e.what();
  }
  // Out of order or range.
  EXPECT_THROW(plan_tongue(syls({{"a", 3}, {"te", 2}}), 10, sh), im::InputError);
  EXPECT_THROW(plan_tongue(syls({{"a", 10}}), 10, sh), im::InputError);
  EXPECT_THROW(plan_tongue({}, 0, sh), im::InputError);
}

TEST(Planner, JsonAndTable) {
  const Plan p = plan_tongue(demo(), im::synth::kFrames, uniform_shapes(4, 3, 5));
  const auto j = nlohmann::json::parse(plan_to_json(p));
  ASSERT_EQ(j["syllables"].size(), 9u);
  EXPECT_EQ(j["syllables"][1]["text"], "te");
  EXPECT_EQ(j["syllables"][1]["frame"], 20);
  EXPECT_EQ(j["syllables"][1]["class"], "A");
  EXPECT_EQ(j["syllables"][1]["pattern"], "A(te)");
  ASSERT_EQ(j["combinations"].size(), 3u);
  EXPECT_EQ(j["combinations"][1]["name"], "D-A(je)-B(ta)");
  EXPECT_EQ(j["combinations"][1]["first_frame"], 34);
  EXPECT_EQ(j["combinations"][1]["last_frame"], 57);
  EXPECT_EQ(j["combinations"][2]["terms"][0], "lou buk");
  ASSERT_EQ(j["frames"].size(), size_t(im::synth::kFrames));
  EXPECT_TRUE(j["frames"][0]["combination"].is_null());
  EXPECT_EQ(j["frames"][0]["part"], "none");
  EXPECT_EQ(j["frames"][20]["combination"], "D-A(te)-D");
  EXPECT_EQ(j["frames"][20]["image"], 4);
  EXPECT_EQ(j["frames"][20]["part"], "peak");
  // UTF-8 names survive.
  const Plan q = plan_tongue(syls({{"a", 0}, {"θe", 2}}), 6, uniform_shapes(1, 1, 1));
  EXPECT_EQ(nlohmann::json::parse(plan_to_json(q))["combinations"][0]["name"], "D-A(θe)-D");
  const std::string t = plan_to_table(p);
  EXPECT_NE(t.find("D-A(je)-B(ta)"), std::string::npos);
  EXPECT_NE(t.find("lou buk"), std::string::npos);
  EXPECT_NE(t.find("no tongue"), std::string::npos);
}

TEST(Planner, FromTheSyllableFile) {
  const std::string file =
      "# I take a yellow book and\nai: 12\nte: 20\nik: 28\na: 34\nje: 40\nlou: 48\nbuk: 57\ne: 66\nnd: 74\n";
  const auto in = im::parse_syllable_file(file, "s.txt", im::synth::kFrames);
  ASSERT_EQ(in.size(), 9u);
  const Plan p = plan_tongue(in, im::synth::kFrames, uniform_shapes(3, 3, 3));
  EXPECT_EQ(names(p), (std::vector<std::string>{"D-A(te)-D", "D-A(je)-B(ta)", "D-A(e)-D"}));
  EXPECT_EQ(p.syllables[1].line, 3);
}
