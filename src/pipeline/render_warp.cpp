#include "pipeline/render_warp.h"

namespace im::pipeline {

MouthWarp::MouthWarp(const vk::Context* ctx) : ctx_(ctx) {}
MouthWarp::~MouthWarp() = default;

Rgba8Image MouthWarp::crop(const Rgba8Image& frame, const composite::MouthAlign& a, double*) {
  return composite::crop_to_db(frame, a);
}

std::vector<uint8_t> MouthWarp::crop_mask(const std::vector<uint8_t>& mask, int width, int height,
                                          const composite::MouthAlign& a, double*) {
  return composite::crop_mask_to_db(mask, width, height, a);
}

PasteResult MouthWarp::paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                             const composite::MouthAlign& a, double*) {
  PasteResult r;
  r.frame = composite::paste_from_db(raster, db_image, db_mask, a);
  r.alpha.assign(size_t(raster.width) * raster.height, 0);
  for (size_t i = 0; i < r.alpha.size(); ++i)
    if (!std::equal(r.frame.px.begin() + i * 4, r.frame.px.begin() + i * 4 + 4, raster.px.begin() + i * 4))
      r.alpha[i] = 255;
  return r;
}

}  // namespace im::pipeline
