#include "vk/resources.h"

#include "vk/context.h"

namespace im::vk {

Buffer::Buffer(const Context& ctx, size_t size, VkBufferUsageFlags usage, MemoryUse use) {
  VkDevice d = ctx.device();
  const size_t bytes = size == 0 ? 4 : size;
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = bytes;
  bi.usage = usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  Handle<VkBuffer> buffer = IM_VK_CREATE(vkCreateBuffer, d, bi);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(d, buffer.get(), &req);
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
  Handle<VkDeviceMemory> memory = IM_VK_CREATE(vkAllocateMemory, d, ai);
  IM_VK_CHECK(vkBindBufferMemory(d, buffer.get(), memory.get(), 0));
  VkMemoryPropertyFlags flags = ctx.memory().memoryTypes[ai.memoryTypeIndex].propertyFlags;
  if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT))
    IM_VK_CHECK(vkMapMemory(d, memory.get(), 0, VK_WHOLE_SIZE, 0, &mapped_));
  // Nothing below throws: the members take over only a complete buffer.
  memory_ = std::move(memory);
  buffer_ = std::move(buffer);
  size_ = bytes;
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    buffer_ = std::move(o.buffer_);  // destroyed before the memory it was bound to
    memory_ = std::move(o.memory_);
    mapped_ = std::exchange(o.mapped_, nullptr);
    size_ = std::exchange(o.size_, 0);
  }
  return *this;
}

BufferView::BufferView(const Context& ctx, const Buffer& buf, VkFormat format, size_t offset, size_t bytes) {
  VkBufferViewCreateInfo vi{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  vi.buffer = buf.handle();
  vi.format = format;
  vi.offset = offset;
  vi.range = bytes;
  view_ = IM_VK_CREATE(vkCreateBufferView, ctx.device(), vi);
}

}  // namespace im::vk
