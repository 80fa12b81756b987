#include "vk/resources.h"

#include "vk/check.h"
#include "vk/context.h"

namespace im::vk {

Buffer::Buffer(const Context& ctx, size_t size, VkBufferUsageFlags usage, MemoryUse use) : device_(ctx.device()) {
  size_ = size == 0 ? 4 : size;
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = size_;
  bi.usage = usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  IM_VK_CHECK(vkCreateBuffer(device_, &bi, nullptr, &buffer_));
  try {
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, buffer_, &req);
    VkMemoryPropertyFlags required, preferred;
    if (use == MemoryUse::Staging) {
      required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
      preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
    } else {
      required = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
      preferred = 0;
    }
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, required, preferred);
    IM_VK_CHECK(vkAllocateMemory(device_, &ai, nullptr, &memory_));
    IM_VK_CHECK(vkBindBufferMemory(device_, buffer_, memory_, 0));
    VkMemoryPropertyFlags flags = ctx.memory().memoryTypes[ai.memoryTypeIndex].propertyFlags;
    if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT))
      IM_VK_CHECK(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
  } catch (...) {
    reset();
    throw;
  }
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    reset();
    std::swap(device_, o.device_);
    std::swap(buffer_, o.buffer_);
    std::swap(memory_, o.memory_);
    std::swap(mapped_, o.mapped_);
    std::swap(size_, o.size_);
  }
  return *this;
}

void Buffer::reset() {
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_) vkFreeMemory(device_, memory_, nullptr);  // unmaps implicitly
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
  size_ = 0;
}

BufferView::BufferView(const Context& ctx, const Buffer& buf, VkFormat format, size_t offset, size_t bytes)
    : device_(ctx.device()) {
  VkBufferViewCreateInfo vi{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  vi.buffer = buf.handle();
  vi.format = format;
  vi.offset = offset;
  vi.range = bytes;
  IM_VK_CHECK(vkCreateBufferView(device_, &vi, nullptr, &view_));
}

BufferView& BufferView::operator=(BufferView&& o) noexcept {
  if (this != &o) {
    reset();
    std::swap(device_, o.device_);
    std::swap(view_, o.view_);
  }
  return *this;
}

void BufferView::reset() {
  if (view_) vkDestroyBufferView(device_, view_, nullptr);
  view_ = VK_NULL_HANDLE;
}

}  // namespace im::vk
