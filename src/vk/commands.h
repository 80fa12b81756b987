// Submitting work: one CommandContext is a command pool with one primary
// command buffer, a fence and a timestamp query pool, reused for every
// submit (the Recorder, the raster Renderer and the image uploads use it;
// nothing else creates command pools or fences).
//
//   vk::CommandContext cc(ctx, /*timestamps=*/2);
//   VkCommandBuffer cmd = cc.begin();           // resets the query slots
//   cc.write_timestamp(VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0);
//   ... record into cmd ...
//   cc.write_timestamp(VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 1);
//   cc.submit_and_wait();
//   double ms = cc.timestamps_ms(2)[1];         // GPU time from slot 0 to 1
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "vk/handle.h"

namespace im::vk {

class Context;

class CommandContext {
 public:
  // `timestamps`: query slots (0: no query pool). Device selection requires
  // timestamps on the context's queue (vk/context.h), so slots always work.
  explicit CommandContext(const Context& ctx, uint32_t timestamps = 0);
  CommandContext(CommandContext&&) = default;
  CommandContext& operator=(CommandContext&&) = delete;

  // Begins a new one-time-submit recording (the command buffer is reset)
  // and resets every query slot. Must not be recording already.
  VkCommandBuffer begin();
  VkCommandBuffer cmd() const { return cmd_; }
  bool recording() const { return recording_; }
  uint32_t timestamp_slots() const { return slots_; }
  // Records a timestamp into `slot` (< timestamp_slots()) once `stage` is done.
  void write_timestamp(VkPipelineStageFlagBits stage, uint32_t slot);
  // Ends the recording, submits it to the context's queue and waits for it.
  void submit_and_wait();
  // Slots 0 .. count-1 of the last submit, in ms after slot 0 (so [0] = 0).
  std::vector<double> timestamps_ms(uint32_t count) const;

 private:
  const Context* ctx_;
  Handle<VkCommandPool> pool_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;  // freed with pool_
  Handle<VkFence> fence_;
  Handle<VkQueryPool> queries_;
  uint32_t slots_ = 0;
  bool recording_ = false;
};

// Records with `record`, submits and waits (one CommandContext, no timestamps).
void submit_once(const Context& ctx, const std::function<void(VkCommandBuffer)>& record);

// Makes earlier transfer writes (copies into a host-visible buffer) visible
// to host reads after the submit has been waited for.
void record_host_read_barrier(VkCommandBuffer cmd);

}  // namespace im::vk
