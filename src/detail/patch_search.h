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
