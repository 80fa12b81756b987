#include "vk/compute.h"

#include "vk/check.h"
#include "vk/context.h"
#include "vk/shaders.h"

namespace im::vk {

Handle<VkShaderModule> make_shader_module(VkDevice device, const std::string& shader) {
  const shaders::Spirv* sp = shaders::find(shader);
  if (!sp) throw VulkanError("Vulkan: shader '" + shader + "' is not embedded in this build");
  VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  mi.codeSize = sp->words * 4;
  mi.pCode = sp->code;
  return IM_VK_CREATE(vkCreateShaderModule, device, mi);
}

Kernel::Kernel(const Context& ctx, const std::string& shader, std::vector<VkDescriptorType> bindings,
               uint32_t push_bytes, std::vector<uint32_t> spec)
    : name_(shader), bindings_(std::move(bindings)), push_bytes_(push_bytes) {
  VkDevice d = ctx.device();
  module_ = make_shader_module(d, shader);

  std::vector<VkDescriptorSetLayoutBinding> lb(bindings_.size());
  for (size_t i = 0; i < bindings_.size(); ++i)
    lb[i] = {uint32_t(i), bindings_[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  li.bindingCount = uint32_t(lb.size());
  li.pBindings = lb.data();
  set_layout_ = IM_VK_CREATE(vkCreateDescriptorSetLayout, d, li);

  VkPushConstantRange pr{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes_};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 1;
  pli.pSetLayouts = set_layout_.ptr();
  pli.pushConstantRangeCount = push_bytes_ ? 1 : 0;
  pli.pPushConstantRanges = &pr;
  layout_ = IM_VK_CREATE(vkCreatePipelineLayout, d, pli);

  std::vector<VkSpecializationMapEntry> entries(spec.size());
  for (size_t i = 0; i < spec.size(); ++i) entries[i] = {uint32_t(i), uint32_t(i * 4), 4};
  VkSpecializationInfo si{uint32_t(entries.size()), entries.data(), spec.size() * 4, spec.data()};
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module_.get();
  ci.stage.pName = "main";
  ci.stage.pSpecializationInfo = spec.empty() ? nullptr : &si;
  ci.layout = layout_.get();
  VkPipeline p = VK_NULL_HANDLE;
  IM_VK_CHECK(vkCreateComputePipelines(d, VK_NULL_HANDLE, 1, &ci, nullptr, &p));
  pipeline_ = Handle<VkPipeline>(d, p);
}

}  // namespace im::vk
