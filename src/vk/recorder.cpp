#include "vk/recorder.h"

#include <cstring>

#include "vk/check.h"
#include "vk/compute.h"
#include "vk/context.h"

namespace im::vk {

static constexpr uint32_t kSetsPerPool = 256;

Recorder::Recorder(const Context& ctx, uint32_t max_timestamps) : ctx_(ctx), max_ts_(max_timestamps) {
  VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pi.queueFamilyIndex = ctx.queue_family();
  IM_VK_CHECK(vkCreateCommandPool(ctx.device(), &pi, nullptr, &pool_));
  try {
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = pool_;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    IM_VK_CHECK(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_));
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    IM_VK_CHECK(vkCreateFence(ctx.device(), &fi, nullptr, &fence_));
    if (max_ts_ > 0 && ctx.props().limits.timestampComputeAndGraphics) {
      VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = max_ts_ + 1;
      IM_VK_CHECK(vkCreateQueryPool(ctx.device(), &qi, nullptr, &queries_));
    }
  } catch (...) {
    this->~Recorder();
    throw;
  }
}

Recorder::~Recorder() {
  VkDevice d = ctx_.device();
  if (recording_) vkEndCommandBuffer(cmd_);
  reset_pools();
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (fence_) vkDestroyFence(d, fence_, nullptr);
  if (pool_) vkDestroyCommandPool(d, pool_, nullptr);
  queries_ = VK_NULL_HANDLE;
  fence_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
}

void Recorder::reset_pools() {
  for (VkDescriptorPool p : desc_pools_) vkDestroyDescriptorPool(ctx_.device(), p, nullptr);
  desc_pools_.clear();
  sets_in_pool_ = 0;
  staging_.clear();
}

void Recorder::begin() {
  if (recording_) return;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  IM_VK_CHECK(vkBeginCommandBuffer(cmd_, &bi));
  if (queries_) vkCmdResetQueryPool(cmd_, queries_, 0, max_ts_ + 1);
  recording_ = true;
}

void Recorder::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr,
                       0, nullptr);
}

void Recorder::upload(const Buffer& dst, const void* src, size_t bytes, size_t dst_offset) {
  if (bytes == 0) return;
  begin();
  staging_.emplace_back(ctx_, bytes, 0, MemoryUse::Staging);
  std::memcpy(staging_.back().mapped(), src, bytes);
  VkBufferCopy c{0, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, staging_.back().handle(), dst.handle(), 1, &c);
  barrier();
}

void Recorder::fill(const Buffer& dst, uint32_t value, size_t offset, size_t bytes) {
  begin();
  vkCmdFillBuffer(cmd_, dst.handle(), offset, bytes, value);
  barrier();
}

void Recorder::download(const Buffer& src, void* dst, size_t bytes, size_t src_offset) {
  if (bytes == 0) return;
  begin();
  staging_.emplace_back(ctx_, bytes, 0, MemoryUse::Staging);
  VkBufferCopy c{src_offset, 0, bytes};
  vkCmdCopyBuffer(cmd_, src.handle(), staging_.back().handle(), 1, &c);
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
  downloads_.push_back({staging_.size() - 1, dst, bytes});
}

void Recorder::dispatch(const Kernel& k, const std::vector<Binding>& bindings, const void* push, size_t push_bytes,
                        uint32_t gx, uint32_t gy, uint32_t gz) {
  if (bindings.size() != k.bindings().size())
    throw VulkanError("Vulkan: kernel " + k.name() + " takes " + std::to_string(k.bindings().size()) +
                      " bindings, got " + std::to_string(bindings.size()));
  if (push_bytes != k.push_bytes())
    throw VulkanError("Vulkan: kernel " + k.name() + " push-constant size mismatch");
  if (gx == 0 || gy == 0 || gz == 0) return;
  const auto& lim = ctx_.props().limits.maxComputeWorkGroupCount;
  if (gx > lim[0] || gy > lim[1] || gz > lim[2])
    throw VulkanError("Vulkan: kernel " + k.name() + " dispatch exceeds maxComputeWorkGroupCount");
  begin();
  if (desc_pools_.empty() || sets_in_pool_ == kSetsPerPool) {
    VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * 8},
                                    {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, kSetsPerPool * 4},
                                    {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSetsPerPool * 4},
                                    {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, kSetsPerPool * 4}};
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = kSetsPerPool;
    pi.poolSizeCount = 4;
    pi.pPoolSizes = sizes;
    VkDescriptorPool p;
    IM_VK_CHECK(vkCreateDescriptorPool(ctx_.device(), &pi, nullptr, &p));
    desc_pools_.push_back(p);
    sets_in_pool_ = 0;
  }
  VkDescriptorSetLayout sl = k.set_layout();
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = desc_pools_.back();
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &sl;
  VkDescriptorSet set;
  IM_VK_CHECK(vkAllocateDescriptorSets(ctx_.device(), &ai, &set));
  ++sets_in_pool_;

  std::vector<VkWriteDescriptorSet> writes(bindings.size());
  std::vector<VkDescriptorBufferInfo> infos(bindings.size());
  std::vector<VkBufferView> views(bindings.size());
  for (size_t i = 0; i < bindings.size(); ++i) {
    VkDescriptorType t = k.bindings()[i];
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = uint32_t(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = t;
    if (t == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER || t == VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER) {
      views[i] = bindings[i].view;
      writes[i].pTexelBufferView = &views[i];
    } else {
      infos[i] = {bindings[i].buffer, bindings[i].offset, bindings[i].range};
      writes[i].pBufferInfo = &infos[i];
    }
  }
  vkUpdateDescriptorSets(ctx_.device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.pipeline());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cmd_, k.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, uint32_t(push_bytes), push);
  vkCmdDispatch(cmd_, gx, gy, gz);
  barrier();
}

void Recorder::timestamp(const std::string& label) {
  if (!queries_) return;
  if (labels_.size() >= max_ts_) throw VulkanError("Vulkan: Recorder: more timestamps than max_timestamps");
  begin();
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, uint32_t(labels_.size()));
  labels_.push_back(label);
}

void Recorder::submit() {
  begin();
  uint32_t n_ts = uint32_t(labels_.size());
  if (queries_ && n_ts > 0) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, n_ts);
  IM_VK_CHECK(vkEndCommandBuffer(cmd_));
  recording_ = false;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  IM_VK_CHECK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  IM_VK_CHECK(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));
  IM_VK_CHECK(vkResetFences(ctx_.device(), 1, &fence_));
  for (const PendingDownload& d : downloads_) std::memcpy(d.dst, staging_[d.staging].mapped(), d.bytes);
  downloads_.clear();
  stages_.clear();
  if (queries_ && n_ts > 0) {
    std::vector<uint64_t> t(n_ts + 1);
    IM_VK_CHECK(vkGetQueryPoolResults(ctx_.device(), queries_, 0, n_ts + 1, t.size() * 8, t.data(), 8,
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    double period = ctx_.props().limits.timestampPeriod;
    for (uint32_t i = 0; i < n_ts; ++i) stages_.push_back({labels_[i], double(t[i + 1] - t[i]) * period * 1e-6});
  }
  labels_.clear();
  reset_pools();
  IM_VK_CHECK(vkResetCommandBuffer(cmd_, 0));
}

double Recorder::gpu_ms_total() const {
  double s = 0;
  for (auto& st : stages_) s += st.ms;
  return s;
}

}  // namespace im::vk
