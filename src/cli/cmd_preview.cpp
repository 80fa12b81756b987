// `innermouth preview`: parses the arguments into a pipeline::PreviewJob
// (src/pipeline/preview_job.h does the work): the quasi-3D inner mouth
// rasterised inside the animated face, frame by frame (issue 5).
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/scene_args.h"
#include "core/error.h"
#include "pipeline/inputs.h"
#include "pipeline/preview_job.h"

namespace im::cli {

Runner setup_preview(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string out, frames, view, size = "1280x720", device;
    bool force = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "preview", "Rasterise the quasi-3D teeth, tongue and wall inside the animated face (paper 5) and write, per "
                 "frame, DIR/colour/, mask/ (inner mouth between the lips), ids/, depth/ (16-bit), mouth/ and "
                 "mouth-mask/ (cropped and aligned to the mouth database's 241x201 frame) and DIR/frames.json");
  a->scene.add_to(c, "Mouth database (directory or pack) whose frame the mouth crops are aligned to (its manifest "
                     "only; default: the dataset's mouth-db/, else 241x201 with version 1's frame)");
  c->add_option("--out", a->out, "Output directory (written in full or not at all)")->required();
  c->add_option("--frames", a->frames,
                "Frames, OpenImageIO's sequence syntax: 7, 10-59, 1-100x5, 3,7,20-30, or A- (to the end); default: all");
  c->add_option("--view", a->view,
                "yaw,pitch in degrees: orbit the camera about the mouth (default: the glTF camera, else 0,0)");
  c->add_option("--size", a->size, "Frame size WxH")->capture_default_str();
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_flag("--force", a->force, "Replace --out if it exists");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    pipeline::PreviewJob job;
    job.inputs = a->scene.files();
    parse_size(a->size, job.width, job.height);
    parse_view(a->view, job.view);
    job.out = a->out;
    job.frames = a->frames;
    job.device = a->device;
    job.force = a->force;
    pipeline::run_preview(job, say_unless(a->quiet));
    return kExitOk;
  };
}

}  // namespace im::cli
