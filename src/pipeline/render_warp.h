// The crop into the mouth database's frame and the paste back, on the
// render's backend: Vulkan compute (composite/mouth_warp_vk.h) or the CPU
// references (composite/mouth_warp.h).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "composite/mouth_align.h"
#include "core/image.h"

namespace im {
namespace vk {
class Context;
}
}  // namespace im

namespace im::pipeline {

struct PasteResult {
  Rgba8Image frame;
  std::vector<uint8_t> alpha;  // width * height: 0 where the frame is the raster's
};

class MouthWarp {
 public:
  // `ctx` null: the CPU references.
  explicit MouthWarp(const vk::Context* ctx);
  ~MouthWarp();
  // `gpu_ms` (optional) gets the device time added (0 on the CPU).
  Rgba8Image crop(const Rgba8Image& frame, const composite::MouthAlign& a, double* gpu_ms = nullptr);
  std::vector<uint8_t> crop_mask(const std::vector<uint8_t>& mask, int width, int height,
                                 const composite::MouthAlign& a, double* gpu_ms = nullptr);
  PasteResult paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                    const composite::MouthAlign& a, double* gpu_ms = nullptr);

 private:
  const vk::Context* ctx_;
};

}  // namespace im::pipeline
