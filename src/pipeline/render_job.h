// `innermouth render` as a library call: the paper's Figure 3 end to end.
// Per frame: the raster pass (face, teeth, tongue on its schedule, wall;
// preview/scene.h), the crop into the mouth database's frame, Multi-view
// Detailization (exact patch search, overlap blending), the Poisson seamless
// transition and the paste back into the full frame under the inner-mouth
// mask (composite/mouth_warp.h). docs/render.md describes the outputs:
//
//   OUT/frames/NNNN.png   the finished frames (or .exr: half RGBA, linear,
//                         plus mask, id and Z channels)
//   OUT/mask/NNNN.png     where the frame differs from the raster (the paste's
//                         alpha; 8-bit)
//   OUT/meta/NNNN.json    the frame's sidecar: the run key, the files' sizes
//                         and hashes, the stage times and statistics
//   OUT/render.json       the run: inputs with sizes and hashes, options,
//                         device, every finished frame's entry, validation
//
// Resume: a frame counts as complete when its file and its sidecar exist, the
// sidecar's key is the current run's (a hash of every input's bytes and of
// every option that changes a pixel) and the file's size and hash match the
// sidecar's; complete frames are skipped. Frames written under another key
// are refused (UsageError) unless `force`, which removes them first, so a
// folder never mixes two renders. Every file is written to a temporary name
// and renamed: no partial file at a final path, whenever the run is killed.
#pragma once
#include <filesystem>
#include <functional>
#include <string>

#include "detail/detail.h"
#include "detail/search_policy.h"
#include "pipeline/inputs.h"
#include "pipeline/progress.h"
#include "preview/scene.h"

namespace im::pipeline {

enum class FrameFormat { Png, Exr };

struct RenderJob {
  InputFiles inputs;  // inputs.mouth_db is required (the whole database is loaded)
  // The timing, when not inputs.syllables: a TextGrid, or text (timed by
  // flite, or aligned to `audio` when given). Converted into OUT/syllables.txt.
  std::filesystem::path textgrid;
  std::string text;
  std::filesystem::path audio;  // the speech: aligned with `text`, muxed into `video` as AAC
  std::filesystem::path out;
  std::string frames;  // core/frame_range.h syntax; empty: every frame
  preview::View view;
  int width = 1280, height = 720;
  bool detail = true;    // false: the raster's frames (no Detailization, no paste)
  // The Poisson transition and the colour variants (detail/detail.h); the
  // default keeps the speaker's teeth (keep_teeth_options, issue 14).
  DetailOptions detail_options = keep_teeth_options();
  FrameFormat format = FrameFormat::Png;
  std::filesystem::path video;  // empty: no video
  bool cpu = false;  // the CPU references for crop, search, blend, Poisson and paste (the raster stays on Vulkan)
  // The exact search: auto, pruned or exhaustive (detail/search_policy.h).
  // The same frames whichever: not part of the run key.
  SearchMode search = SearchMode::Auto;
  std::string device;
  int threads = 0;     // host threads writing files (0: one per core, at most 4); never changes a byte
  bool force = false;  // remove frames of another render from OUT first
};

struct RenderProgress {
  int done = 0, total = 0;  // frames finished (skipped ones included) of the range
  int frame = 0;            // the frame just finished
  bool skipped = false;     // it was complete already
  double fps = 0;           // rendered frames per second so far (skipped ones excluded)
  double eta_s = -1;        // seconds left at that rate; -1: unknown
};
using OnProgress = std::function<void(const RenderProgress&)>;

struct RenderSummary {
  int total = 0, rendered = 0, skipped = 0;
  double seconds = 0;  // wall time of the frame loop
  double fps = 0;      // rendered frames per second
  std::string device;
};

// The syllables of a timing as a file the planner reads: `syllables` when
// given, else `out_file` written from a TextGrid or from text (timed by
// flite, or aligned to `audio`); empty when no timing is given. `command`
// names the writer in the file's comment.
std::filesystem::path timing_syllables(const std::filesystem::path& syllables, const std::filesystem::path& textgrid,
                                       const std::string& text, const std::filesystem::path& audio,
                                       const std::filesystem::path& out_file, const std::string& command);

// Throws UsageError (bad options, frames of another render in OUT without
// force), InputError (a bad input) or vk::VulkanError (device lost, a
// validation error: the run stops after writing every frame finished so far).
RenderSummary run_render(const RenderJob& job, const Say& say = {}, const OnProgress& progress = {});

}  // namespace im::pipeline
