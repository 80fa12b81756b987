// The patch search on Vulkan compute (shaders/patch_search.comp). Same result
// as patch_search_naive, bit for bit. The database is uploaded once, in
// chunks that each fit one texel-buffer view (maxTexelBufferElements) and
// whose |d|^2 table fits one storage-buffer binding (maxStorageBufferRange),
// so any N that fits device memory works (N = 4,096 at 241x201 included).
#pragma once
#include <functional>
#include <memory>
#include <vector>

#include "core/image.h"
#include "detail/grid.h"
#include "detail/patch_bounds.h"
#include "detail/patch_search_pruned.h"
#include "mouthdb/mouth_db.h"
#include "vk/check.h"

namespace im {
namespace vk {
class Buffer;
class Context;
class Recorder;
}  // namespace vk

struct VkSearchTiming {
  double gpu_ms = 0;     // timestamps: search + reduce
  double wall_ms = 0;    // host wall time of search() incl. upload of the query
  // The pruned search (use_bounds): whether it ran, and its counts (all 0
  // when the brute-force kernel ran alone).
  bool pruned = false;
  PrunedStats counts;
};

// Default share of a query's candidates above which its window is left to
// the brute-force kernel on Vulkan (docs/detail.md, "Pruned search").
constexpr double kVkDenseFraction = 0.02;

// The pruned search's tables do not fit this database or device (use_bounds):
// the caller may search by brute force instead. Any other error (a lost
// device, no memory) is not this and must not be taken for it.
class PruneLimitError : public vk::VulkanError {
 public:
  using vk::VulkanError::VulkanError;
};

class VkPatchSearch {
 public:
  // `images_per_slot`: database images one invocation walks through (loop
  // trip count; keep it small). The view's memory need not outlive this call.
  VkPatchSearch(vk::Context& ctx, const MouthDbView& db, int images_per_slot = 16);
  // The same from a database delivered in batches (mouthdb's
  // stream_mouth_db): `produce(sink)` must call sink(first, images) for
  // every image of `count` of `width` x `height`, in order. Each batch is
  // written to the device as it comes (in place where the memory is mapped,
  // else through a batch-sized upload), so the host never holds the whole
  // database.
  using ImageSink = std::function<void(int first, const MouthDbView& images)>;
  VkPatchSearch(vk::Context& ctx, int width, int height, int count, const std::function<void(const ImageSink&)>& produce,
                int images_per_slot = 16);
  ~VkPatchSearch();
  VkPatchSearch(const VkPatchSearch&) = delete;
  VkPatchSearch& operator=(const VkPatchSearch&) = delete;

  // `query`: RGBA8 image of the database's size. `queries` in any order;
  // the result is in the same order.
  std::vector<NnfEntry> search(const uint8_t* query, const std::vector<PatchPos>& queries,
                               VkSearchTiming* timing = nullptr);

  // Overlap blending on the device (shaders/blend*.comp), bit-equal to
  // blend_patches_cpu: the selected patches of `nnf` (one per searched query
  // patch, as search() returns) are blended into `input` (RGBA8, database
  // size). `covered` (optional) gets width*height bytes, 1 where a patch covers.
  // `shift`: mean-shifted patches (blend_patches_cpu's `shift`).
  Rgba8Image blend(const Rgba8Image& input, const std::vector<NnfEntry>& nnf,
                   std::vector<uint8_t>* covered = nullptr, double* gpu_ms = nullptr, bool shift = false);

  // The same search and blend for a frame kept on the device (no host round
  // trip; pipeline/frame_chain.h): recorded into `rec`, nothing submitted.
  // `frame`: the query image in a device buffer in composite/mouth_warp_vk.h's
  // image layout (packed RGBA8, one uint a pixel, row-major, database size),
  // created with STORAGE_BUFFER and UNIFORM_TEXEL_BUFFER usage. `queries`:
  // unique and in row-major order (what searched_patches returns), else
  // std::invalid_argument.
  // record_search writes the NNF to `nnf` (a storage buffer of at least
  // 16 * max(1, queries.size()) bytes): per query, in order, 4 ints image,
  // src_col, src_row, cost (the fields of search()'s NnfEntry after col, row).
  // Marks the timestamps "search" and "reduce" (when `rec` has timestamps).
  void record_search(vk::Recorder& rec, const vk::Buffer& frame, const std::vector<PatchPos>& queries,
                     const vk::Buffer& nnf);
  // record_blend: blend()'s image of `frame` with the patches `nnf` (as
  // record_search writes it for the same `queries`) selects, into `out` (image
  // layout, a storage buffer other than `frame`). Marks "blend". Which pixels
  // a patch covers depends only on `queries` (blend()'s `covered`).
  // Both keep their scratch buffers until the next record_* call: submit
  // `rec` before recording the next frame.
  void record_blend(vk::Recorder& rec, const vk::Buffer& frame, const std::vector<PatchPos>& queries,
                    const vk::Buffer& nnf, const vk::Buffer& out, bool shift = false);
  // After a pruned record_search of `n_queries`: their counts (per query,
  // dense 0/1 and exact costs started) into `flags` when `rec` is submitted
  // (one read-back). false (and `flags` empty) when that search did not prune.
  bool record_read_counts(vk::Recorder& rec, std::vector<uint32_t>& flags, size_t n_queries);
  // Those per-query flags of `queries` (the same list and order) as PrunedStats.
  PrunedStats counts(const std::vector<uint32_t>& flags, const std::vector<PatchPos>& queries) const;

  // The pruned exact search (issue 12; shaders/patch_prune.comp, whose CPU
  // reference is PrunedPatchSearch): uploads the database's bound table
  // (`bounds`, bounds.bytes() of device memory), after which search() and
  // record_search() prune, with the same answer. Queries whose window holds
  // more than `dense_fraction` of their candidates go to the brute-force
  // kernel in the same submit. The guesses read the previous call's field
  // (kept on the device). Throws std::invalid_argument when the table is not
  // this database's, vk::VulkanError when it exceeds the device's
  // texel-buffer limits or the database has more than 4 chunks.
  void use_bounds(const PatchBounds& bounds, double dense_fraction = kVkDenseFraction);
  bool pruning() const;  // use_bounds was called, set_exhaustive(false) and set_mean_removed(false)
  // true: brute force only (the table stays on the device); false: prune.
  void set_exhaustive(bool exhaustive);
  // true: the search in a colour-normalised space (detail/patch_search.h
  // patch_search_mean_removed; shaders/patch_search_mean.comp, compiled on
  // first use), always by brute force (the bound tables bound the plain
  // SSD); false (the default): the plain SSD.
  void set_mean_removed(bool mean_removed);
  // The next search starts without a previous field.
  void forget_previous();
  size_t bound_bytes() const;  // device bytes of the bound table (0 before use_bounds)

  int chunks() const;
  double upload_ms() const;  // time the constructor spent uploading + computing norms

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im
