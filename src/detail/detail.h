// The Detailization stage as one call (the thin host driver): patch search,
// overlap blending and (optionally) the Poisson seamless transition of one
// frame against a mouth database already on the device.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "detail/grid.h"
#include "detail/patch_search_pruned.h"
#include "detail/search_policy.h"
#include "mouthdb/mouth_db.h"

namespace im {
namespace vk {
class Context;
}

enum class Backend {
  Vulkan,  // GLSL compute on the selected Vulkan device (default)
  Cpu,     // the CPU references (fast patch search, integer blend, double Poisson)
};

struct DetailOptions {
  bool seamless = true;  // run the Poisson seamless transition
  // The Poisson correction on luminance only (issue 14): f = g + Y(h) (1, 1, 1)
  // with h = f_rgb - g the per-channel solution's correction and Y the Rec.
  // 601 weights; the chroma stays the blend's (the guide's). false: the
  // paper's per-channel transition.
  bool luma_poisson = false;
  // Mean-shifted patches (issue 14): each selected patch is moved by its
  // query patch's mean colour minus its own before blending (detail/blend.h),
  // so the blend keeps the frame's colour and takes the database's detail.
  // The search is unchanged. false: the paper's blend.
  bool shift_patches = false;
  // Omega's boundary moved off the mask's edge (issue 14): the mask grown
  // (> 0) or shrunk (< 0) by this many pixels of the database frame before
  // the Poisson region is made (detail/poisson.h seamless_region_band). Only
  // the mask's pixels are pasted either way. 0: the paper's.
  int poisson_band = 0;
  // Omega grown further to where the frame and the patches agree (issue 14):
  // >= 0, the tolerance in levels (detail/poisson.h seamless_region_agree);
  // -1: off (the paper's).
  int poisson_agree = -1;
  // The search in a colour-normalised space (issue 14): each query patch and
  // candidate compared with their mean colours removed (detail/patch_search.h
  // patch_search_mean_removed), always by brute force. With shift_patches
  // the chosen patch then takes the query's mean. false: the paper's SSD.
  bool mean_removed_search = false;
};

// The two behaviours the commands choose between (docs/detail.md, issue 14):
// - paper_detail_options(): the paper's (DetailOptions{}): the database's
//   patches as found, the per-channel transition on the mask's edge;
// - keep_teeth_options(): the speaker's teeth kept: mean-shifted patches,
//   the luminance-only transition, its boundary 2 pixels past the mask and
//   then grown to where frame and patches agree within 12 levels. The
//   default of `render`, `detail` and `demo` (rendered animation, where the
//   raster shows the speaker's own teeth lit); `restore` and `eval` (real
//   footage, Table 6) default to the paper's.
DetailOptions paper_detail_options();
DetailOptions keep_teeth_options();

// The Poisson region the Detailer solves on for these options: the mask's
// pixels covered by a patch (seamless_region), moved by poisson_band, grown
// by poisson_agree (which reads the frame and the guide; the others read
// the mask and the coverage only). w*h bytes, nonzero inside.
std::vector<uint8_t> detail_region(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& mask,
                                   const std::vector<uint8_t>& covered, const DetailOptions& opt);

struct DetailStats {
  size_t searched = 0;     // query patches searched
  double search_ms = 0;    // wall ms of the patch search
  double blend_ms = 0;
  double poisson_ms = 0;
  double gpu_ms = 0;       // GPU time from timestamps (Vulkan backend): the sum of the three below
  double search_gpu_ms = 0, blend_gpu_ms = 0, poisson_gpu_ms = 0;
  int poisson_iterations = 0;  // V-cycles of the GPU multigrid (0 on the CPU: direct solve)
  double poisson_error_estimate = -1;  // the multigrid's error estimate (levels); -1: none (CPU direct solve)
  int poisson_unknowns = 0;    // |Omega|
  // The search (issue 12): whether this frame pruned, and its counts (0 on
  // a brute-force frame).
  bool pruned = false;
  PrunedStats counts;
};

class Detailer {
 public:
  // Uploads the database once (Vulkan) or re-lays it (CPU). `ctx` may be
  // null for Backend::Cpu. With Backend::Cpu the blend reads `db` itself, so
  // `db` must outlive the Detailer (it is not copied).
  // `search`: which exact search the frames run (detail/search_policy.h);
  // with auto or pruned the bound tables come from the database's pack or
  // are computed here (patch_bounds_of), and each frame's guesses read the
  // previous run's field.
  Detailer(vk::Context* ctx, const MouthDb& db, Backend backend, SearchMode search = SearchMode::Auto);
  ~Detailer();
  Detailer(const Detailer&) = delete;
  Detailer& operator=(const Detailer&) = delete;

  // `frame`: RGBA8 of the database's size; `mask`: width*height bytes (>127
  // = inner mouth). Returns the detailed frame; `nnf` (optional) receives the
  // nearest-neighbour field in method.md's row-major order.
  Rgba8Image run(const Rgba8Image& frame, const std::vector<uint8_t>& mask, const DetailOptions& opt,
                 std::vector<NnfEntry>* nnf = nullptr, DetailStats* stats = nullptr);

  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im
