#include "vk/commands.h"

#include <string>

#include "core/fault.h"
#include "vk/context.h"

namespace im::vk {

CommandContext::CommandContext(const Context& ctx, uint32_t timestamps) : ctx_(&ctx), slots_(timestamps) {
  VkDevice d = ctx.device();
  VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pi.queueFamilyIndex = ctx.queue_family();
  pool_ = IM_VK_CREATE(vkCreateCommandPool, d, pi);
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_.get();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  IM_VK_CHECK(vkAllocateCommandBuffers(d, &ai, &cmd_));
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  fence_ = IM_VK_CREATE(vkCreateFence, d, fi);
  if (slots_ > 0) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = slots_;
    queries_ = IM_VK_CREATE(vkCreateQueryPool, d, qi);
  }
}

VkCommandBuffer CommandContext::begin() {
  if (recording_) throw VulkanError("Vulkan: CommandContext::begin while recording");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  IM_VK_CHECK(vkResetCommandBuffer(cmd_, 0));
  IM_VK_CHECK(vkBeginCommandBuffer(cmd_, &bi));
  if (queries_) vkCmdResetQueryPool(cmd_, queries_.get(), 0, slots_);
  recording_ = true;
  return cmd_;
}

void CommandContext::write_timestamp(VkPipelineStageFlagBits stage, uint32_t slot) {
  if (slot >= slots_)
    throw VulkanError("Vulkan: timestamp slot " + std::to_string(slot) + " of " + std::to_string(slots_));
  vkCmdWriteTimestamp(cmd_, stage, queries_.get(), slot);
}

void CommandContext::submit_and_wait() {
  if (!recording_) throw VulkanError("Vulkan: CommandContext::submit_and_wait without begin");
  recording_ = false;
  IM_VK_CHECK(vkEndCommandBuffer(cmd_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  VkDevice d = ctx_->device();
  if (fault_now(Fault::kSubmit))
    throw VulkanError(std::string("Vulkan: vkQueueSubmit failed: VK_ERROR_DEVICE_LOST") + fault_note());
  IM_VK_CHECK(vkQueueSubmit(ctx_->queue(), 1, &si, fence_.get()));
  IM_VK_CHECK(vkWaitForFences(d, 1, fence_.ptr(), VK_TRUE, UINT64_MAX));
  IM_VK_CHECK(vkResetFences(d, 1, fence_.ptr()));
}

std::vector<double> CommandContext::timestamps_ms(uint32_t count) const {
  if (count == 0) return {};
  if (count > slots_)
    throw VulkanError("Vulkan: " + std::to_string(count) + " timestamps asked of " + std::to_string(slots_));
  std::vector<uint64_t> t(count);
  IM_VK_CHECK(vkGetQueryPoolResults(ctx_->device(), queries_.get(), 0, count, t.size() * 8, t.data(), 8,
                                    VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  const double ms_per_tick = double(ctx_->props().limits.timestampPeriod) * 1e-6;
  std::vector<double> ms(count);
  for (uint32_t i = 0; i < count; ++i) ms[i] = double(t[i] - t[0]) * ms_per_tick;
  return ms;
}

void record_host_read_barrier(VkCommandBuffer cmd) {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
}

void submit_once(const Context& ctx, const std::function<void(VkCommandBuffer)>& record) {
  CommandContext cc(ctx);
  record(cc.begin());
  cc.submit_and_wait();
}

}  // namespace im::vk
