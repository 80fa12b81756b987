// Real query workloads of the patch search (issue 12), for its benchmark and
// its exactness tests: the rendered mouth crops of the synthetic speaker
// against its own mouth database, and the real-photo example (dlib's
// labelled faces).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

namespace im {
namespace vk {
class Context;
}
}  // namespace im

namespace im::pipeline {

struct SearchFrame {
  int frame = 0;                 // animation frame (or 0 for a single image)
  Rgba8Image crop;               // the query, database size
  std::vector<PatchPos> queries; // searched patches of its mask
};

struct SearchWorkload {
  std::string name;
  MouthDb db;
  std::vector<SearchFrame> frames;  // in animation order (consecutive where the mouth is open)
};

// Every frame of the speaker in `dataset` (a make-dataset directory) that
// shows the inner mouth, rendered at width x height from view (33, 0) as
// `innermouth render` does, cropped to the database frame (crop_ref). At
// most `max_frames` (the first ones), 0: all.
SearchWorkload speaker_workload(const vk::Context& ctx, const std::filesystem::path& dataset, int width, int height,
                                int max_frames);

// The real-photo example (`innermouth example` output, built in `dir` if it
// is not there): its query crop and mask against its mouth database.
SearchWorkload example_workload(const std::filesystem::path& dir);

}  // namespace im::pipeline
