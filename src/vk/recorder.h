// Records uploads, dispatches, barriers, timestamps and downloads into one
// command buffer and submits once (never vkQueueWaitIdle per dispatch).
//
//   Recorder rec(ctx);
//   rec.upload(buf, data, bytes);             // staged; copied at execution
//   rec.timestamp("search");
//   rec.dispatch(kernel, {Binding::buffer(buf), Binding::texel(view)}, &pc, sizeof pc, gx, gy);
//   rec.download(out, host_ptr, bytes);       // host_ptr filled by submit()
//   rec.submit();                             // waits; then stage_ms() etc.
//
// A global memory barrier is placed after every transfer and dispatch, so
// each operation sees the results of all earlier ones.
#pragma once
#include <vulkan/vulkan.h>

#include <cstddef>
#include <string>
#include <vector>

#include "vk/commands.h"
#include "vk/descriptors.h"
#include "vk/resources.h"

namespace im::vk {

class Context;
class Kernel;

struct Binding {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkBufferView view = VK_NULL_HANDLE;
  size_t offset = 0, range = VK_WHOLE_SIZE;
  static Binding buffer_of(const Buffer& b, size_t offset = 0, size_t range = VK_WHOLE_SIZE) {
    return {b.handle(), VK_NULL_HANDLE, offset, range};
  }
  static Binding texel(const BufferView& v) { return {VK_NULL_HANDLE, v.handle(), 0, 0}; }
};

class Recorder {
 public:
  explicit Recorder(const Context& ctx, uint32_t max_timestamps = 64);

  // Copies `bytes` from `src` now into a staging buffer; the copy into `dst`
  // at `dst_offset` happens in order with the other recorded work.
  void upload(const Buffer& dst, const void* src, size_t bytes, size_t dst_offset = 0);
  void fill(const Buffer& dst, uint32_t value, size_t offset = 0, size_t bytes = VK_WHOLE_SIZE);
  void dispatch(const Kernel& k, const std::vector<Binding>& bindings, const void* push, size_t push_bytes,
                uint32_t gx, uint32_t gy = 1, uint32_t gz = 1);
  // `dst` is written when submit() returns.
  void download(const Buffer& src, void* dst, size_t bytes, size_t src_offset = 0);
  // Like download(), but `dst` gets what `src` holds at the END of the
  // submit (so nothing recorded after may write those bytes): when `src` is
  // host-visible (unified memory, lavapipe) they are read straight from its
  // mapping after the wait, with no staging buffer and no copy command (a
  // fresh staging buffer and the copy cost about 15 ms for 4 MB on the
  // 2-core lavapipe machine); otherwise it is download(). Counted as a
  // download either way.
  void read_back(const Buffer& src, void* dst, size_t bytes, size_t src_offset = 0);
  // Marks a point in GPU time; stage i is the time between mark i and mark
  // i+1 (the last stage ends at submit).
  void timestamp(const std::string& label);

  // Ends, submits, waits, fills downloads and reads timestamps. The
  // recorder can then be reused (it starts a new command buffer).
  void submit();

  struct Stage {
    std::string label;
    double ms;
  };
  // GPU time per marked stage of the last submit (empty when
  // max_timestamps is 0).
  const std::vector<Stage>& stages() const { return stages_; }
  double gpu_ms_total() const;

  // With keep_history(true), the stages of every submit since the last
  // clear_history(), in order: for work that spans several submits (a chain
  // whose Poisson solve submits in batches), where stages() only has the
  // last one. Off by default (a long-lived recorder would grow it forever).
  void keep_history(bool on) { keep_history_ = on; }
  const std::vector<Stage>& history() const { return history_; }
  // GPU ms of the history's stages labelled `label`.
  double history_ms(const std::string& label) const;
  void clear_history() { history_.clear(); }

  // Queue submits and downloads (device -> host copies) made so far, for
  // counting what a piece of work costs: take the difference.
  int submits() const { return submits_; }
  int downloads() const { return downloads_done_; }

 private:
  // The command buffer, begun on first use after a submit.
  VkCommandBuffer cmd();
  void barrier();

  const Context& ctx_;
  uint32_t max_ts_ = 0;
  CommandContext cc_;          // max_ts_ + 1 timestamp slots (the last closes the last stage)
  DescriptorAllocator sets_;   // one set a dispatch, freed after each submit
  std::vector<Buffer> staging_;
  struct PendingDownload {
    size_t staging;
    void* dst;
    size_t bytes;
  };
  std::vector<PendingDownload> downloads_;
  struct PendingRead {
    const void* src;
    void* dst;
    size_t bytes;
  };
  std::vector<PendingRead> reads_;  // read_back from host-visible buffers
  std::vector<std::string> labels_;
  std::vector<Stage> stages_;
  std::vector<Stage> history_;
  bool keep_history_ = false;
  int submits_ = 0, downloads_done_ = 0;
};

}  // namespace im::vk
