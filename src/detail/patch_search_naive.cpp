// The ground truth of the exact patch search (method.md, "Multi-view
// Detailization (paper 6.1) - conventions"): plain scalar loops straight from
// the definition. Kept deliberately simple; the fast CPU path and the GPU path
// are tested against it.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/patch_search.h"

namespace im {

namespace {

// Sum over the 36 pixels of the patch pair of dR^2 + dG^2 + dB^2 (alpha ignored).
uint32_t patch_ssd(const uint8_t* a, const uint8_t* b, int width, int ax, int ay, int bx, int by) {
  uint32_t sum = 0;
  for (int dy = 0; dy < kPatch; ++dy)
    for (int dx = 0; dx < kPatch; ++dx) {
      const uint8_t* pa = a + (size_t(ay + dy) * size_t(width) + size_t(ax + dx)) * 4;
      const uint8_t* pb = b + (size_t(by + dy) * size_t(width) + size_t(bx + dx)) * 4;
      for (int ch = 0; ch < 3; ++ch) {
        const int d = int(pa[ch]) - int(pb[ch]);
        sum += uint32_t(d * d);
      }
    }
  return sum;
}

}  // namespace

std::vector<NnfEntry> patch_search_naive(const MouthDbView& db, const uint8_t* query,
                                         const std::vector<PatchPos>& queries) {
  const Grid g = Grid::for_size(db.width, db.height);
  if (g.cols <= 0 || g.rows <= 0)
    throw std::invalid_argument("patch_search_naive: image " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + " is smaller than one 6x6 patch");
  if (db.count <= 0) throw std::invalid_argument("patch_search_naive: the database has no images");
  std::vector<NnfEntry> out;
  out.reserve(queries.size());
  for (const PatchPos& q : queries) {
    if (q.col < 0 || q.col >= g.cols || q.row < 0 || q.row >= g.rows)
      throw std::invalid_argument("patch_search_naive: query patch (" + std::to_string(q.col) + ", " +
                                  std::to_string(q.row) + ") is outside the " + std::to_string(g.cols) +
                                  "x" + std::to_string(g.rows) + " grid");
    NnfEntry best{q.col, q.row, -1, -1, -1, UINT32_MAX};
    // Loop order i, r, c ascending with a strict '<': the first minimum found
    // is the one with the lowest image, then row, then col.
    for (int i = 0; i < db.count; ++i) {
      const uint8_t* img = db.image(i);
      for (int r = q.row - kRadius; r <= q.row + kRadius; ++r) {
        if (r < 0 || r >= g.rows) continue;
        for (int c = q.col - kRadius; c <= q.col + kRadius; ++c) {
          if (c < 0 || c >= g.cols) continue;
          const uint32_t cost =
              patch_ssd(query, img, db.width, kStride * q.col, kStride * q.row, kStride * c, kStride * r);
          if (cost < best.cost) {
            best.image = i;
            best.src_col = c;
            best.src_row = r;
            best.cost = cost;
          }
        }
      }
    }
    out.push_back(best);
  }
  return out;
}

}  // namespace im
