// One frame's mouth through the whole Detailization chain on the device:
// crop into the mouth database's frame -> patch search -> overlap blend ->
// Poisson seamless transition -> paste back, with one read-back of the
// finished frame (the issue: "not through PNG files or host copies between
// stages"). The same bytes as the stage-by-stage host chain
// (pipeline/host_chain.h: crop, Detailer(Backend::Vulkan)::run, paste):
// composite::paste_ref(raster, detailed, crop_mask_ref(mask), a) with
// detailed = Detailer::run(crop_ref(raster), crop_mask_ref(mask), opt).
//
// How no stage needs data back before the next:
// - the database-frame mask is computed on the host (composite::
//   crop_mask_ref, the same bytes as the GPU's record_crop_mask), and from
//   it the query patches (searched_patches), `covered` (which pixels a
//   searched patch covers: the query positions alone decide it, not the
//   NNF; shaders/blend.comp's wsum > 0) and Omega (seamless_region), so the
//   Poisson's hierarchy and stencils are built on the host before anything
//   runs;
// - recorded without host round trips: the raster's colour and the crop
//   mask are uploaded, then VkMouthWarp::record_crop -> VkPatchSearch::
//   record_search (the query read from the crop's device buffer) ->
//   record_blend (the NNF stays on the device) -> VkPoisson::solve_device
//   (its start computed on the device; it submits once per batch of
//   V-cycles and reads back only the few-hundred-byte convergence slots) ->
//   VkMouthWarp::record_paste_region -> one read-back of the pasted pixels
//   and their alpha.
// The paste runs over composite::paste_footprint's box only (outside it
// paste_ref gives the raster's bytes with alpha 0, for any detailed image),
// and only that box comes back; the host puts it into a copy of the raster.
// A frame whose crop mask has no pixel > 127 (nothing to detail: paste_ref
// is then the raster with alpha 0) is answered on the host, with no device
// work.
//
// Per frame, seamless: submits = Poisson batches + 1 (2 on every frame
// measured: one batch of 3 V-cycles), downloads = batches + 2 (the slots of
// each batch, a few hundred bytes; the box's pixels; its alpha), + 1 when the
// search pruned (its per-query counts, 8 bytes a query); without seamless one
// submit and 2 downloads (+ 1). On unified memory (lavapipe) the
// downloads are reads of the mapped buffers after the wait
// (vk::Recorder::read_back), not copies. Not thread-safe (one queue, kept
// buffers).
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "composite/mouth_align.h"
#include "core/image.h"
#include "detail/detail.h"
#include "mouthdb/mouth_db.h"

namespace im::vk {
class Context;
}

namespace im::pipeline {

class FrameChain {
 public:
  // Uploads the database once (the MouthDb may be destroyed after) and
  // creates the kernels.
  // `search`: the exact search's mode (detail/search_policy.h); with auto
  // or pruned the bound tables come from the pack or are computed (from the
  // images as they stream, for the path constructor), and a pruned frame
  // reads its counts back (one more download).
  FrameChain(vk::Context& ctx, const MouthDb& db, SearchMode search = SearchMode::Auto);
  // The same from a database directory or pack streamed onto the device
  // (mouthdb's stream_mouth_db): the host never holds it whole.
  FrameChain(vk::Context& ctx, const std::filesystem::path& db, SearchMode search = SearchMode::Auto);
  ~FrameChain();
  FrameChain(const FrameChain&) = delete;
  FrameChain& operator=(const FrameChain&) = delete;

  struct Result {
    Rgba8Image frame;            // exactly composite::paste_ref's frame ...
    std::vector<uint8_t> alpha;  // ... and alpha (width * height bytes)
    // As Detailer::run fills it, except the wall times search_ms, blend_ms,
    // poisson_ms (0: the stages share submits) and search_gpu_ms, which also
    // holds the reduction (as VkSearchTiming::gpu_ms does).
    DetailStats detail;
    // GPU time from timestamps: the crop, the paste, and everything
    // (crop + search + blend + Poisson + paste + the final download copy).
    double crop_gpu_ms = 0, paste_gpu_ms = 0, gpu_ms = 0;
    int submits = 0, downloads = 0;  // queue submits and device -> host copies this frame took
  };

  // `raster`: the frame's colour (RGBA8, full size); `mask`: its inner-mouth
  // mask (width * height bytes, > 127 inside); `a`: the alignment (its
  // database size must be the database's: std::invalid_argument). InputError
  // on the crop/paste references' size errors; std::runtime_error when the
  // Poisson solve does not converge (as Detailer::run).
  Result run(const Rgba8Image& raster, const std::vector<uint8_t>& mask, const composite::MouthAlign& a,
             const DetailOptions& opt);

  int width() const;   // the database's image size
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im::pipeline
