#include "detail/grid.h"

#include <string>

namespace im {

std::vector<PatchPos> searched_patches(const Grid& g, const uint8_t* mask) {
  std::vector<PatchPos> out;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      bool hit = false;
      for (int y = 3 * r; y < 3 * r + kPatch && !hit; ++y)
        for (int x = 3 * c; x < 3 * c + kPatch; ++x)
          if (mask[size_t(y) * g.width + x] > kMaskThreshold) { hit = true; break; }
      if (hit) out.push_back({c, r});
    }
  return out;
}

std::string nnf_to_csv(const std::vector<NnfEntry>& nnf) {
  std::string s = "col,row,image,src_col,src_row,cost\n";
  s.reserve(s.size() + nnf.size() * 24);
  for (const NnfEntry& e : nnf) {
    s += std::to_string(e.col) + ',' + std::to_string(e.row) + ',' + std::to_string(e.image) + ',' +
         std::to_string(e.src_col) + ',' + std::to_string(e.src_row) + ',' + std::to_string(e.cost) + '\n';
  }
  return s;
}

}  // namespace im
