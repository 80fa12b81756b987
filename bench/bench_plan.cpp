// innermouth-bench plan: the tongue planner on a 10-minute script (issue 4
// target: about 9,000 syllables planned in under 50 ms).
#include <cstdio>
#include <string>
#include <vector>

#include "bench.h"
#include "phonetics/syllables.h"
#include "phonetics/planner.h"
#include "synth/rng.h"

namespace im::bench {

void bench_plan(const Options& opt, nlohmann::json& results) {
  // A script of English-like syllables in the ASCII spelling: open and closed
  // syllables, clusters, consonant-only codas, every visibility class.
  const char* pool[] = {"ai", "te", "ik", "a", "je", "lou", "buk", "e", "nd", "strength", "the", "ta", "re",
                        "ra", "ya", "pe", "fe", "ke", "he", "ba", "mi", "no", "su", "zo", "la", "ri",
                        "shi", "cha", "jha", "dhe", "thi", "ngk", "wo", "hu", "ge", "vi", "o", "u", "i",
                        "sta", "ple", "kri", "ton", "din", "sen", "lit", "rok", "yes", "then", "with"};
  const int n = opt.quick ? 900 : 9000;
  const double fps = 30.0;
  // 10 minutes at 30 fps = 18,000 frames: 2 frames a syllable on average.
  synth::Rng rng(42);
  std::vector<SyllableLine> lines;
  lines.reserve(n);
  int frame = 3;
  for (int i = 0; i < n; ++i) {
    lines.push_back({pool[rng.below(int(sizeof pool / sizeof pool[0]))], frame, i + 1});
    frame += 1 + rng.below(3);  // 1..3 frames
  }
  const int frames = frame + 30;
  const auto syl = parse_syllable_lines(lines, "bench", frames);
  const auto shapes = phon::uniform_shapes(4, 3, 4);
  phon::plan_tongue(syl, frames, shapes);  // warm-up
  std::vector<double> plan_ms, parse_ms, json_ms;
  size_t combos = 0;
  for (int r = 0; r < std::max(opt.reps, 5); ++r) {
    auto t = Clock::now();
    const auto s2 = parse_syllable_lines(lines, "bench", frames);
    parse_ms.push_back(ms_since(t));
    t = Clock::now();
    const phon::Plan p = phon::plan_tongue(s2, frames, shapes);
    plan_ms.push_back(ms_since(t));
    combos = p.combinations.size();
    t = Clock::now();
    const std::string j = phon::plan_to_json(p);
    json_ms.push_back(ms_since(t));
  }
  std::printf("plan: %d syllables, %d frames (%.1f min at 30 fps), %zu combinations: plan_tongue median %.2f ms "
              "(target < 50 ms); tokenising the syllables %.2f ms; JSON output %.2f ms\n",
              n, frames, frames / fps / 60.0, combos, median(plan_ms), median(parse_ms), median(json_ms));
  results.push_back({{"bench", "plan"}, {"syllables", n}, {"frames", frames}, {"combinations", combos},
                     {"plan_median_ms", median(plan_ms)}, {"parse_median_ms", median(parse_ms)},
                     {"json_median_ms", median(json_ms)}, {"runs_ms", plan_ms}, {"target_ms", 50}});
}

}  // namespace im::bench
