// The mouth crop and paste (composite/mouth_warp.h) on Vulkan compute
// (shaders/mouth_crop.comp, shaders/mouth_paste.comp): the same bytes as
// crop_ref, crop_mask_ref and paste_ref (the coordinate arithmetic is
// `precise` float in the references' operation order, the filter and the
// blend are integers).
//
// Device layouts (storage buffers, created with
// VK_BUFFER_USAGE_STORAGE_BUFFER_BIT):
// - an image: packed RGBA8, one uint a pixel, row-major with no padding, R in
//   the low byte: the bytes of Rgba8Image::px; image_bytes(w, h) bytes;
// - a mask: one byte a pixel, row-major with no padding, packed 4 to a uint
//   (the bytes of a std::vector<uint8_t>), the buffer rounded up to whole
//   words: mask_bytes(w, h) bytes. Kernels that write a mask write the
//   padding bytes of its last word as 0.
//
// The paste kernel runs over the whole frame (every output pixel and alpha
// byte is written; pixels with alpha 0 are copies of the raster): about
// 12 ms of GPU time for 1280 x 720 on the 2-core lavapipe (timestamps,
// warm, more when the machine is loaded); the crop of 241 x 201 about 1 ms.
// record_paste_region runs it over a region only (paste_footprint's).
//
// The record_* functions only record into the caller's Recorder (nothing is
// submitted), so a pipeline can chain raster -> crop -> search -> paste on
// the device; the Recorder's barrier after every dispatch orders them. The
// buffers must stay alive until that Recorder's submit() returns. They throw
// std::invalid_argument when a buffer is smaller than its layout needs or a
// size is not positive. crop, crop_mask and paste are the host conveniences
// (upload, record, one submit, download) and throw InputError on the
// references' size errors. Not thread-safe: one queue.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "composite/mouth_align.h"
#include "composite/mouth_warp.h"
#include "core/image.h"

namespace im::vk {
class Context;
class Recorder;
class Buffer;
}  // namespace im::vk

namespace im::composite {

class VkMouthWarp {
 public:
  // Creates the kernels (the first use of each JIT-compiles it on lavapipe).
  explicit VkMouthWarp(const vk::Context& ctx);
  ~VkMouthWarp();
  VkMouthWarp(const VkMouthWarp&) = delete;
  VkMouthWarp& operator=(const VkMouthWarp&) = delete;

  // Bytes of the device layouts above.
  static size_t image_bytes(int w, int h) { return size_t(w) * size_t(h) * 4; }
  static size_t mask_bytes(int w, int h) { return (size_t(w) * size_t(h) + 3) / 4 * 4; }

  // crop_ref: `frame` (image, frame_w x frame_h) -> `db_image` (image,
  // a.db_width x a.db_height).
  void record_crop(vk::Recorder& rec, const vk::Buffer& frame, int frame_w, int frame_h, const vk::Buffer& db_image,
                   const MouthAlign& a) const;
  // crop_mask_ref: `mask` (mask, w x h; w or h may be 0) -> `db_mask` (mask,
  // a.db_width x a.db_height).
  void record_crop_mask(vk::Recorder& rec, const vk::Buffer& mask, int w, int h, const vk::Buffer& db_mask,
                        const MouthAlign& a) const;
  // paste_ref: `raster` (image, w x h), `db_image` (image) and `db_mask`
  // (mask, both a.db_width x a.db_height) -> `out_frame` (image, w x h) and
  // `out_alpha` (mask, w x h). out_frame and out_alpha must be buffers other
  // than the inputs.
  void record_paste(vk::Recorder& rec, const vk::Buffer& raster, int w, int h, const vk::Buffer& db_image,
                    const vk::Buffer& db_mask, const vk::Buffer& out_frame, const vk::Buffer& out_alpha,
                    const MouthAlign& a) const;
  // record_paste over `region` of the frame only (inside it): `out_frame`
  // (image) and `out_alpha` (mask) are region.w x region.h and hold
  // paste_ref's bytes of those pixels. With region = paste_footprint(...)
  // the rest of the frame is the raster with alpha 0, so a caller can skip
  // computing and reading back the whole frame. std::invalid_argument for an
  // empty region or one that leaves the frame.
  void record_paste_region(vk::Recorder& rec, const vk::Buffer& raster, int w, int h, const vk::Buffer& db_image,
                           const vk::Buffer& db_mask, const vk::Buffer& out_frame, const vk::Buffer& out_alpha,
                           const MouthAlign& a, const PixelBox& region) const;

  // Host conveniences: the references' results, computed on the device.
  Rgba8Image crop(const Rgba8Image& frame, const MouthAlign& a) const;
  std::vector<uint8_t> crop_mask(const std::vector<uint8_t>& mask, int w, int h, const MouthAlign& a) const;
  PasteResult paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                    const MouthAlign& a) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im::composite
