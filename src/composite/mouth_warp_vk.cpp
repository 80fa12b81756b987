// The mouth crop and paste on Vulkan compute (composite/mouth_warp_vk.h).
#include "composite/mouth_warp_vk.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "composite/mouth_warp_check.h"
#include "mouth_warp_config.h"
#include "vk/compute.h"
#include "vk/context.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im::composite {

namespace {

struct PC {
  MW_PC_FIELDS
};
static_assert(sizeof(PC) == 64);

PC make_pc(const glm::mat3& m, int src_w, int src_h, int dst_w, int dst_h, size_t items) {
  PC pc{};
  pc.m00 = m[0][0];
  pc.m01 = m[0][1];
  pc.m10 = m[1][0];
  pc.m11 = m[1][1];
  pc.m20 = m[2][0];
  pc.m21 = m[2][1];
  pc.src_w = src_w;
  pc.src_h = src_h;
  pc.dst_w = dst_w;
  pc.dst_h = dst_h;
  pc.items = int(items);
  pc.reg_w = dst_w;  // the paste's region: the whole output
  pc.reg_h = dst_h;
  return pc;
}

constexpr int64_t kMaxPixels = int64_t(1) << 28;  // keeps every index of the shaders within int

void check_size(int w, int h, bool zero_ok, const char* what, const char* name) {
  const bool bad = zero_ok ? (w < 0 || h < 0) : (w <= 0 || h <= 0);
  if (bad || int64_t(w) * int64_t(h) > kMaxPixels)
    throw std::invalid_argument(std::string("VkMouthWarp::") + what + ": bad " + name + " size " +
                                detail::size_text(w, h));
}

void check_buffer(const vk::Buffer& b, size_t need, const char* what, const char* name) {
  if (!b || b.size() < need)
    throw std::invalid_argument(std::string("VkMouthWarp::") + what + ": the " + name + " buffer has " +
                                std::to_string(b ? b.size() : 0) + " bytes, needs " + std::to_string(need));
}

// Binding of the first `bytes` of `b` (at least one word).
vk::Binding bind(const vk::Buffer& b, size_t bytes) { return vk::Binding::buffer_of(b, 0, std::max<size_t>(bytes, 4)); }

}  // namespace

struct VkMouthWarp::Impl {
  const vk::Context& ctx;
  vk::Kernel crop_k, crop_mask_k, paste_k;
  explicit Impl(const vk::Context& c)
      : ctx(c),
        crop_k(c, "mouth_crop.comp", {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
               uint32_t(sizeof(PC)), {0u}),
        crop_mask_k(c, "mouth_crop.comp", {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
                    uint32_t(sizeof(PC)), {1u}),
        paste_k(c, "mouth_paste.comp",
                {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                 VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                 VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
                uint32_t(sizeof(PC))) {}

  // Every binding must fit one storage-buffer range.
  void check_range(size_t bytes, const char* what) const {
    if (bytes > ctx.props().limits.maxStorageBufferRange)
      throw std::invalid_argument(std::string("VkMouthWarp::") + what + ": " + std::to_string(bytes) +
                                  " bytes exceed maxStorageBufferRange");
  }

  // `items` invocations of MW_LOCAL a group, spilling into y beyond
  // maxComputeWorkGroupCount[0] groups (the shaders skip the excess).
  void dispatch(vk::Recorder& rec, const vk::Kernel& k, const std::vector<vk::Binding>& b, const PC& pc,
                size_t items) const {
    const size_t groups = (items + MW_LOCAL - 1) / MW_LOCAL;
    if (groups == 0) return;
    const size_t gx = std::min<size_t>(groups, ctx.props().limits.maxComputeWorkGroupCount[0]);
    const size_t gy = (groups + gx - 1) / gx;
    rec.dispatch(k, b, &pc, sizeof pc, uint32_t(gx), uint32_t(gy));
  }
};

VkMouthWarp::VkMouthWarp(const vk::Context& ctx) : impl_(std::make_unique<Impl>(ctx)) {}
VkMouthWarp::~VkMouthWarp() = default;

void VkMouthWarp::record_crop(vk::Recorder& rec, const vk::Buffer& frame, int frame_w, int frame_h,
                              const vk::Buffer& db_image, const MouthAlign& a) const {
  check_size(frame_w, frame_h, false, "record_crop", "frame");
  check_size(a.db_width, a.db_height, false, "record_crop", "database");
  const size_t src = image_bytes(frame_w, frame_h), dst = image_bytes(a.db_width, a.db_height);
  check_buffer(frame, src, "record_crop", "frame");
  check_buffer(db_image, dst, "record_crop", "database image");
  impl_->check_range(std::max(src, dst), "record_crop");
  const size_t items = size_t(a.db_width) * size_t(a.db_height);
  impl_->dispatch(rec, impl_->crop_k, {bind(frame, src), bind(db_image, dst)},
                  make_pc(a.to_frame, frame_w, frame_h, a.db_width, a.db_height, items), items);
}

void VkMouthWarp::record_crop_mask(vk::Recorder& rec, const vk::Buffer& mask, int w, int h, const vk::Buffer& db_mask,
                                   const MouthAlign& a) const {
  check_size(w, h, true, "record_crop_mask", "mask");
  check_size(a.db_width, a.db_height, false, "record_crop_mask", "database");
  const size_t src = mask_bytes(w, h), dst = mask_bytes(a.db_width, a.db_height);
  check_buffer(mask, std::max<size_t>(src, 4), "record_crop_mask", "mask");
  check_buffer(db_mask, dst, "record_crop_mask", "database mask");
  impl_->check_range(std::max(src, dst), "record_crop_mask");
  const size_t items = dst / 4;
  impl_->dispatch(rec, impl_->crop_mask_k, {bind(mask, src), bind(db_mask, dst)},
                  make_pc(a.to_frame, w, h, a.db_width, a.db_height, items), items);
}

void VkMouthWarp::record_paste(vk::Recorder& rec, const vk::Buffer& raster, int w, int h, const vk::Buffer& db_image,
                               const vk::Buffer& db_mask, const vk::Buffer& out_frame, const vk::Buffer& out_alpha,
                               const MouthAlign& a) const {
  check_size(w, h, false, "record_paste", "frame");
  record_paste_region(rec, raster, w, h, db_image, db_mask, out_frame, out_alpha, a, {0, 0, w, h});
}

void VkMouthWarp::record_paste_region(vk::Recorder& rec, const vk::Buffer& raster, int w, int h,
                                      const vk::Buffer& db_image, const vk::Buffer& db_mask,
                                      const vk::Buffer& out_frame, const vk::Buffer& out_alpha, const MouthAlign& a,
                                      const PixelBox& region) const {
  check_size(w, h, false, "record_paste", "frame");
  check_size(a.db_width, a.db_height, false, "record_paste", "database");
  if (region.w <= 0 || region.h <= 0 || region.x < 0 || region.y < 0 || region.x > w - region.w ||
      region.y > h - region.h)
    throw std::invalid_argument("VkMouthWarp::record_paste_region: the region " + detail::size_text(region.w, region.h) +
                                " at (" + std::to_string(region.x) + "," + std::to_string(region.y) +
                                ") is empty or leaves the " + detail::size_text(w, h) + " frame");
  const size_t img = image_bytes(w, h);
  const size_t out_img = image_bytes(region.w, region.h), alpha = mask_bytes(region.w, region.h);
  const size_t db_img = image_bytes(a.db_width, a.db_height), db_m = mask_bytes(a.db_width, a.db_height);
  check_buffer(raster, img, "record_paste", "raster");
  check_buffer(db_image, db_img, "record_paste", "database image");
  check_buffer(db_mask, db_m, "record_paste", "database mask");
  check_buffer(out_frame, out_img, "record_paste", "output frame");
  check_buffer(out_alpha, alpha, "record_paste", "output alpha");
  for (const vk::Buffer* o : {&out_frame, &out_alpha})
    for (const vk::Buffer* in : {&raster, &db_image, &db_mask})
      if (o->handle() == in->handle())
        throw std::invalid_argument("VkMouthWarp::record_paste: an output buffer is also an input");
  if (out_frame.handle() == out_alpha.handle())
    throw std::invalid_argument("VkMouthWarp::record_paste: the output frame and alpha share a buffer");
  impl_->check_range(std::max(img, db_img), "record_paste");
  const size_t items = alpha / 4;
  PC pc = make_pc(a.to_db, a.db_width, a.db_height, w, h, items);
  pc.reg_x = region.x;
  pc.reg_y = region.y;
  pc.reg_w = region.w;
  pc.reg_h = region.h;
  impl_->dispatch(rec, impl_->paste_k,
                  {bind(raster, img), bind(db_image, db_img), bind(db_mask, db_m), bind(out_frame, out_img),
                   bind(out_alpha, alpha)},
                  pc, items);
}

Rgba8Image VkMouthWarp::crop(const Rgba8Image& frame, const MouthAlign& a) const {
  detail::check_crop(frame, a, "VkMouthWarp::crop");
  const vk::Context& c = impl_->ctx;
  const size_t src = image_bytes(frame.width, frame.height);
  vk::Buffer in(c, src, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer out(c, image_bytes(a.db_width, a.db_height), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  Rgba8Image r(a.db_width, a.db_height);
  vk::Recorder rec(c, 0);
  rec.upload(in, frame.px.data(), src);
  record_crop(rec, in, frame.width, frame.height, out, a);
  rec.download(out, r.px.data(), r.px.size());
  rec.submit();
  return r;
}

std::vector<uint8_t> VkMouthWarp::crop_mask(const std::vector<uint8_t>& mask, int w, int h,
                                            const MouthAlign& a) const {
  detail::check_crop_mask(mask, w, h, a, "VkMouthWarp::crop_mask");
  const vk::Context& c = impl_->ctx;
  vk::Buffer in(c, std::max<size_t>(mask_bytes(w, h), 4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer out(c, mask_bytes(a.db_width, a.db_height), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  std::vector<uint8_t> r(size_t(a.db_width) * size_t(a.db_height));
  vk::Recorder rec(c, 0);
  rec.upload(in, mask.data(), mask.size());
  record_crop_mask(rec, in, w, h, out, a);
  rec.download(out, r.data(), r.size());
  rec.submit();
  return r;
}

PasteResult VkMouthWarp::paste(const Rgba8Image& raster, const Rgba8Image& db_image,
                               const std::vector<uint8_t>& db_mask, const MouthAlign& a) const {
  detail::check_paste(raster, db_image, db_mask, a, "VkMouthWarp::paste");
  const vk::Context& c = impl_->ctx;
  const int w = raster.width, h = raster.height;
  const VkBufferUsageFlags u = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  vk::Buffer in(c, image_bytes(w, h), u), db_in(c, db_image.px.size(), u),
      mask_in(c, mask_bytes(a.db_width, a.db_height), u), out(c, image_bytes(w, h), u),
      alpha_out(c, mask_bytes(w, h), u);
  PasteResult r{Rgba8Image(w, h), std::vector<uint8_t>(size_t(w) * size_t(h))};
  vk::Recorder rec(c, 0);
  rec.upload(in, raster.px.data(), raster.px.size());
  rec.upload(db_in, db_image.px.data(), db_image.px.size());
  rec.upload(mask_in, db_mask.data(), db_mask.size());
  record_paste(rec, in, w, h, db_in, mask_in, out, alpha_out, a);
  rec.download(out, r.frame.px.data(), r.frame.px.size());
  rec.download(alpha_out, r.alpha.data(), r.alpha.size());
  rec.submit();
  return r;
}

}  // namespace im::composite
