// Vulkan error checking that is never compiled out: a failing call throws
// VulkanError naming the call, the file and line, and the VkResult.
#pragma once
#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace im::vk {

class VulkanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

const char* result_name(VkResult r);
[[noreturn]] void throw_vk(VkResult r, const char* call, const char* file, int line);

}  // namespace im::vk

#define IM_VK_CHECK(call)                                                          \
  do {                                                                             \
    VkResult im_vk_r_ = (call);                                                    \
    if (im_vk_r_ != VK_SUCCESS) ::im::vk::throw_vk(im_vk_r_, #call, __FILE__, __LINE__); \
  } while (0)
