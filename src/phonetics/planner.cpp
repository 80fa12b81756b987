#include "phonetics/planner.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>

#include "core/error.h"

namespace im::phon {

namespace {

Pattern core_pattern(bool has_consonant, Phoneme c, Phoneme v) {
  const bool vv = is_visible(v);
  if (!has_consonant) return vv ? Pattern::kAe : Pattern::kD;
  const bool cv = is_visible(c);
  const Place pl = place_of(c);
  if (cv) {
    const int k = pl == Place::kDental ? 0 : pl == Place::kAlveolar ? 1 : pl == Place::kPalatoAlveolar ? 2 : 3;
    static constexpr Pattern kA[] = {Pattern::kAthe, Pattern::kAte, Pattern::kAre, Pattern::kAje};
    static constexpr Pattern kB[] = {Pattern::kBtha, Pattern::kBta, Pattern::kBra, Pattern::kBja};
    return vv ? kA[k] : kB[k];
  }
  if (!vv) return Pattern::kD;
  switch (pl) {
    case Place::kLabioDental: return Pattern::kCfe;
    case Place::kVelar: return Pattern::kCke;
    case Place::kGlottal: return Pattern::kChe;
    default: return Pattern::kCpe;  // bilabial, w
  }
}

struct Seg {
  int begin, end;  // phonemes [begin, end)
  Pattern pattern;
};

// Rule 2-3: the units of one syllable, as phoneme ranges with patterns.
void split_units(const std::vector<Phoneme>& p, std::vector<Seg>& out) {
  out.clear();
  const int n = int(p.size());
  auto push = [&](int b, int e, Pattern pat) {
    if (b >= e) return;
    if (pat == Pattern::kD && !out.empty() && out.back().pattern == Pattern::kD) {
      out.back().end = e;  // merge invisible runs
      return;
    }
    out.push_back({b, e, pat});
  };
  int pos = 0;  // phonemes before pos are placed
  for (int i = 0; i < n; ++i) {
    if (!is_vowel(p[i]) || (i > 0 && is_vowel(p[i - 1]))) continue;  // i starts a vowel run
    const bool hc = i > pos && !is_vowel(p[i - 1]);
    const int cb = hc ? i - 1 : i;
    push(pos, cb, Pattern::kD);
    push(cb, i + 1, core_pattern(hc, hc ? p[i - 1] : p[i], p[i]));
    pos = i + 1;
  }
  push(pos, n, Pattern::kD);
}

std::string unit_text(const ParsedSyllable& s, int b, int e) {
  const int n = int(s.phonemes.size());
  if (s.offsets.size() == s.phonemes.size()) {
    const size_t from = b == 0 ? 0 : s.offsets[size_t(b)];
    const size_t to = e >= n ? s.text.size() : s.offsets[size_t(e)];
    return s.text.substr(from, to - from);
  }
  return ascii_spelling(std::span<const Phoneme>(s.phonemes).subspan(size_t(b), size_t(e - b)));
}

bool ends_vis(Pattern p) { return ends_visible(pattern_class(p)); }
bool starts_vis(Pattern p) { return starts_visible(pattern_class(p)); }

// "plan: syllable K "text" (line L)": the place an error about syllable k names.
std::string where_syl(const std::vector<ParsedSyllable>& syl, size_t k) {
  std::string w = "plan: syllable " + std::to_string(k + 1) + " \"" + syl[k].text + "\"";
  if (syl[k].line > 0) w += " (line " + std::to_string(syl[k].line) + ")";
  return w;
}

// Checks frames >= 1 and every syllable's frame inside the animation and
// after the previous one's.
void check_frames(const std::vector<ParsedSyllable>& syl, int frames) {
  if (frames < 1) throw InputError("plan: the animation has " + std::to_string(frames) + " frames (expected >= 1)");
  for (size_t k = 0; k < syl.size(); ++k) {
    if (syl[k].frame < 0 || syl[k].frame >= frames)
      throw InputError(where_syl(syl, k) + ": frame " + std::to_string(syl[k].frame) + " is outside the animation (0.." +
                       std::to_string(frames - 1) + ")");
    if (k > 0 && syl[k].frame <= syl[k - 1].frame)
      throw InputError(where_syl(syl, k) + ": frame " + std::to_string(syl[k].frame) +
                       " does not come after the previous syllable's frame " + std::to_string(syl[k - 1].frame));
  }
}

// Rule 4: the frames of each unit of a syllable of L frames and T phonemes:
// invisible units by their share of the phonemes, the rest split over the
// visible ones by theirs (all invisible: one merged unit takes all) (no checks).
void unit_frame_counts(const std::vector<Seg>& segs, int64_t T, int L, std::vector<int>& unit_frames) {
  unit_frames.assign(segs.size(), 0);
  int64_t sum_d = 0, vis_ph = 0;
  for (size_t i = 0; i < segs.size(); ++i) {
    const int64_t n = segs[i].end - segs[i].begin;
    if (segs[i].pattern == Pattern::kD) {
      unit_frames[i] = int(int64_t(L) * n / T);
      sum_d += unit_frames[i];
    } else {
      vis_ph += n;
    }
  }
  if (vis_ph > 0) {
    const int64_t R = L - sum_d;
    int64_t cum = 0;
    for (size_t i = 0; i < segs.size(); ++i) {
      if (segs[i].pattern == Pattern::kD) continue;
      const int64_t n = segs[i].end - segs[i].begin;
      unit_frames[i] = int(R * (cum + n) / vis_ph - R * cum / vis_ph);
      cum += n;
    }
  } else {
    unit_frames[0] = L;  // all invisible: one merged D unit
  }
}

// The frames in which a unit's tongue shows, by its class: A all, B the
// first half, C the second half, D none (no checks).
void set_visible_frames(PlanUnit& u) {
  const int len = u.end_frame - u.first_frame, half = (len + 1) / 2;
  switch (pattern_class(u.pattern)) {
    case TongueClass::A: u.visible_first = u.first_frame, u.visible_end = u.end_frame; break;
    case TongueClass::B: u.visible_first = u.first_frame, u.visible_end = u.first_frame + half; break;
    case TongueClass::C: u.visible_first = u.end_frame - half, u.visible_end = u.end_frame; break;
    case TongueClass::D: u.visible_first = u.visible_end = u.end_frame; break;
  }
}

// Rules 1-4: syllable k and its units with their frames, appended to the
// plan (a pause or an empty syllable is one unit) (no checks).
void add_syllable(Plan& plan, const std::vector<ParsedSyllable>& syl, size_t k, int frames, std::vector<Seg>& segs,
                  std::vector<int>& unit_frames) {
  const ParsedSyllable& s = syl[k];
  PlanSyllable ps;
  ps.text = s.text;
  ps.frame = s.frame;
  ps.end_frame = k + 1 < syl.size() ? syl[k + 1].frame : frames;
  ps.line = s.line;
  ps.pause = s.pause;
  ps.first_unit = int(plan.units.size());
  const int L = ps.end_frame - ps.frame;
  if (s.pause || s.phonemes.empty()) {
    PlanUnit u;
    u.text = s.text;
    u.syllable = int(k);
    u.first_frame = s.frame;
    u.end_frame = u.visible_first = u.visible_end = ps.end_frame;
    u.pause = s.pause;
    plan.units.push_back(std::move(u));
  } else {
    split_units(s.phonemes, segs);
    unit_frame_counts(segs, int64_t(s.phonemes.size()), L, unit_frames);
    int f = s.frame;
    for (size_t i = 0; i < segs.size(); ++i) {
      PlanUnit u;
      u.text = unit_text(s, segs[i].begin, segs[i].end);
      u.pattern = segs[i].pattern;
      u.syllable = int(k);
      u.first_phoneme = segs[i].begin;
      u.phoneme_count = segs[i].end - segs[i].begin;
      u.first_frame = f;
      f += unit_frames[i];
      u.end_frame = f;
      set_visible_frames(u);
      if (ps.pattern == Pattern::kD && u.pattern != Pattern::kD) ps.pattern = u.pattern;
      plan.units.push_back(std::move(u));
    }
  }
  ps.unit_count = int(plan.units.size()) - ps.first_unit;
  ps.cls = class_letter(pattern_class(ps.pattern));
  plan.syllables.push_back(std::move(ps));
}

// A run of visible units that becomes one combination.
struct Chain {
  int first, last;  // units
  bool has_a;
};

// Rule 5: the chains of visible units with frames: a unit continues the
// chain when the previous live unit ends visible, it starts visible and the
// chain would not hold two A units (no checks).
std::vector<Chain> find_chains(const std::vector<PlanUnit>& units) {
  std::vector<Chain> chains;
  chains.reserve(units.size() / 2 + 1);
  int prev_live = -1;  // last unit with frames
  for (int i = 0; i < int(units.size()); ++i) {
    const PlanUnit& u = units[size_t(i)];
    if (u.end_frame == u.first_frame) continue;
    const bool visible = u.pattern != Pattern::kD;
    if (visible) {
      const bool is_a = pattern_class(u.pattern) == TongueClass::A;
      const bool cont = prev_live >= 0 && !chains.empty() && chains.back().last == prev_live &&
                        ends_vis(units[size_t(prev_live)].pattern) && starts_vis(u.pattern) &&
                        !(is_a && chains.back().has_a);
      if (cont) {
        chains.back().last = i;
        chains.back().has_a |= is_a;
      } else {
        chains.push_back({i, i, is_a});
      }
    }
    prev_live = i;
  }
  return chains;
}

// The pauses with frames, in order, as [first, end) (no checks).
std::vector<std::pair<int, int>> pause_spans(const std::vector<PlanUnit>& units) {
  std::vector<std::pair<int, int>> pauses;
  for (const PlanUnit& u : units)
    if (u.pause && u.end_frame > u.first_frame) pauses.emplace_back(u.first_frame, u.end_frame);
  return pauses;
}

// Peaks first: each combination's units, and where its peak and its out
// part start (no checks).
void place_peaks(Plan& plan, const std::vector<Chain>& chains) {
  plan.combinations.resize(chains.size());
  for (size_t k = 0; k < chains.size(); ++k) {
    PlanCombination& c = plan.combinations[k];
    c.first_unit = chains[k].first;
    c.last_unit = chains[k].last;
    c.peak_first = plan.units[size_t(c.first_unit)].visible_first;
    c.out_first = plan.units[size_t(c.last_unit)].visible_end;
  }
}

// Rule 6: each stretch between two peaks (or the start / the end) split
// between the out part before it and the in part after it, halved, or cut
// at the pauses inside it (no checks).
void place_stretches(Plan& plan, const std::vector<std::pair<int, int>>& pauses, int start, int frames) {
  const size_t nchains = plan.combinations.size();
  size_t q = 0;  // first pause not yet passed
  for (size_t k = 0; k <= nchains; ++k) {
    // The stretch between chain k-1 (or the start) and chain k (or the end).
    const int lo = k == 0 ? start : plan.combinations[k - 1].out_first;
    const int hi = k == nchains ? frames : plan.combinations[k].peak_first;
    while (q < pauses.size() && pauses[q].second <= lo) ++q;
    int first_pause = -1, last_pause_end = -1;
    while (q < pauses.size() && pauses[q].first < hi) {
      if (first_pause < 0) first_pause = pauses[q].first;
      last_pause_end = pauses[q].second;
      ++q;
    }
    const bool left = k > 0, right = k < nchains;
    if (left && right && first_pause < 0) {
      const int g = hi - lo;
      plan.combinations[k - 1].end = lo + g / 2;
      plan.combinations[k].in_first = lo + g / 2;
    } else {
      if (left) {
        const int g = (first_pause < 0 ? hi : first_pause) - lo;
        plan.combinations[k - 1].end = lo + (g + 1) / 2;
      }
      if (right) {
        const int b = first_pause < 0 ? lo : std::max(lo, last_pause_end);
        const int g = hi - b;
        plan.combinations[k].in_first = hi - (g + 1) / 2;
      }
    }
  }
}

// The texts of units `idx`, a space between syllables (no checks).
std::string join_units(const std::vector<PlanUnit>& units, const std::vector<int>& idx) {
  std::string t;
  for (size_t i = 0; i < idx.size(); ++i) {
    if (i > 0 && units[size_t(idx[i])].syllable != units[size_t(idx[i - 1])].syllable) t += ' ';
    t += units[size_t(idx[i])].text;
  }
  return t;
}

// The patterns that name a combination: a leading C unit, its A unit, a
// trailing B unit.
struct ChainShape {
  bool lead_c = false, trail_b = false;
  int a_unit = -1;  // -1: none
};

// The combination's index and name from its leading C, A and trailing B
// units (D where absent) (no checks).
ChainShape name_combination(PlanCombination& c, const std::vector<PlanUnit>& units) {
  const PlanUnit& fu = units[size_t(c.first_unit)];
  const PlanUnit& lu = units[size_t(c.last_unit)];
  ChainShape cs;
  Pattern ps[3];
  int np = 0;
  for (int i = c.first_unit; i <= c.last_unit; ++i)  // (units with 0 frames are not in the chain)
    if (pattern_class(units[size_t(i)].pattern) == TongueClass::A && units[size_t(i)].end_frame > units[size_t(i)].first_frame)
      cs.a_unit = i;
  cs.lead_c = pattern_class(fu.pattern) == TongueClass::C;
  cs.trail_b = pattern_class(lu.pattern) == TongueClass::B;
  ps[np++] = cs.lead_c ? fu.pattern : Pattern::kD;
  if (cs.a_unit >= 0) ps[np++] = units[size_t(cs.a_unit)].pattern;
  ps[np++] = cs.trail_b ? lu.pattern : Pattern::kD;
  c.index = combination_index(std::span<const Pattern>(ps, size_t(np)));
  c.name = std::string(all_combinations()[size_t(c.index)].name);
  return cs;
}

// Rule 8: the term texts of combination k: the leading C unit or the units
// since the previous chain (back to a pause), its A unit, then the trailing
// B unit and the units up to the next chain (or a pause) (no checks).
void term_texts(Plan& plan, size_t k, const ChainShape& cs, std::vector<int>& idx) {
  const std::vector<PlanUnit>& units = plan.units;
  PlanCombination& c = plan.combinations[k];
  c.terms.clear();
  if (cs.lead_c) {
    c.terms.push_back(units[size_t(c.first_unit)].text);
  } else {
    idx.clear();
    const int stop = k > 0 ? plan.combinations[k - 1].last_unit : -1;
    int i = c.first_unit - 1;
    for (; i > stop && !units[size_t(i)].pause; --i) idx.push_back(i);
    if (i == stop && stop >= 0 && pattern_class(units[size_t(stop)].pattern) == TongueClass::B) idx.push_back(stop);
    std::reverse(idx.begin(), idx.end());
    c.terms.push_back(join_units(units, idx));
  }
  if (cs.a_unit >= 0) c.terms.push_back(units[size_t(cs.a_unit)].text);
  {
    idx.clear();
    if (cs.trail_b) idx.push_back(c.last_unit);
    const int stop = k + 1 < plan.combinations.size() ? plan.combinations[k + 1].first_unit : int(units.size());
    for (int i = c.last_unit + 1; i < stop && !units[size_t(i)].pause; ++i) idx.push_back(i);
    c.terms.push_back(join_units(units, idx));
  }
}

// Rule 7: combination k's in, peak and out frames spread over its set's
// images; checks the set has at least one image in each part.
void fill_frames(Plan& plan, size_t k, const SetShapes& shapes) {
  const PlanCombination& c = plan.combinations[k];
  const auto& sh = shapes.parts[size_t(c.index)];
  static const char* kPartNames[3] = {"in", "peak", "out"};
  for (int p = 0; p < 3; ++p)
    if (sh[size_t(p)] < 1)
      throw InputError("plan: combination " + c.name + " (set c" + std::to_string(1000 + c.index).substr(1) +
                       ") has no " + kPartNames[p] + " images in the tongue set database (expected >= 1)");
  const int bounds[4] = {c.in_first, c.peak_first, c.out_first, c.end};
  int base = 0;
  for (int p = 0; p < 3; ++p) {
    const int64_t n = sh[size_t(p)], len = bounds[p + 1] - bounds[p];
    for (int64_t i = 0; i < len; ++i) {
      PlanFrame& fr = plan.frames[size_t(bounds[p] + i)];
      fr.combination = int(k);
      fr.part_image = int((2 * i + 1) * n / (2 * len));
      fr.image = base + fr.part_image;
      fr.part = FramePart(p + 1);
    }
    base += int(n);
  }
}

}  // namespace

SetShapes uniform_shapes(int in, int peak, int out) {
  SetShapes s;
  for (auto& p : s.parts) p = {in, peak, out};
  return s;
}

const char* frame_part_name(FramePart p) {
  switch (p) {
    case FramePart::kNone: return "none";
    case FramePart::kIn: return "in";
    case FramePart::kPeak: return "peak";
    case FramePart::kOut: return "out";
  }
  return "none";
}

Plan plan_tongue(const std::vector<ParsedSyllable>& syl, int frames, const SetShapes& shapes) {
  check_frames(syl, frames);

  Plan plan;
  plan.frame_count = frames;
  plan.syllables.reserve(syl.size());
  plan.units.reserve(syl.size() * 2);

  // Rules 1-4: syllables and units with frames.
  std::vector<Seg> segs;
  std::vector<int> unit_frames;
  for (size_t k = 0; k < syl.size(); ++k) add_syllable(plan, syl, k, frames, segs, unit_frames);

  // Rule 5: chains of visible units -> combinations; their peaks, then
  // rule 6: the stretches between them, with pauses in between.
  const std::vector<Chain> chains = find_chains(plan.units);
  const std::vector<std::pair<int, int>> pauses = pause_spans(plan.units);
  const int start = syl.empty() ? frames : syl.front().frame;
  place_peaks(plan, chains);
  place_stretches(plan, pauses, start, frames);

  // Names, terms, and rule 7: the frames.
  plan.frames.resize(size_t(frames));
  for (int f = 0; f < frames; ++f) plan.frames[size_t(f)].frame = f;
  std::vector<int> idx;
  for (size_t k = 0; k < chains.size(); ++k) {
    const ChainShape cs = name_combination(plan.combinations[k], plan.units);
    term_texts(plan, k, cs, idx);
    fill_frames(plan, k, shapes);
  }
  return plan;
}

std::string plan_to_json(const Plan& p) {
  using J = nlohmann::ordered_json;
  // One compact line per entry, so a long schedule stays readable and diffable.
  std::string o = "{\"frame_count\": " + std::to_string(p.frame_count);
  auto section = [&](const char* key, size_t n, auto entry) {
    o += ",\n\"";
    o += key;
    o += "\": [";
    for (size_t k = 0; k < n; ++k) {
      o += k ? ",\n " : "\n ";
      o += entry(k).dump();
    }
    o += "]";
  };
  section("syllables", p.syllables.size(), [&](size_t k) {
    const PlanSyllable& s = p.syllables[k];
    J j = {{"text", s.text}, {"frame", s.frame}, {"end_frame", s.end_frame}, {"line", s.line},
           {"class", std::string(1, s.cls)}, {"pattern", pattern_name(s.pattern)}};
    if (s.pause) j["pause"] = true;
    J units = J::array();
    for (int i = 0; i < s.unit_count; ++i) {
      const PlanUnit& u = p.units[size_t(s.first_unit + i)];
      units.push_back({{"text", u.text}, {"pattern", pattern_name(u.pattern)}, {"first_frame", u.first_frame},
                       {"end_frame", u.end_frame}});
    }
    j["units"] = std::move(units);
    return j;
  });
  section("combinations", p.combinations.size(), [&](size_t k) {
    const PlanCombination& c = p.combinations[k];
    return J{{"name", c.name},         {"set", c.index},
             {"first_frame", c.first_frame()}, {"last_frame", c.last_frame()},
             {"in", {c.in_first, c.peak_first}}, {"peak", {c.peak_first, c.out_first}},
             {"out", {c.out_first, c.end}},     {"terms", c.terms}};
  });
  section("frames", p.frames.size(), [&](size_t f) {
    const PlanFrame& fr = p.frames[f];
    if (fr.combination < 0)
      return J{{"frame", fr.frame}, {"combination", nullptr}, {"combination_no", nullptr}, {"set", nullptr},
               {"image", nullptr},  {"part_image", nullptr},  {"part", "none"}};
    const PlanCombination& c = p.combinations[size_t(fr.combination)];
    return J{{"frame", fr.frame},      {"combination", c.name},     {"combination_no", fr.combination},
             {"set", c.index},         {"image", fr.image},         {"part_image", fr.part_image},
             {"part", frame_part_name(fr.part)}};
  });
  o += "}\n";
  return o;
}

std::string plan_to_table(const Plan& p) {
  std::string o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "syllables (%zu), %d frames\n  %5s %6s %6s  %-10s %-5s %-8s units\n",
                p.syllables.size(), p.frame_count, "line", "frame", "end", "text", "class", "pattern");
  o += buf;
  for (const PlanSyllable& s : p.syllables) {
    std::snprintf(buf, sizeof buf, "  %5d %6d %6d  ", s.line, s.frame, s.end_frame);
    o += buf;
    o += s.text;
    o.append(s.text.size() < 10 ? 10 - s.text.size() : 0, ' ');
    o += ' ';
    o += s.cls;
    o += "     ";
    const std::string_view pn = pattern_name(s.pattern);
    o += pn;
    o.append(pn.size() < 8 ? 8 - pn.size() : 0, ' ');
    for (int i = 0; i < s.unit_count; ++i) {
      const PlanUnit& u = p.units[size_t(s.first_unit + i)];
      std::snprintf(buf, sizeof buf, " %s%s %s [%d,%d)", i ? "+ " : "", u.text.c_str(),
                    std::string(pattern_name(u.pattern)).c_str(), u.first_frame, u.end_frame);
      o += buf;
    }
    o += '\n';
  }
  std::snprintf(buf, sizeof buf, "combinations (%zu)\n  %4s %-18s %4s %11s %11s %11s %11s  terms\n",
                p.combinations.size(), "#", "name", "set", "frames", "in", "peak", "out");
  o += buf;
  for (size_t k = 0; k < p.combinations.size(); ++k) {
    const PlanCombination& c = p.combinations[k];
    std::snprintf(buf, sizeof buf, "  %4zu %-18s %4d %5d-%-5d [%4d,%4d) [%4d,%4d) [%4d,%4d)  [", k, c.name.c_str(),
                  c.index, c.first_frame(), c.last_frame(), c.in_first, c.peak_first, c.peak_first, c.out_first,
                  c.out_first, c.end);
    o += buf;
    for (size_t t = 0; t < c.terms.size(); ++t) {
      if (t) o += ", ";
      o += c.terms[t];
    }
    o += "]\n";
  }
  std::snprintf(buf, sizeof buf, "frames\n  %6s %-18s %5s %s\n", "frame", "combination", "image", "part");
  o += buf;
  for (size_t f = 0; f < p.frames.size();) {
    const PlanFrame& fr = p.frames[f];
    if (fr.combination < 0) {
      size_t e = f;
      while (e < p.frames.size() && p.frames[e].combination < 0) ++e;
      if (e - f == 1) std::snprintf(buf, sizeof buf, "  %6zu %-18s %5s none\n", f, "-", "-");
      else std::snprintf(buf, sizeof buf, "  %6zu-%zu %s none\n", f, e - 1, "(no tongue)");
      o += buf;
      f = e;
      continue;
    }
    std::snprintf(buf, sizeof buf, "  %6zu %-18s %5d %s %d\n", f, p.combinations[size_t(fr.combination)].name.c_str(),
                  fr.image, frame_part_name(fr.part), fr.part_image);
    o += buf;
    ++f;
  }
  return o;
}

}  // namespace im::phon
