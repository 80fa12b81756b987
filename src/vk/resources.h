// Move-only RAII GPU resources. Create/destroy are all-or-nothing: a
// constructor that throws leaves nothing behind.
#pragma once
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <utility>

#include "vk/handle.h"

namespace im::vk {

class Context;

enum class MemoryUse {
  Device,     // device-local; filled and read through the Recorder (staging)
  Staging,    // host-visible, coherent: upload / download staging, mapped
};

class Buffer {
 public:
  Buffer() = default;
  // `usage` gets TRANSFER_SRC|TRANSFER_DST added. Size 0 is rounded up to 4.
  Buffer(const Context& ctx, size_t size, VkBufferUsageFlags usage, MemoryUse use = MemoryUse::Device);
  Buffer(Buffer&& o) noexcept { *this = std::move(o); }
  Buffer& operator=(Buffer&& o) noexcept;

  VkBuffer handle() const { return buffer_.get(); }
  size_t size() const { return size_; }
  // Host pointer when the memory is host-visible (always for Staging; for
  // Device on unified-memory devices such as lavapipe), else nullptr.
  void* mapped() const { return mapped_; }
  explicit operator bool() const { return bool(buffer_); }
  void reset() { *this = Buffer(); }

 private:
  Handle<VkDeviceMemory> memory_;  // before buffer_: destroyed after it
  Handle<VkBuffer> buffer_;
  void* mapped_ = nullptr;
  size_t size_ = 0;
};

// A typed view of a buffer for texelFetch (uniform texel buffer) or
// imageLoad/imageStore (storage texel buffer). `elements` must not exceed
// maxTexelBufferElements.
class BufferView {
 public:
  BufferView() = default;
  BufferView(const Context& ctx, const Buffer& buf, VkFormat format, size_t offset, size_t bytes);
  VkBufferView handle() const { return view_.get(); }
  void reset() { view_.reset(); }

 private:
  Handle<VkBufferView> view_;
};

}  // namespace im::vk
