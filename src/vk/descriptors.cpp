#include "vk/descriptors.h"

namespace im::vk {

DescriptorAllocator::DescriptorAllocator(VkDevice device, uint32_t sets_per_pool,
                                         std::vector<VkDescriptorPoolSize> per_set)
    : device_(device), sets_per_pool_(sets_per_pool), pool_sizes_(std::move(per_set)) {
  if (sets_per_pool_ == 0 || pool_sizes_.empty()) throw VulkanError("Vulkan: DescriptorAllocator with empty pools");
  for (VkDescriptorPoolSize& s : pool_sizes_) s.descriptorCount *= sets_per_pool_;
}

VkDescriptorSet DescriptorAllocator::allocate(VkDescriptorSetLayout layout) {
  if (pools_.empty() || used_in_current_ == sets_per_pool_) {
    if (!pools_.empty()) ++current_;
    if (current_ == pools_.size()) {
      VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      pi.maxSets = sets_per_pool_;
      pi.poolSizeCount = uint32_t(pool_sizes_.size());
      pi.pPoolSizes = pool_sizes_.data();
      pools_.push_back(IM_VK_CREATE(vkCreateDescriptorPool, device_, pi));
    }
    used_in_current_ = 0;
  }
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pools_[current_].get();
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  IM_VK_CHECK(vkAllocateDescriptorSets(device_, &ai, &set));
  ++used_in_current_;
  return set;
}

void DescriptorAllocator::reset() {
  for (const Handle<VkDescriptorPool>& p : pools_) IM_VK_CHECK(vkResetDescriptorPool(device_, p.get(), 0));
  current_ = 0;
  used_in_current_ = 0;
}

}  // namespace im::vk
