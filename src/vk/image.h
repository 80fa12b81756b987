// Move-only RAII 2D images (device-local, optimal tiling, one mip level, one
// layer) with an image view, host upload/download through staging buffers,
// and a linear clamp-to-edge sampler. Used by the raster pass (textures and
// attachments).
#pragma once
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "vk/handle.h"

namespace im::vk {

class Context;
class Buffer;

// Bytes per texel of the aspect that a buffer<->image copy moves (the depth
// aspect alone for depth/stencil formats); throws VulkanError for formats this
// layer does not handle.
size_t copy_texel_bytes(VkFormat format);
bool is_depth_format(VkFormat format);
bool has_stencil(VkFormat format);
// The aspect a view of the whole image uses (DEPTH|STENCIL for combined formats).
VkImageAspectFlags view_aspect(VkFormat format);
// The aspect copied to/from buffers (DEPTH alone for depth formats).
VkImageAspectFlags copy_aspect(VkFormat format);

// Records a layout transition of the whole image with a conservative
// all-commands barrier (correct for any earlier/later use; not the fastest).
void record_transition(VkCommandBuffer cmd, VkImage image, VkFormat format, VkImageLayout from, VkImageLayout to);

class Image {
 public:
  Image() = default;
  // `usage` gets TRANSFER_SRC|TRANSFER_DST added. Throws VulkanError when
  // the format does not support the usage with optimal tiling.
  Image(const Context& ctx, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage);
  Image(Image&& o) noexcept { *this = std::move(o); }
  Image& operator=(Image&& o) noexcept;

  VkImage handle() const { return image_.get(); }
  VkImageView view() const { return view_.get(); }
  VkFormat format() const { return format_; }
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  // Bytes of a tightly packed host copy (width * height * copy_texel_bytes).
  size_t host_bytes() const { return size_t(width_) * height_ * copy_texel_bytes(format_); }
  // The layout the image is in between the helpers below (they keep it up to
  // date; code that records its own transitions must call set_layout).
  VkImageLayout layout() const { return layout_; }
  void set_layout(VkImageLayout l) { layout_ = l; }
  explicit operator bool() const { return bool(image_); }
  void reset() { *this = Image(); }

  // Copies `bytes` (must equal host_bytes(), rows packed top to bottom) into
  // the image and leaves it in `final_layout`. Submits and waits.
  void upload(const Context& ctx, const void* data, size_t bytes,
              VkImageLayout final_layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  // Reads the whole image (the depth aspect for depth formats) back to the
  // host; the layout is restored afterwards. Submits and waits.
  std::vector<uint8_t> download(const Context& ctx);

  // Recording forms for callers with their own command buffer: the image
  // must be in TRANSFER_SRC_OPTIMAL (copy_to) / TRANSFER_DST_OPTIMAL (copy_from).
  void record_copy_to(VkCommandBuffer cmd, const Buffer& dst) const;
  void record_copy_from(VkCommandBuffer cmd, const Buffer& src) const;

 private:
  // In creation order: destroyed view, image, memory.
  Handle<VkDeviceMemory> memory_;
  Handle<VkImage> image_;
  Handle<VkImageView> view_;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  uint32_t width_ = 0, height_ = 0;
  VkImageLayout layout_ = VK_IMAGE_LAYOUT_UNDEFINED;
};

// Linear min/mag filtering, clamp-to-edge, no mipmaps, normalised coordinates.
class Sampler {
 public:
  Sampler() = default;
  explicit Sampler(const Context& ctx);
  VkSampler handle() const { return sampler_.get(); }
  void reset() { sampler_.reset(); }

 private:
  Handle<VkSampler> sampler_;
};

}  // namespace im::vk
