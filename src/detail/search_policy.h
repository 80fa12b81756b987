// Which exact patch search a frame runs (issue 12): the pruned search
// (detail/patch_search_pruned.h, shaders/patch_prune.comp) or brute force.
// Both give the same answer; only the time differs, and on data the bounds
// cannot narrow (docs/detail.md, "Pruned search": the synthetic speaker's
// crops, random images) the pruned search costs more than brute force.
//   exhaustive  brute force on every frame (`--exhaustive`);
//   pruned      the pruned search on every frame (its per-query fallback
//               still brute-forces the queries whose window is wide);
//   auto        pruned, but after a frame on which more than half of the
//               queries fell back to brute force, the next 15 frames are
//               brute force, then one is pruned again (a probe). A
//               database beyond the bound tables' limits (more than 65,535
//               images, or than the device's texel buffers hold) searches
//               by brute force under auto; pruned then reports why.
#pragma once
#include <cstdint>
#include <string>

namespace im {

enum class SearchMode { Auto, Pruned, Exhaustive };
const char* search_mode_name(SearchMode m);
// "auto" | "pruned" | "exhaustive"; std::invalid_argument otherwise.
SearchMode parse_search_mode(const std::string& s);

class SearchPolicy {
 public:
  static constexpr int kBackoffFrames = 15;
  static constexpr double kDenseShare = 0.5;

  explicit SearchPolicy(SearchMode m = SearchMode::Auto) : mode_(m) {}
  SearchMode mode() const { return mode_; }
  // Whether the next frame should run the pruned search.
  bool prune_next() const {
    return mode_ == SearchMode::Pruned || (mode_ == SearchMode::Auto && backoff_ == 0);
  }
  // After a frame: whether it pruned, its queries and how many fell back.
  void observe(bool pruned, uint64_t queries, uint64_t dense) {
    if (mode_ != SearchMode::Auto) return;
    if (!pruned) {
      if (backoff_ > 0) --backoff_;
      return;
    }
    if (queries > 0 && double(dense) > kDenseShare * double(queries)) backoff_ = kBackoffFrames;
  }

 private:
  SearchMode mode_;
  int backoff_ = 0;
};

}  // namespace im
