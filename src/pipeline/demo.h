// The main job (`innermouth demo`): every stage on generated and real
// material, through the library calls the commands use.
#pragma once
#include <filesystem>
#include <string>

#include "pipeline/progress.h"

namespace im::pipeline {

struct DemoJob {
  std::filesystem::path out = "out/demo";
  std::string device;
  bool cpu = false;  // CPU references for Detailization; the raster preview (Vulkan only) is skipped
};

// Writes into `out`: the real dlib example (mouth-db/, query.png, mask.png),
// the synthetic speaker (dataset/, regenerated), its tongue schedule
// (plan.json), the inner-mouth preview of every frame from the front
// (preview/, as `preview --view 33,0`) and Detailization of the example
// (result.png, before-after.png, nnf.csv). Throws like the stages do.
void run_demo(const DemoJob& job, const Say& say = {});

}  // namespace im::pipeline
