// The Vulkan context every command opens, set up one way: the device asked
// for (--device or INNERMOUTH_DEVICE, handled by vk::Context), the Khronos
// validation layer required when INNERMOUTH_VALIDATION is set, and the
// validation check that ends every run.
#pragma once
#include <string>

#include "vk/context.h"

namespace im::pipeline {

vk::ContextOptions context_options(const std::string& device);

// Throws vk::VulkanError ("N Vulkan validation error(s); last: ...", exit 3)
// when the validation layer reported any error on `ctx`.
void check_validation(const vk::Context& ctx);

}  // namespace im::pipeline
