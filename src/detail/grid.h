// The patch grid of method.md ("Multi-view Detailization - conventions").
// Patch (col, row) covers x in [3 col, 3 col + 6), y in [3 row, 3 row + 6).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace im {

constexpr int kPatch = 6;    // patch side, pixels
constexpr int kStride = 3;   // grid step, pixels (50 % overlap)
constexpr int kRadius = 2;   // search window: |c - cq| <= 2, |r - rq| <= 2 grid cells
constexpr int kMaskThreshold = 127;  // mask value > 127 is inside the inner mouth

struct Grid {
  int width = 0, height = 0;  // image size in pixels
  int cols = 0, rows = 0;     // patches per row / column
  static Grid for_size(int w, int h) {
    Grid g;
    g.width = w;
    g.height = h;
    g.cols = w >= kPatch ? (w - kPatch) / kStride + 1 : 0;
    g.rows = h >= kPatch ? (h - kPatch) / kStride + 1 : 0;
    return g;
  }
};

struct PatchPos {
  int32_t col, row;
};

// One line of the nearest-neighbour field: query patch (col, row) best matches
// database image `image` at grid patch (src_col, src_row) with SSD `cost`.
struct NnfEntry {
  int32_t col, row;
  int32_t image, src_col, src_row;
  uint32_t cost;
  bool operator==(const NnfEntry&) const = default;
};

// The candidates of query patch q against n images: n times the grid
// positions of its 5x5 window that lie inside the grid.
inline uint64_t window_candidates(const Grid& g, PatchPos q, int n) {
  const int rows = (q.row + kRadius < g.rows - 1 ? q.row + kRadius : g.rows - 1) - (q.row > kRadius ? q.row - kRadius : 0) + 1;
  const int cols = (q.col + kRadius < g.cols - 1 ? q.col + kRadius : g.cols - 1) - (q.col > kRadius ? q.col - kRadius : 0) + 1;
  return uint64_t(rows) * uint64_t(cols) * uint64_t(n);
}

// The query patches to search: those with at least one mask pixel > 127, in
// row-major order of (row, col). `mask` is width*height bytes.
std::vector<PatchPos> searched_patches(const Grid& g, const uint8_t* mask);

// method.md's CSV: header `col,row,image,src_col,src_row,cost`, one line per entry.
std::string nnf_to_csv(const std::vector<NnfEntry>& nnf);

}  // namespace im
