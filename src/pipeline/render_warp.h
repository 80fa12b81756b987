// The crop into the mouth database's frame and the paste back, on the
// render's backend: Vulkan compute (composite/mouth_warp_vk.h; device
// buffers kept between frames, GPU time from timestamps) or the CPU
// references (composite/mouth_warp.h). Both give the same bytes.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "composite/mouth_align.h"
#include "composite/mouth_warp.h"
#include "core/image.h"

namespace im {
namespace vk {
class Context;
}
}  // namespace im

namespace im::pipeline {

using composite::PasteResult;

class MouthWarp {
 public:
  // `ctx` null: the CPU references.
  explicit MouthWarp(const vk::Context* ctx);
  ~MouthWarp();
  MouthWarp(const MouthWarp&) = delete;
  MouthWarp& operator=(const MouthWarp&) = delete;

  // The frame's colour and inner-mouth mask (width*height bytes, >127
  // inside) in the database's frame. `gpu_ms` (optional) gets the device
  // time (0 on the CPU).
  struct Crop {
    Rgba8Image image;
    std::vector<uint8_t> mask;
  };
  Crop crop(const Rgba8Image& frame, const std::vector<uint8_t>& mask, const composite::MouthAlign& a,
            double* gpu_ms = nullptr);
  PasteResult paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                    const composite::MouthAlign& a, double* gpu_ms = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im::pipeline
