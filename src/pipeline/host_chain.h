// The crop -> Detailization -> paste chain stage by stage, each stage its own
// submit with the frame crossing the host between them: with a Vulkan
// context the compute kernels (composite/mouth_warp_vk.h, detail/detail.h;
// device buffers kept between frames, GPU time from timestamps), without
// one the CPU references (crop_ref, CpuPatchSearch, the double Poisson solve,
// paste_ref). `innermouth render --cpu` runs the CPU chain; the Vulkan one is
// the baseline FrameChain (pipeline/frame_chain.h) is tested and
// benchmarked against (the same bytes).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "composite/mouth_align.h"
#include "composite/mouth_warp.h"
#include "core/image.h"
#include "detail/detail.h"
#include "mouthdb/mouth_db.h"

namespace im {
namespace vk {
class Context;
}
}  // namespace im

namespace im::pipeline {

class HostChain {
 public:
  // `ctx` null: the CPU references; `db` must then outlive the chain (the
  // CPU search reads it in place).
  // `search`: the exact search's mode (detail/search_policy.h).
  HostChain(vk::Context* ctx, const MouthDb& db, SearchMode search = SearchMode::Auto);
  ~HostChain();
  HostChain(const HostChain&) = delete;
  HostChain& operator=(const HostChain&) = delete;

  struct Result {
    composite::PasteResult pasted;
    Rgba8Image crop;                 // the database-frame crop ...
    std::vector<uint8_t> crop_mask;  // ... and its mask
    DetailStats detail;
    double crop_ms = 0, detail_ms = 0, paste_ms = 0;  // wall
    double crop_gpu_ms = 0, paste_gpu_ms = 0;         // timestamps (0 on the CPU)
  };
  // `raster`: the frame's colour; `mask`: its inner-mouth mask (w*h bytes,
  // >127 inside); `a`: the alignment to the database's frame.
  Result run(const Rgba8Image& raster, const std::vector<uint8_t>& mask, const composite::MouthAlign& a,
             const DetailOptions& opt);

  int width() const;  // the database's image size
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im::pipeline
