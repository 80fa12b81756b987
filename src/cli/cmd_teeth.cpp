// `innermouth teeth`: parses the arguments into a pipeline::TeethJob (src/
// pipeline/teeth_job.h does the work): one frontal teeth photo -> the upper
// and lower teeth textures, a debug overlay and the quasi-3D teeth model as
// glTF (paper 5.1).
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "pipeline/teeth_job.h"

namespace im::cli {

Runner setup_teeth(CLI::App& app) {
  struct Args {
    std::string image, landmarks, out, predictor = teeth::ExtractOptions{}.predictor.string();
    bool force = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "teeth", "Teeth from one frontal photo (paper 5.1): landmarks (dlib's 68-point predictor, or --landmarks), mean "
               "shift to split the rows, incisor tips -> DIR/upper.png, lower.png (alpha = tooth), overlay.png, "
               "teeth.glb (ten elliptic-cylinder layers per row), teeth.json");
  c->add_option("--image", a->image, "The teeth photo (lips parted, rows visible)")->required();
  c->add_option("--landmarks", a->landmarks,
                "iBUG-68 landmarks sidecar (docs/formats.md, \"Teeth photo\"); default: detect them with dlib");
  c->add_option("--predictor", a->predictor, "dlib shape predictor model")->capture_default_str();
  c->add_option("--out", a->out, "Output directory (written in full or not at all)")->required();
  c->add_flag("--force", a->force, "Replace --out if it exists");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    const pipeline::TeethResult r = pipeline::run_teeth({a->image, a->landmarks, a->out, a->predictor, a->force});
    const teeth::TeethExtraction& ex = r.extraction;
    if (!a->quiet) {
      std::fprintf(stderr, "innermouth teeth: landmarks %s; eye distance %.1f px; upper tip (%.1f, %.1f)",
                   ex.landmarks_detected ? "detected (dlib)" : "from the file", ex.eye_distance_px, ex.upper.tip.x,
                   ex.upper.tip.y);
      if (ex.lower.found)
        std::fprintf(stderr, ", lower tip (%.1f, %.1f)", ex.lower.tip.x, ex.lower.tip.y);
      else
        std::fprintf(stderr, ", no lower teeth visible (the model has the upper row only)");
      std::fprintf(stderr, " -> %s\n", a->out.c_str());
    }
    return kExitOk;
  };
}

}  // namespace im::cli
