#include "pipeline/render_warp.h"

#include <algorithm>

#include "composite/mouth_warp_vk.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im::pipeline {

struct MouthWarp::Impl {
  const vk::Context* ctx = nullptr;
  std::unique_ptr<composite::VkMouthWarp> vk;
  std::unique_ptr<vk::Recorder> rec;
  // Kept and grown: the frame's colour and mask, the database-frame crop
  // and mask, the pasted frame and its alpha.
  vk::Buffer frame, mask, db_image, db_mask, db_in, out, alpha;

  void fit(vk::Buffer& b, size_t bytes) {
    bytes = std::max<size_t>(bytes, 4);
    if (!b || b.size() < bytes) b = vk::Buffer(*ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  }
};

MouthWarp::MouthWarp(const vk::Context* ctx) : impl_(std::make_unique<Impl>()) {
  impl_->ctx = ctx;
  if (ctx) {
    impl_->vk = std::make_unique<composite::VkMouthWarp>(*ctx);
    impl_->rec = std::make_unique<vk::Recorder>(*ctx, 4);
  }
}
MouthWarp::~MouthWarp() = default;

MouthWarp::Crop MouthWarp::crop(const Rgba8Image& frame, const std::vector<uint8_t>& mask,
                                const composite::MouthAlign& a, double* gpu_ms) {
  Impl& m = *impl_;
  Crop c;
  if (!m.vk) {
    c.image = composite::crop_ref(frame, a);
    c.mask = composite::crop_mask_ref(mask, frame.width, frame.height, a);
    if (gpu_ms) *gpu_ms = 0;
    return c;
  }
  using W = composite::VkMouthWarp;
  m.fit(m.frame, W::image_bytes(frame.width, frame.height));
  m.fit(m.mask, W::mask_bytes(frame.width, frame.height));
  m.fit(m.db_image, W::image_bytes(a.db_width, a.db_height));
  m.fit(m.db_mask, W::mask_bytes(a.db_width, a.db_height));
  c.image = Rgba8Image(a.db_width, a.db_height);
  c.mask.resize(size_t(a.db_width) * a.db_height);
  vk::Recorder& r = *m.rec;
  r.upload(m.frame, frame.px.data(), frame.px.size());
  r.upload(m.mask, mask.data(), mask.size());
  r.timestamp("crop");
  m.vk->record_crop(r, m.frame, frame.width, frame.height, m.db_image, a);
  m.vk->record_crop_mask(r, m.mask, frame.width, frame.height, m.db_mask, a);
  r.timestamp("download");
  r.download(m.db_image, c.image.px.data(), c.image.px.size());
  r.download(m.db_mask, c.mask.data(), c.mask.size());
  r.submit();
  if (gpu_ms) *gpu_ms = r.stages().empty() ? 0 : r.stages().front().ms;
  return c;
}

PasteResult MouthWarp::paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                             const composite::MouthAlign& a, double* gpu_ms) {
  Impl& m = *impl_;
  if (!m.vk) {
    if (gpu_ms) *gpu_ms = 0;
    return composite::paste_ref(raster, db_image, db_mask, a);
  }
  using W = composite::VkMouthWarp;
  const int w = raster.width, h = raster.height;
  m.fit(m.frame, W::image_bytes(w, h));
  m.fit(m.db_in, W::image_bytes(a.db_width, a.db_height));
  m.fit(m.db_mask, W::mask_bytes(a.db_width, a.db_height));
  m.fit(m.out, W::image_bytes(w, h));
  m.fit(m.alpha, W::mask_bytes(w, h));
  PasteResult p{Rgba8Image(w, h), std::vector<uint8_t>(size_t(w) * h)};
  vk::Recorder& r = *m.rec;
  r.upload(m.frame, raster.px.data(), raster.px.size());
  r.upload(m.db_in, db_image.px.data(), db_image.px.size());
  r.upload(m.db_mask, db_mask.data(), db_mask.size());
  r.timestamp("paste");
  m.vk->record_paste(r, m.frame, w, h, m.db_in, m.db_mask, m.out, m.alpha, a);
  r.timestamp("download");
  r.download(m.out, p.frame.px.data(), p.frame.px.size());
  r.download(m.alpha, p.alpha.data(), p.alpha.size());
  r.submit();
  if (gpu_ms) *gpu_ms = r.stages().empty() ? 0 : r.stages().front().ms;
  return p;
}

}  // namespace im::pipeline
