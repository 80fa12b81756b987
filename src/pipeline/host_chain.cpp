#include "pipeline/host_chain.h"

#include <algorithm>
#include <chrono>

#include "composite/mouth_warp_vk.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im::pipeline {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

struct HostChain::Impl {
  vk::Context* ctx = nullptr;
  Detailer det;
  std::unique_ptr<composite::VkMouthWarp> warp;  // null on the CPU
  std::unique_ptr<vk::Recorder> rec;
  // Kept and grown: the frame's colour and mask, the crop and its mask, the
  // detailed image, the pasted frame and its alpha.
  vk::Buffer frame, mask, db_image, db_mask, db_in, out, alpha;

  Impl(vk::Context* c, const MouthDb& db, SearchMode search)
      : ctx(c), det(c, db, c ? Backend::Vulkan : Backend::Cpu, search) {
    if (c) {
      warp = std::make_unique<composite::VkMouthWarp>(*c);
      rec = std::make_unique<vk::Recorder>(*c, 4);
    }
  }
  void fit(vk::Buffer& b, size_t bytes) {
    bytes = std::max<size_t>(bytes, 4);
    if (!b || b.size() < bytes) b = vk::Buffer(*ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  }
  // Runs what is recorded between the two timestamps; the GPU ms of the first stage.
  double submit() {
    rec->submit();
    return rec->stages().empty() ? 0 : rec->stages().front().ms;
  }

  void crop(const Rgba8Image& f, const std::vector<uint8_t>& m, const composite::MouthAlign& a, Result& r) {
    if (!warp) {
      r.crop = composite::crop_ref(f, a);
      r.crop_mask = composite::crop_mask_ref(m, f.width, f.height, a);
      return;
    }
    using W = composite::VkMouthWarp;
    fit(frame, W::image_bytes(f.width, f.height));
    fit(mask, W::mask_bytes(f.width, f.height));
    fit(db_image, W::image_bytes(a.db_width, a.db_height));
    fit(db_mask, W::mask_bytes(a.db_width, a.db_height));
    r.crop = Rgba8Image(a.db_width, a.db_height);
    r.crop_mask.resize(size_t(a.db_width) * a.db_height);
    rec->upload(frame, f.px.data(), f.px.size());
    rec->upload(mask, m.data(), m.size());
    rec->timestamp("crop");
    warp->record_crop(*rec, frame, f.width, f.height, db_image, a);
    warp->record_crop_mask(*rec, mask, f.width, f.height, db_mask, a);
    rec->timestamp("download");
    rec->download(db_image, r.crop.px.data(), r.crop.px.size());
    rec->download(db_mask, r.crop_mask.data(), r.crop_mask.size());
    r.crop_gpu_ms = submit();
  }

  void paste(const Rgba8Image& raster, const Rgba8Image& detailed, const composite::MouthAlign& a, Result& r) {
    if (!warp) {
      r.pasted = composite::paste_ref(raster, detailed, r.crop_mask, a);
      return;
    }
    using W = composite::VkMouthWarp;
    const int w = raster.width, h = raster.height;
    fit(frame, W::image_bytes(w, h));
    fit(db_in, W::image_bytes(a.db_width, a.db_height));
    fit(db_mask, W::mask_bytes(a.db_width, a.db_height));
    fit(out, W::image_bytes(w, h));
    fit(alpha, W::mask_bytes(w, h));
    r.pasted = {Rgba8Image(w, h), std::vector<uint8_t>(size_t(w) * h)};
    rec->upload(frame, raster.px.data(), raster.px.size());
    rec->upload(db_in, detailed.px.data(), detailed.px.size());
    rec->upload(db_mask, r.crop_mask.data(), r.crop_mask.size());
    rec->timestamp("paste");
    warp->record_paste(*rec, frame, w, h, db_in, db_mask, out, alpha, a);
    rec->timestamp("download");
    rec->download(out, r.pasted.frame.px.data(), r.pasted.frame.px.size());
    rec->download(alpha, r.pasted.alpha.data(), r.pasted.alpha.size());
    r.paste_gpu_ms = submit();
  }
};

HostChain::HostChain(vk::Context* ctx, const MouthDb& db, SearchMode search)
    : impl_(std::make_unique<Impl>(ctx, db, search)) {}
HostChain::~HostChain() = default;
int HostChain::width() const { return impl_->det.width(); }
int HostChain::height() const { return impl_->det.height(); }

HostChain::Result HostChain::run(const Rgba8Image& raster, const std::vector<uint8_t>& mask,
                                 const composite::MouthAlign& a, const DetailOptions& opt) {
  Impl& m = *impl_;
  Result r;
  auto t = Clock::now();
  m.crop(raster, mask, a, r);
  r.crop_ms = ms_since(t);
  t = Clock::now();
  const Rgba8Image detailed = m.det.run(r.crop, r.crop_mask, opt, nullptr, &r.detail);
  r.detail_ms = ms_since(t);
  t = Clock::now();
  m.paste(raster, detailed, a, r);
  r.paste_ms = ms_since(t);
  return r;
}

}  // namespace im::pipeline
