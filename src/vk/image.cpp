#include "vk/image.h"

#include <cstring>
#include <string>

#include "vk/check.h"
#include "vk/commands.h"
#include "vk/context.h"
#include "vk/resources.h"

namespace im::vk {

size_t copy_texel_bytes(VkFormat f) {
  switch (f) {
    case VK_FORMAT_R8_UNORM:
    case VK_FORMAT_R8_UINT:
    case VK_FORMAT_S8_UINT: return 1;
    case VK_FORMAT_R16_UINT:
    case VK_FORMAT_R16_UNORM:
    case VK_FORMAT_R16_SFLOAT:
    case VK_FORMAT_D16_UNORM:
    case VK_FORMAT_D16_UNORM_S8_UINT: return 2;
    case VK_FORMAT_R8G8B8A8_UNORM:
    case VK_FORMAT_R8G8B8A8_SRGB:
    case VK_FORMAT_B8G8R8A8_UNORM:
    case VK_FORMAT_B8G8R8A8_SRGB:
    case VK_FORMAT_R32_UINT:
    case VK_FORMAT_R32_SINT:
    case VK_FORMAT_R32_SFLOAT:
    case VK_FORMAT_D32_SFLOAT:
    case VK_FORMAT_D32_SFLOAT_S8_UINT:  // depth aspect: 4 bytes
    case VK_FORMAT_X8_D24_UNORM_PACK32:
    case VK_FORMAT_D24_UNORM_S8_UINT: return 4;
    case VK_FORMAT_R32G32_SFLOAT: return 8;
    case VK_FORMAT_R32G32B32A32_SFLOAT:
    case VK_FORMAT_R32G32B32A32_UINT: return 16;
    default: throw VulkanError("Vulkan: image format " + std::to_string(int(f)) + " is not handled by vk::Image");
  }
}

bool is_depth_format(VkFormat f) {
  return f == VK_FORMAT_D16_UNORM || f == VK_FORMAT_D16_UNORM_S8_UINT || f == VK_FORMAT_D32_SFLOAT ||
         f == VK_FORMAT_D32_SFLOAT_S8_UINT || f == VK_FORMAT_X8_D24_UNORM_PACK32 || f == VK_FORMAT_D24_UNORM_S8_UINT;
}

bool has_stencil(VkFormat f) {
  return f == VK_FORMAT_D16_UNORM_S8_UINT || f == VK_FORMAT_D32_SFLOAT_S8_UINT || f == VK_FORMAT_D24_UNORM_S8_UINT;
}

VkImageAspectFlags view_aspect(VkFormat f) {
  if (!is_depth_format(f)) return VK_IMAGE_ASPECT_COLOR_BIT;
  return VK_IMAGE_ASPECT_DEPTH_BIT | (has_stencil(f) ? VK_IMAGE_ASPECT_STENCIL_BIT : 0);
}

VkImageAspectFlags copy_aspect(VkFormat f) {
  return is_depth_format(f) ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT;
}

void record_transition(VkCommandBuffer cmd, VkImage image, VkFormat format, VkImageLayout from, VkImageLayout to) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {view_aspect(format), 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, 0, 0, nullptr, 0,
                       nullptr, 1, &b);
}

static VkFormatFeatureFlags features_for(VkImageUsageFlags usage) {
  VkFormatFeatureFlags f = VK_FORMAT_FEATURE_TRANSFER_SRC_BIT | VK_FORMAT_FEATURE_TRANSFER_DST_BIT;
  if (usage & VK_IMAGE_USAGE_SAMPLED_BIT) f |= VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT;
  if (usage & VK_IMAGE_USAGE_STORAGE_BIT) f |= VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT;
  if (usage & VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT) f |= VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT;
  if (usage & VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT) f |= VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT;
  return f;
}

Image::Image(const Context& ctx, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage)
    : format_(format), width_(width), height_(height) {
  VkDevice d = ctx.device();
  if (width == 0 || height == 0) throw VulkanError("Vulkan: vk::Image of size 0");
  const auto& lim = ctx.props().limits;
  if (width > lim.maxImageDimension2D || height > lim.maxImageDimension2D)
    throw VulkanError("Vulkan: vk::Image " + std::to_string(width) + "x" + std::to_string(height) +
                      " exceeds maxImageDimension2D");
  copy_texel_bytes(format);  // throws for unhandled formats
  usage |= VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  VkFormatProperties fp;
  vkGetPhysicalDeviceFormatProperties(ctx.physical(), format, &fp);
  const VkFormatFeatureFlags need = features_for(usage);
  if ((fp.optimalTilingFeatures & need) != need)
    throw VulkanError("Vulkan: format " + std::to_string(int(format)) + " lacks the features for this image usage");
  VkImageCreateInfo ii{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ii.imageType = VK_IMAGE_TYPE_2D;
  ii.format = format;
  ii.extent = {width, height, 1};
  ii.mipLevels = 1;
  ii.arrayLayers = 1;
  ii.samples = VK_SAMPLE_COUNT_1_BIT;
  ii.tiling = VK_IMAGE_TILING_OPTIMAL;
  ii.usage = usage;
  ii.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ii.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  // A throw below leaves nothing behind: each member is a Handle.
  image_ = IM_VK_CREATE(vkCreateImage, d, ii);
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(d, image_.get(), &req);
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0);
  memory_ = IM_VK_CREATE(vkAllocateMemory, d, ai);
  IM_VK_CHECK(vkBindImageMemory(d, image_.get(), memory_.get(), 0));
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = image_.get();
  vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vi.format = format;
  vi.subresourceRange = {view_aspect(format), 0, 1, 0, 1};
  view_ = IM_VK_CREATE(vkCreateImageView, d, vi);
}

Image& Image::operator=(Image&& o) noexcept {
  if (this != &o) {
    view_ = std::move(o.view_);  // view, image, memory: children first
    image_ = std::move(o.image_);
    memory_ = std::move(o.memory_);
    format_ = std::exchange(o.format_, VK_FORMAT_UNDEFINED);
    width_ = std::exchange(o.width_, 0);
    height_ = std::exchange(o.height_, 0);
    layout_ = std::exchange(o.layout_, VK_IMAGE_LAYOUT_UNDEFINED);
  }
  return *this;
}

void Image::record_copy_to(VkCommandBuffer cmd, const Buffer& dst) const {
  VkBufferImageCopy c{};
  c.imageSubresource = {copy_aspect(format_), 0, 0, 1};
  c.imageExtent = {width_, height_, 1};
  vkCmdCopyImageToBuffer(cmd, image_.get(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, dst.handle(), 1, &c);
}

void Image::record_copy_from(VkCommandBuffer cmd, const Buffer& src) const {
  VkBufferImageCopy c{};
  c.imageSubresource = {copy_aspect(format_), 0, 0, 1};
  c.imageExtent = {width_, height_, 1};
  vkCmdCopyBufferToImage(cmd, src.handle(), image_.get(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &c);
}

void Image::upload(const Context& ctx, const void* data, size_t bytes, VkImageLayout final_layout) {
  if (!image_) throw VulkanError("Vulkan: upload to an empty vk::Image");
  if (bytes != host_bytes())
    throw VulkanError("Vulkan: vk::Image upload of " + std::to_string(bytes) + " bytes, expected " +
                      std::to_string(host_bytes()));
  Buffer staging(ctx, bytes, 0, MemoryUse::Staging);
  std::memcpy(staging.mapped(), data, bytes);
  submit_once(ctx, [&](VkCommandBuffer cmd) {
    // UNDEFINED as the old layout: the whole image is overwritten.
    record_transition(cmd, image_.get(), format_, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    record_copy_from(cmd, staging);
    record_transition(cmd, image_.get(), format_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, final_layout);
  });
  layout_ = final_layout;
}

std::vector<uint8_t> Image::download(const Context& ctx) {
  if (!image_) throw VulkanError("Vulkan: download from an empty vk::Image");
  if (layout_ == VK_IMAGE_LAYOUT_UNDEFINED) throw VulkanError("Vulkan: download of a vk::Image never written");
  const size_t bytes = host_bytes();
  Buffer staging(ctx, bytes, 0, MemoryUse::Staging);
  const VkImageLayout back = layout_;
  submit_once(ctx, [&](VkCommandBuffer cmd) {
    if (back != VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL)
      record_transition(cmd, image_.get(), format_, back, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    record_copy_to(cmd, staging);
    record_host_read_barrier(cmd);
    if (back != VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL)
      record_transition(cmd, image_.get(), format_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, back);
  });
  std::vector<uint8_t> out(bytes);
  std::memcpy(out.data(), staging.mapped(), bytes);
  return out;
}

Sampler::Sampler(const Context& ctx) {
  VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  si.magFilter = VK_FILTER_LINEAR;
  si.minFilter = VK_FILTER_LINEAR;
  si.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  si.addressModeU = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  si.addressModeV = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  si.minLod = 0.0f;
  si.maxLod = 0.0f;
  si.unnormalizedCoordinates = VK_FALSE;
  sampler_ = IM_VK_CREATE(vkCreateSampler, ctx.device(), si);
}

}  // namespace im::vk
