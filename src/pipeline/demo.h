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
  bool cpu = false;  // CPU references for crop, Detailization, Poisson and paste (the raster stays on Vulkan)
  int compare_frames = 4;  // rows of compare.png
};

// Writes into `out`: the real dlib example (mouth-db/, query.png, mask.png)
// and its Detailization (result.png, before-after.png, nnf.csv); the
// synthetic speaker (dataset/, regenerated) and its tongue schedule
// (plan.json); the whole method on every frame at 1280x720 from the paper's
// 33 degree view (render/, as `render --dataset dataset --view 33,0`, and
// render.mp4); and compare.png: the mouths of a few of the widest-open
// frames as the raster alone, after Detailization without the seamless
// transition, and after the full method (the paper's Fig. 10 for this
// speaker), keeping the speaker's teeth (the default) and the paper's way;
// remedies.png: the widest frame in the database's frame through each of
// issue 14's remedies (from preview's crops in remedies-preview/). Throws
// like the stages do.
void run_demo(const DemoJob& job, const Say& say = {});

}  // namespace im::pipeline
