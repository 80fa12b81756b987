// One compute kernel = one embedded SPIR-V module, its descriptor-set layout
// (set 0, bindings 0..n-1 of the given types) and a push-constant block.
#pragma once
#include <vulkan/vulkan.h>

#include <string>
#include <vector>

#include "vk/handle.h"

namespace im::vk {

class Context;

// A shader module from the embedded SPIR-V named `shader` ("patch_search.comp",
// "raster_mesh.vert"). Throws VulkanError when no shader of that name was
// built.
Handle<VkShaderModule> make_shader_module(VkDevice device, const std::string& shader);

class Kernel {
 public:
  // `shader`: embedded name, e.g. "patch_search.comp". `bindings[i]` is the
  // descriptor type of binding i. `push_bytes`: size of the push-constant
  // block (0 for none). `spec`: values of specialization constants 0..k-1.
  Kernel(const Context& ctx, const std::string& shader, std::vector<VkDescriptorType> bindings,
         uint32_t push_bytes, std::vector<uint32_t> spec = {});

  VkPipeline pipeline() const { return pipeline_.get(); }
  VkPipelineLayout layout() const { return layout_.get(); }
  VkDescriptorSetLayout set_layout() const { return set_layout_.get(); }
  const std::vector<VkDescriptorType>& bindings() const { return bindings_; }
  uint32_t push_bytes() const { return push_bytes_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::vector<VkDescriptorType> bindings_;
  uint32_t push_bytes_ = 0;
  Handle<VkShaderModule> module_;
  Handle<VkDescriptorSetLayout> set_layout_;
  Handle<VkPipelineLayout> layout_;
  Handle<VkPipeline> pipeline_;
};

}  // namespace im::vk
