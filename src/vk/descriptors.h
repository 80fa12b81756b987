// Descriptor sets from a growing list of pools (the Recorder's per-submit
// sets, the raster Renderer's texture and storage sets): each pool holds
// `sets_per_pool` sets and, for each of them, `per_set` descriptors of every
// listed type; when the last pool is full the next set comes from a new one.
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "vk/handle.h"

namespace im::vk {

class DescriptorAllocator {
 public:
  DescriptorAllocator() = default;
  // `per_set`: the most descriptors of each type one set may use.
  DescriptorAllocator(VkDevice device, uint32_t sets_per_pool, std::vector<VkDescriptorPoolSize> per_set);

  // A set of `layout`; lives until reset() or the allocator's end.
  VkDescriptorSet allocate(VkDescriptorSetLayout layout);
  // Frees every set allocated so far; the pools are kept for the next ones.
  void reset();

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  uint32_t sets_per_pool_ = 0;
  std::vector<VkDescriptorPoolSize> pool_sizes_;  // per_set * sets_per_pool
  std::vector<Handle<VkDescriptorPool>> pools_;
  size_t current_ = 0;          // the pool sets come from
  uint32_t used_in_current_ = 0;
};

}  // namespace im::vk
