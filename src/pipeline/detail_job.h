// `innermouth detail` as a library call (paper 6): Multi-view Detailization
// (and the Poisson seamless transition) of one frame or of every image of a
// directory, against a mouth database.
#pragma once
#include <filesystem>
#include <string>

#include "core/image.h"
#include "detail/detail.h"
#include "detail/search_policy.h"
#include "pipeline/progress.h"

namespace im::pipeline {

struct DetailJob {
  std::filesystem::path input;  // an image, or a directory of same-sized images (name order)
  std::filesystem::path mask;   // one mask for all frames, or a directory of masks named like the frames
  std::filesystem::path mouth_db, out;
  std::filesystem::path nnf;           // optional: method.md's CSV (a directory of CSVs for a sequence)
  std::filesystem::path before_after;  // optional, single image: input | output side by side
  // optional: object ids in the database frame (preview's mouth-ids/, one
  // file or a directory named like the frames): the teeth are then ids 2-3
  // (else the bright, unsaturated mask pixels) and each frame's colour
  // breakdown (pipeline/fidelity.h colour_breakdown) is computed.
  std::filesystem::path ids;
  std::filesystem::path report;  // optional: per-frame figures as JSON
  DetailOptions options = keep_teeth_options();  // the Poisson transition and the colour variants (issue 14)
  bool cpu = false;  // the CPU references instead of Vulkan
  SearchMode search = SearchMode::Auto;  // the exact search (detail/search_policy.h)
  std::string device;
};

// Outputs are written temp-then-rename as each frame finishes. Throws
// UsageError (inconsistent arguments), InputError (a bad file, a frame of
// another size than the database's) or vk::VulkanError (device; validation
// errors after the last frame).
void run_detail(const DetailJob& job, const Say& say = {});

// "a | b" on a dark background with a 4-pixel gap, for a quick look.
Rgba8Image side_by_side(const Rgba8Image& a, const Rgba8Image& b);

}  // namespace im::pipeline
