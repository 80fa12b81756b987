#include "phonetics/combinations.h"

#include <array>
#include <unordered_map>

namespace im::phon {

namespace {

// θ in UTF-8 is CE B8.
#define IM_THETA "\xce\xb8"

constexpr std::array<PatternInfo, kPatternCount> kPatterns{{
    {Pattern::kAe, TongueClass::A, "A(e)", "e", "front vowel"},
    {Pattern::kAthe, TongueClass::A, "A(" IM_THETA "e)", IM_THETA "e", "dental"},
    {Pattern::kAte, TongueClass::A, "A(te)", "te", "alveolar"},
    {Pattern::kAre, TongueClass::A, "A(re)", "re", "palato-alveolar"},
    {Pattern::kAje, TongueClass::A, "A(je)", "je", "palatal"},
    {Pattern::kBtha, TongueClass::B, "B(" IM_THETA "a)", IM_THETA "a", "dental"},
    {Pattern::kBta, TongueClass::B, "B(ta)", "ta", "alveolar"},
    {Pattern::kBra, TongueClass::B, "B(ra)", "ra", "palato-alveolar"},
    {Pattern::kBja, TongueClass::B, "B(ja)", "ja", "palatal"},
    {Pattern::kCpe, TongueClass::C, "C(pe)", "pe", "bilabial"},
    {Pattern::kCfe, TongueClass::C, "C(fe)", "fe", "labio-dental"},
    {Pattern::kCke, TongueClass::C, "C(ke)", "ke", "velar"},
    {Pattern::kChe, TongueClass::C, "C(he)", "he", "glottal"},
    {Pattern::kD, TongueClass::D, "D", "", "invisible"},
}};
#undef IM_THETA

constexpr Pattern kA[] = {Pattern::kAe, Pattern::kAthe, Pattern::kAte, Pattern::kAre, Pattern::kAje};
constexpr Pattern kB[] = {Pattern::kBtha, Pattern::kBta, Pattern::kBra, Pattern::kBja};
constexpr Pattern kC[] = {Pattern::kCpe, Pattern::kCfe, Pattern::kCke, Pattern::kChe};
constexpr Pattern kDOnly[] = {Pattern::kD};
// "B or D", the last pattern of every combination.
constexpr Pattern kBD[] = {Pattern::kBtha, Pattern::kBta, Pattern::kBra, Pattern::kBja, Pattern::kD};

struct Tables {
  std::vector<Combination> all;
  std::unordered_map<std::string, int> by_name;
};

const Tables& tables() {
  static const Tables t = [] {
    Tables r;
    r.all.reserve(kCombinationCount);
    auto add = [&](CombinationGroup g, std::vector<Pattern> ps) {
      Combination c;
      c.index = int(r.all.size());
      c.group = g;
      c.name = join_patterns(ps);
      c.patterns = std::move(ps);
      r.by_name.emplace(c.name, c.index);
      r.all.push_back(std::move(c));
    };
    for (Pattern c : kC)
      for (Pattern e : kBD) add(CombinationGroup::kCBD, {c, e});
    for (Pattern c : kC)
      for (Pattern a : kA)
        for (Pattern e : kBD) add(CombinationGroup::kCABD, {c, a, e});
    for (Pattern b : kB) add(CombinationGroup::kDB, {Pattern::kD, b});
    for (Pattern a : kA)
      for (Pattern e : kBD) add(CombinationGroup::kDABD, {Pattern::kD, a, e});
    return r;
  }();
  return t;
}

}  // namespace

char class_letter(TongueClass c) { return char('A' + int(c)); }
bool starts_visible(TongueClass c) { return c == TongueClass::A || c == TongueClass::B; }
bool ends_visible(TongueClass c) { return c == TongueClass::A || c == TongueClass::C; }

const PatternInfo& pattern_info(Pattern p) { return kPatterns[size_t(p)]; }

std::optional<Pattern> parse_pattern(std::string_view name) {
  for (const PatternInfo& i : kPatterns)
    if (i.name == name) return i.pattern;
  return std::nullopt;
}

std::span<const Pattern> patterns_of(TongueClass c) {
  switch (c) {
    case TongueClass::A: return kA;
    case TongueClass::B: return kB;
    case TongueClass::C: return kC;
    case TongueClass::D: return kDOnly;
  }
  return {};
}

int Combination::visible_count() const {
  int n = 0;
  for (Pattern p : patterns) n += pattern_visible(p) ? 1 : 0;
  return n;
}

const std::vector<Combination>& all_combinations() { return tables().all; }

int combination_index(std::string_view name) {
  const auto& m = tables().by_name;
  auto it = m.find(std::string(name));
  return it == m.end() ? -1 : it->second;
}

int combination_index(std::span<const Pattern> ps) {
  // Computed, not looked up, so the planner can call it freely.
  auto rank = [](std::span<const Pattern> set, Pattern p) -> int {
    for (size_t i = 0; i < set.size(); ++i)
      if (set[i] == p) return int(i);
    return -1;
  };
  if (ps.size() == 2) {
    const int e = rank(kBD, ps[1]);
    if (e < 0) return -1;
    if (ps[0] == Pattern::kD) return e < 4 ? kGroupBase[2] + e : -1;  // D-D is not a combination
    const int c = rank(kC, ps[0]);
    return c < 0 ? -1 : kGroupBase[0] + c * 5 + e;
  }
  if (ps.size() == 3) {
    const int a = rank(kA, ps[1]), e = rank(kBD, ps[2]);
    if (a < 0 || e < 0) return -1;
    if (ps[0] == Pattern::kD) return kGroupBase[3] + a * 5 + e;
    const int c = rank(kC, ps[0]);
    return c < 0 ? -1 : kGroupBase[1] + c * 25 + a * 5 + e;
  }
  return -1;
}

std::string join_patterns(std::span<const Pattern> ps) {
  std::string s;
  for (size_t i = 0; i < ps.size(); ++i) {
    if (i) s += '-';
    s += pattern_name(ps[i]);
  }
  return s;
}

std::string explain_unknown_combination(std::string_view name) {
  if (combination_index(name) >= 0) return {};
  if (name.empty()) return "the name is empty";
  std::vector<Pattern> ps;
  size_t start = 0;
  for (;;) {
    const size_t dash = name.find('-', start);
    const std::string_view part = name.substr(start, dash == std::string_view::npos ? std::string_view::npos
                                                                                     : dash - start);
    auto p = parse_pattern(part);
    if (!p) {
      std::string msg(1, '"');  // appended: GCC 12 warns falsely (-Wrestrict) on "\"" + string
      msg.append(part);
      msg += "\" is not a pattern; the 14 are A(e), A(\xce\xb8" "e), A(te), A(re), A(je), B(\xce\xb8" "a), B(ta), "
             "B(ra), B(ja), C(pe), C(fe), C(ke), C(he), D";
      return msg;
    }
    ps.push_back(*p);
    if (dash == std::string_view::npos) break;
    start = dash + 1;
  }
  if (ps.size() < 2 || ps.size() > 3) return "expected 2 or 3 patterns, got " + std::to_string(ps.size());
  const TongueClass first = pattern_class(ps.front()), last = pattern_class(ps.back());
  if (first != TongueClass::C && first != TongueClass::D) return "the first pattern must be C or D";
  if (last != TongueClass::B && last != TongueClass::D) return "the last pattern must be B or D";
  if (ps.size() == 3 && pattern_class(ps[1]) != TongueClass::A) return "the middle pattern must be A";
  return "D-D is not a combination (the tongue is never visible)";
}

}  // namespace im::phon
