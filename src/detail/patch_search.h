// Exact patch search of Multi-view Detailization (method.md): for each query
// patch, the minimum integer RGB SSD over all N database images and the 5x5
// grid positions around it, ties to the lowest image, then row, then col.
#pragma once
#include <memory>
#include <vector>

#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

namespace im {

// Plain scalar loops written straight from the definition. Slow; the ground
// truth that the fast CPU path and the GPU path are tested against.
// `query` is an RGBA8 image of the database's width x height.
std::vector<NnfEntry> patch_search_naive(const MouthDbView& db, const uint8_t* query,
                                         const std::vector<PatchPos>& queries);

// The search in a colour-normalised space (DetailOptions::mean_removed_search,
// issue 14): the same candidates and ties, with
//   cost = 36 SSD(q, d) - sum_c (Sq_c - Sd_c)^2
// (Sq_c, Sd_c the patches' sums of channel c over their 36 pixels): 36 times
// the SSD of the two patches with their mean colours removed, an integer
// (< 2^28). NnfEntry::cost holds it. The naive loops, and a multi-threaded
// version (`threads` <= 0: all cores; the same result bit for bit) that the
// Vulkan kernel (shaders/patch_search_mean.comp) is tested against.
std::vector<NnfEntry> patch_search_mean_removed_naive(const MouthDbView& db, const uint8_t* query,
                                                      const std::vector<PatchPos>& queries);
std::vector<NnfEntry> patch_search_mean_removed(const MouthDbView& db, const uint8_t* query,
                                                const std::vector<PatchPos>& queries, int threads = 0);
// One candidate's cost (the definition): query patch at pixel (ax, ay) of `a`,
// database patch at (bx, by) of `b`, both RGBA8 of `width`.
uint32_t mean_removed_cost(const uint8_t* a, const uint8_t* b, int width, int ax, int ay, int bx, int by);

// The fast CPU reference: multi-threaded and vectorised, same result bit for
// bit as patch_search_naive. Construction re-lays the database out once
// (like an upload); search() may then be called for many frames.
class CpuPatchSearch {
 public:
  // `threads` <= 0: std::thread::hardware_concurrency(). The view's memory
  // need not outlive the constructor.
  explicit CpuPatchSearch(const MouthDbView& db, int threads = 0);
  ~CpuPatchSearch();
  CpuPatchSearch(CpuPatchSearch&&) noexcept;
  CpuPatchSearch& operator=(CpuPatchSearch&&) noexcept;

  std::vector<NnfEntry> search(const uint8_t* query, const std::vector<PatchPos>& queries) const;

  int width() const;
  int height() const;
  int count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im
