// The lower-bound tables of the pruned exact patch search (issue 12;
// docs/detail.md, "Pruned search"), computed once per database.
//
// Cells. The grid stride is 3 and a patch is 6 x 6, so patch (col, row) is
// exactly the four 3 x 3 cells (col .. col + 1, row .. row + 1). `cells`
// holds, for every cell (row-major over the (cols + 1) x (rows + 1) cells
// patches use) and image, the sums of its 9 values per channel (0..2,295)
// shifted right by 2, 10 bits each in one uint32: R | G << 10 | B << 20
// ([cell][image]; one texel fetch a cell on the device). A sum S known as
// s = S >> 2 lies in [4s, 4s + 3], so for the query's cell sum Q
//   gap(Q, s) = max(0, 4s - Q, Q - 4s - 3) <= |Q - S|,
// and by Cauchy-Schwarz over each cell's 9 values
//   key = sum over the 4 cells and 3 channels of gap^2 <= 9 SSD.
// (The shift costs at most 3 of each |Q - S|; it halves the table, and the
// 12 sums come in 4 loads instead of 12.)
// Order. For every grid position and image, T = the sum of the patch's 108
// values (0..27,540); the N (T, image) pairs of one position are sorted by
// (T, image) in `order`, so a query patch of sum Tq finds the images whose
// sums are near its own by a binary search and walks outward from there:
// (Tq - T)^2 <= 108 SSD (Cauchy-Schwarz again), so once (Tq - T)^2 >
// 108 best on both sides every entry further out is proven worse.
//
// Memory at 241 x 201 (79 x 66 positions, 80 x 67 cells), per image:
// order 4 x 5,214 = 20,856 bytes, cells 4 x 5,360 = 21,440 bytes; at
// N = 2,213: 46.2 + 47.4 = 93.6 MB, 0.218 of the RGBA database (428.8 MB).
// N is limited to 65,535 (the image field of an order entry).
#pragma once
#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

namespace im {

struct PatchBoundEntry {
  uint16_t t, image;
};
static_assert(sizeof(PatchBoundEntry) == 4);

constexpr int kPatchBoundsMaxImages = 65535;
// Layout version of the table (stored beside it in a pack).
constexpr uint32_t kPatchBoundsVersion = 1;

class PatchBoundsBuilder;

class PatchBounds {
 public:
  PatchBounds() = default;
  PatchBounds(PatchBounds&&) noexcept = default;  // the pointers stay valid: a moved vector keeps its buffer
  PatchBounds& operator=(PatchBounds&&) noexcept = default;
  PatchBounds(const PatchBounds&) = delete;
  PatchBounds& operator=(const PatchBounds&) = delete;
  // Computes the table (threads <= 0: all hardware threads). Throws
  // std::invalid_argument for an image smaller than one patch, more than
  // kPatchBoundsMaxImages images or missing pixels.
  static PatchBounds compute(const MouthDbView& db, int threads = 0);
  // Wraps tables already in memory (a pack's mapping, kept alive by `keep`):
  // `blob` must hold bytes_for(width, height, count) bytes, the order table
  // then the cell table (as blob() gives them).
  static PatchBounds wrap(int width, int height, int count, const void* blob, std::shared_ptr<const void> keep);
  // A copy that owns its tables.
  PatchBounds clone() const;
  static size_t order_bytes_for(int width, int height, int count);
  static size_t cell_bytes_for(int width, int height, int count);
  static size_t bytes_for(int width, int height, int count) {
    return order_bytes_for(width, height, count) + cell_bytes_for(width, height, count);
  }

  // The `count` entries of grid position (col, row), sorted by (t, image).
  const PatchBoundEntry* at(int col, int row) const {
    return order_ + (size_t(row) * size_t(grid_.cols) + size_t(col)) * size_t(count_);
  }
  // The packed sums of cell (cx, cy), image by image.
  const uint32_t* cell(int cx, int cy) const {
    return cells_ + (size_t(cy) * size_t(grid_.cols + 1) + size_t(cx)) * size_t(count_);
  }
  // gap(Q, s) above: a lower bound of |Q - S| for the packed field s of S.
  static int32_t gap(int32_t q, uint32_t s) {
    const int32_t lo = int32_t(s << 2);
    return std::max(0, std::max(lo - q, q - lo - 3));
  }
  const PatchBoundEntry* order() const { return order_; }
  const uint32_t* cells() const { return cells_; }
  // Both tables, contiguous (order, then cells): what a pack stores.
  const void* blob() const { return order_; }
  size_t bytes() const { return bytes_for(grid_.width, grid_.height, count_); }
  const Grid& grid() const { return grid_; }
  int count() const { return count_; }
  
  // Empty when the table is the one compute() would give for `db` (every
  // entry), else the first difference in words. For `db check` and tests.
  std::string verify(const MouthDbView& db) const;

 private:
  friend class PatchBoundsBuilder;
  Grid grid_;
  int count_ = 0;
  const PatchBoundEntry* order_ = nullptr;
  const uint32_t* cells_ = nullptr;
  std::vector<uint8_t> own_;  // both tables when computed here
  std::shared_ptr<const void> keep_;
};

// The tables built from images delivered in batches (a database streamed
// onto the device: the host never holds it whole). add() must see every
// image once, in any order; finish() sorts the order table.
class PatchBoundsBuilder {
 public:
  PatchBoundsBuilder(int width, int height, int count, int threads = 0);
  void add(int first, const MouthDbView& images);
  PatchBounds finish();

 private:
  PatchBounds b_;
  int threads_;
  std::vector<uint16_t> totals_;  // exact cell totals R + G + B, [cell][image]
  std::vector<uint8_t> seen_;
};

// The database's tables: mapped from its pack when the pack holds them (and
// they are of this layout version and size), else computed from its images.
PatchBounds patch_bounds_of(const MouthDb& db, int threads = 0);

}  // namespace im
