#include "vk/recorder.h"

#include <cstring>

#include "vk/check.h"
#include "vk/compute.h"
#include "vk/context.h"

namespace im::vk {

// Descriptors a pool holds per set, enough for any kernel of this project.
static constexpr uint32_t kSetsPerPool = 256;
static const std::vector<VkDescriptorPoolSize> kKernelSetSizes = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 8},
                                                                  {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 4},
                                                                  {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 4},
                                                                  {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, 4}};

Recorder::Recorder(const Context& ctx, uint32_t max_timestamps)
    : ctx_(ctx),
      max_ts_(max_timestamps),
      cc_(ctx, max_timestamps > 0 ? max_timestamps + 1 : 0),
      sets_(ctx.device(), kSetsPerPool, kKernelSetSizes) {}

VkCommandBuffer Recorder::cmd() {
  return cc_.recording() ? cc_.cmd() : cc_.begin();
}

void Recorder::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cc_.cmd(), VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr,
                       0, nullptr);
}

void Recorder::upload(const Buffer& dst, const void* src, size_t bytes, size_t dst_offset) {
  if (bytes == 0) return;
  VkCommandBuffer cb = cmd();
  staging_.emplace_back(ctx_, bytes, 0, MemoryUse::Staging);
  std::memcpy(staging_.back().mapped(), src, bytes);
  VkBufferCopy c{0, dst_offset, bytes};
  vkCmdCopyBuffer(cb, staging_.back().handle(), dst.handle(), 1, &c);
  barrier();
}

void Recorder::fill(const Buffer& dst, uint32_t value, size_t offset, size_t bytes) {
  vkCmdFillBuffer(cmd(), dst.handle(), offset, bytes, value);
  barrier();
}

void Recorder::download(const Buffer& src, void* dst, size_t bytes, size_t src_offset) {
  if (bytes == 0) return;
  VkCommandBuffer cb = cmd();
  staging_.emplace_back(ctx_, bytes, 0, MemoryUse::Staging);
  VkBufferCopy c{src_offset, 0, bytes};
  vkCmdCopyBuffer(cb, src.handle(), staging_.back().handle(), 1, &c);
  record_host_read_barrier(cb);
  downloads_.push_back({staging_.size() - 1, dst, bytes});
  ++downloads_done_;
}

void Recorder::read_back(const Buffer& src, void* dst, size_t bytes, size_t src_offset) {
  if (!src.mapped()) {
    download(src, dst, bytes, src_offset);
    return;
  }
  if (bytes == 0) return;
  if (src_offset > src.size() || bytes > src.size() - src_offset)
    throw VulkanError("Vulkan: Recorder::read_back past the end of the buffer");
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd(), VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  reads_.push_back({static_cast<const uint8_t*>(src.mapped()) + src_offset, dst, bytes});
  ++downloads_done_;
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
  VkCommandBuffer cb = cmd();
  const VkDescriptorSet set = sets_.allocate(k.set_layout());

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
  vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, k.pipeline());
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, k.layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cb, k.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, uint32_t(push_bytes), push);
  vkCmdDispatch(cb, gx, gy, gz);
  barrier();
}

void Recorder::timestamp(const std::string& label) {
  if (max_ts_ == 0) return;
  if (labels_.size() >= max_ts_) throw VulkanError("Vulkan: Recorder: more timestamps than max_timestamps");
  cmd();  // begun, so the mark lands in this submit
  cc_.write_timestamp(VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, uint32_t(labels_.size()));
  labels_.push_back(label);
}

void Recorder::submit() {
  cmd();
  const uint32_t n_ts = uint32_t(labels_.size());
  if (n_ts > 0) cc_.write_timestamp(VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, n_ts);
  try {
    cc_.submit_and_wait();
  } catch (...) {
    // Nothing of this recording may reach the next submit (its host
    // pointers may be gone by then).
    downloads_.clear();
    reads_.clear();
    labels_.clear();
    sets_.reset();
    staging_.clear();
    throw;
  }
  ++submits_;
  for (const PendingDownload& d : downloads_) std::memcpy(d.dst, staging_[d.staging].mapped(), d.bytes);
  downloads_.clear();
  for (const PendingRead& r : reads_) std::memcpy(r.dst, r.src, r.bytes);
  reads_.clear();
  stages_.clear();
  if (n_ts > 0) {
    const std::vector<double> ms = cc_.timestamps_ms(n_ts + 1);
    for (uint32_t i = 0; i < n_ts; ++i) stages_.push_back({labels_[i], ms[i + 1] - ms[i]});
    if (keep_history_) history_.insert(history_.end(), stages_.begin(), stages_.end());
  }
  labels_.clear();
  sets_.reset();
  staging_.clear();
}

double Recorder::history_ms(const std::string& label) const {
  double s = 0;
  for (auto& st : history_)
    if (st.label == label) s += st.ms;
  return s;
}

double Recorder::gpu_ms_total() const {
  double s = 0;
  for (auto& st : stages_) s += st.ms;
  return s;
}

}  // namespace im::vk
