// One move-only owner for every raw Vulkan object: Handle<VkPipeline> holds
// the pipeline and the VkDevice that destroys it (the VkInstance for a debug
// messenger; nothing for the instance and the device themselves). A class
// that owns several declares them in creation order, so the members'
// reverse destruction order destroys children before what they were made
// from; no hand-written destroy list.
//
//   vk::Handle<VkFence> fence = IM_VK_CREATE(vkCreateFence, device, fence_info);
//   vkWaitForFences(device, 1, fence.ptr(), VK_TRUE, UINT64_MAX);
//
// Command buffers and descriptor sets are not Handles: they are freed with
// their pool.
#pragma once
#include <vulkan/vulkan.h>

#include <cstddef>
#include <type_traits>
#include <utility>

#include "vk/check.h"

namespace im::vk {

// The non-dispatchable handle types must be distinct C++ types (they are on
// 64-bit targets) so that Handle<T> can pick T's destroy call.
static_assert(VK_USE_64_BIT_PTR_DEFINES == 1, "vk::Handle needs 64-bit Vulkan handle types");

// HandleTraits<T>: Parent (what T is destroyed with) and destroy(parent, t).
template <typename T>
struct HandleTraits;

#define IM_VK_DEVICE_CHILD(T, destroy_call)                                   \
  template <>                                                                 \
  struct HandleTraits<T> {                                                    \
    using Parent = VkDevice;                                                  \
    static void destroy(VkDevice d, T h) { destroy_call(d, h, nullptr); }     \
  };
IM_VK_DEVICE_CHILD(VkBuffer, vkDestroyBuffer)
IM_VK_DEVICE_CHILD(VkBufferView, vkDestroyBufferView)
IM_VK_DEVICE_CHILD(VkDeviceMemory, vkFreeMemory)  // unmaps implicitly
IM_VK_DEVICE_CHILD(VkImage, vkDestroyImage)
IM_VK_DEVICE_CHILD(VkImageView, vkDestroyImageView)
IM_VK_DEVICE_CHILD(VkSampler, vkDestroySampler)
IM_VK_DEVICE_CHILD(VkShaderModule, vkDestroyShaderModule)
IM_VK_DEVICE_CHILD(VkDescriptorSetLayout, vkDestroyDescriptorSetLayout)
IM_VK_DEVICE_CHILD(VkDescriptorPool, vkDestroyDescriptorPool)  // frees its sets
IM_VK_DEVICE_CHILD(VkPipelineLayout, vkDestroyPipelineLayout)
IM_VK_DEVICE_CHILD(VkPipeline, vkDestroyPipeline)
IM_VK_DEVICE_CHILD(VkRenderPass, vkDestroyRenderPass)
IM_VK_DEVICE_CHILD(VkFramebuffer, vkDestroyFramebuffer)
IM_VK_DEVICE_CHILD(VkCommandPool, vkDestroyCommandPool)  // frees its command buffers
IM_VK_DEVICE_CHILD(VkFence, vkDestroyFence)
IM_VK_DEVICE_CHILD(VkQueryPool, vkDestroyQueryPool)
#undef IM_VK_DEVICE_CHILD

template <>
struct HandleTraits<VkInstance> {
  using Parent = std::nullptr_t;
  static void destroy(std::nullptr_t, VkInstance i) { vkDestroyInstance(i, nullptr); }
};
template <>
struct HandleTraits<VkDevice> {
  using Parent = std::nullptr_t;
  // Waits for the device's queues first, so nothing is in flight.
  static void destroy(std::nullptr_t, VkDevice d) {
    vkDeviceWaitIdle(d);
    vkDestroyDevice(d, nullptr);
  }
};
template <>
struct HandleTraits<VkDebugUtilsMessengerEXT> {
  using Parent = VkInstance;
  static void destroy(VkInstance i, VkDebugUtilsMessengerEXT m) {
    auto fn = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(i, "vkDestroyDebugUtilsMessengerEXT"));
    if (fn) fn(i, m, nullptr);
  }
};

template <typename T>
class Handle {
 public:
  using Parent = typename HandleTraits<T>::Parent;

  Handle() = default;
  Handle(Parent parent, T handle) : parent_(parent), handle_(handle) {}
  explicit Handle(T handle)
    requires std::is_same_v<Parent, std::nullptr_t>
      : handle_(handle) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : parent_(o.parent_), handle_(std::exchange(o.handle_, T(VK_NULL_HANDLE))) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      parent_ = o.parent_;
      handle_ = std::exchange(o.handle_, T(VK_NULL_HANDLE));
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  T get() const { return handle_; }
  // For calls that take an array of one (vkWaitForFences, pSetLayouts...).
  const T* ptr() const { return &handle_; }
  Parent parent() const { return parent_; }
  explicit operator bool() const { return handle_ != T(VK_NULL_HANDLE); }
  void reset() {
    if (handle_ != T(VK_NULL_HANDLE)) HandleTraits<T>::destroy(parent_, std::exchange(handle_, T(VK_NULL_HANDLE)));
  }

 private:
  Parent parent_{};
  T handle_ = T(VK_NULL_HANDLE);
};

// vkCreateX(device, &info, nullptr, &out) into a Handle; a failure throws
// VulkanError naming `call`, `file` and `line` (use IM_VK_CREATE).
template <typename T, typename Info>
Handle<T> create_handle(VkDevice device, VkResult(VKAPI_PTR* create)(VkDevice, const Info*, const VkAllocationCallbacks*, T*),
                        const Info& info, const char* call, const char* file, int line) {
  T h = T(VK_NULL_HANDLE);
  const VkResult r = create(device, &info, nullptr, &h);
  if (r != VK_SUCCESS) throw_vk(r, call, file, line);
  return Handle<T>(device, h);
}

}  // namespace im::vk

// Creates a device child with one vkCreate* call: IM_VK_CREATE(vkCreateFence, device, info).
#define IM_VK_CREATE(create, device, info) ::im::vk::create_handle(device, create, info, #create, __FILE__, __LINE__)
