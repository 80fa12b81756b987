// CPU reference of overlap blending (see detail/blend.h and method.md).
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/blend.h"

namespace im {

Rgba8Image blend_patches_cpu(const Rgba8Image& input, const MouthDbView& db,
                             const std::vector<NnfEntry>& nnf, std::vector<uint8_t>* covered, bool shift) {
  const int w = input.width, h = input.height;
  if (input.px.size() != size_t(w) * size_t(h) * 4)
    throw std::invalid_argument("blend_patches_cpu: input pixel buffer does not match its size");
  if (!nnf.empty() && (db.width != w || db.height != h))
    throw std::invalid_argument("blend_patches_cpu: database is " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + ", input is " + std::to_string(w) + "x" +
                                std::to_string(h));
  const Grid g = Grid::for_size(w, h);
  const size_t n = size_t(w) * size_t(h);

  // Exact integer sums. On the grid at most 2 x 2 patches cover a pixel (more
  // only if the NNF repeats entries); a weight is <= 9 and a value <= 255, so
  // 64-bit sums and 32-bit weight sums cannot overflow.
  std::vector<uint64_t> acc(n * 3, 0);
  std::vector<int64_t> sacc(shift ? n * 3 : 0, 0);  // shift: sum of w (36 v + Sq - Sc)
  std::vector<uint32_t> wsum(n, 0);

  for (const NnfEntry& e : nnf) {
    if (e.col < 0 || e.col >= g.cols || e.row < 0 || e.row >= g.rows || e.src_col < 0 ||
        e.src_col >= g.cols || e.src_row < 0 || e.src_row >= g.rows || e.image < 0 || e.image >= db.count)
      throw std::invalid_argument("blend_patches_cpu: NNF entry (" + std::to_string(e.col) + "," +
                                  std::to_string(e.row) + ") -> image " + std::to_string(e.image) + " (" +
                                  std::to_string(e.src_col) + "," + std::to_string(e.src_row) +
                                  ") is outside the grid or database");
    const uint8_t* src = db.image(e.image);
    int64_t dq[3] = {0, 0, 0};  // Sq - Sc per channel
    if (shift)
      for (int j = 0; j < kPatch; ++j)
        for (int i = 0; i < kPatch; ++i) {
          const uint8_t* a = &input.px[(size_t(kStride * e.row + j) * w + kStride * e.col + i) * 4];
          const uint8_t* b = src + (size_t(kStride * e.src_row + j) * w + kStride * e.src_col + i) * 4;
          for (int c = 0; c < 3; ++c) dq[c] += int64_t(a[c]) - int64_t(b[c]);
        }
    for (int j = 0; j < kPatch; ++j) {
      const int y = kStride * e.row + j, sy = kStride * e.src_row + j;
      for (int i = 0; i < kPatch; ++i) {
        const int x = kStride * e.col + i, sx = kStride * e.src_col + i;
        const uint32_t wt = uint32_t(kBlendWeight[i]) * uint32_t(kBlendWeight[j]);
        const size_t p = size_t(y) * w + x;
        const uint8_t* s = src + (size_t(sy) * w + sx) * 4;
        acc[p * 3 + 0] += uint64_t(wt) * s[0];
        acc[p * 3 + 1] += uint64_t(wt) * s[1];
        acc[p * 3 + 2] += uint64_t(wt) * s[2];
        if (shift)
          for (int c = 0; c < 3; ++c) sacc[p * 3 + c] += int64_t(wt) * (36 * int64_t(s[c]) + dq[c]);
        wsum[p] += wt;
      }
    }
  }

  Rgba8Image out = input;
  if (covered) covered->assign(n, 0);
  for (size_t p = 0; p < n; ++p) {
    const uint64_t W = wsum[p];
    if (W == 0) continue;  // covered by no patch: keep the input pixel
    for (int c = 0; c < 3; ++c) out.px[p * 4 + c] = uint8_t((acc[p * 3 + c] + W / 2) / W);
    if (shift) {
      const int64_t W36 = 36 * int64_t(W);
      for (int c = 0; c < 3; ++c) {
        const int64_t num = sacc[p * 3 + c] + W36 / 2;
        const int64_t fl = num >= 0 ? num / W36 : -((-num + W36 - 1) / W36);
        out.px[p * 4 + c] = uint8_t(std::clamp<int64_t>(fl, 0, 255));
      }
    }
    // alpha (px[p*4+3]) stays the input's
    if (covered) (*covered)[p] = 1;
  }
  return out;
}

}  // namespace im
