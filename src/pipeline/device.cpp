#include "pipeline/device.h"

#include <cstdlib>

#include "vk/check.h"

namespace im::pipeline {

vk::ContextOptions context_options(const std::string& device) {
  vk::ContextOptions o;
  o.device = device;
  o.validation = std::getenv("INNERMOUTH_VALIDATION") ? vk::Validation::Required : vk::Validation::Off;
  return o;
}

void check_validation(const vk::Context& ctx) {
  if (ctx.validation_errors() > 0)
    throw vk::VulkanError(std::to_string(ctx.validation_errors()) + " Vulkan validation error(s); last: " +
                          ctx.last_validation_error());
}

}  // namespace im::pipeline
