// `innermouth teeth`: one frontal teeth photo -> the upper and lower teeth
// textures, a debug overlay and the quasi-3D teeth model as glTF (paper 5.1).
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "core/staged_dir.h"
#include "formats/teeth.h"
#include "model/teeth_model.h"
#include "teeth/teeth.h"

namespace im::cli {

namespace {

nlohmann::ordered_json row_json(const teeth::TeethRow& r, const model::TeethRowModel& m, const char* file) {
  nlohmann::ordered_json j;
  j["found"] = r.found;
  if (!r.found) return j;
  j["texture"] = file;
  j["rect"] = {r.x0, r.y0, r.x1, r.y1};
  j["tip"] = {r.tip.x, r.tip.y};
  j["tooth_pixels"] = r.tooth_pixels;
  j["model"] = {{"X0", m.X0}, {"X1", m.X1}, {"Y0", m.Y0}, {"Y1", m.Y1}, {"A", m.A}, {"centre_z", m.centre_z}};
  nlohmann::ordered_json layers = nlohmann::ordered_json::array();
  for (int k = 0; k < model::kTeethLayers; ++k) layers.push_back({{"a", m.a[k]}, {"b", m.b[k]}});
  j["model"]["layers"] = layers;
  return j;
}

}  // namespace

// The extraction summary written as teeth.json (also used by preview).
std::string teeth_summary_json(const teeth::TeethExtraction& ex, const model::TeethModel& m,
                               const std::string& image) {
  nlohmann::ordered_json j;
  j["format"] = "innermouth-teeth";
  j["version"] = 1;
  j["image"] = image;
  j["width"] = ex.width;
  j["height"] = ex.height;
  j["landmarks"] = ex.landmarks_detected ? "dlib shape_predictor_68_face_landmarks" : "file";
  j["eye_right"] = {ex.eye_right.x, ex.eye_right.y};
  j["eye_left"] = {ex.eye_left.x, ex.eye_left.y};
  j["eye_distance_px"] = ex.eye_distance_px;
  j["centre_x"] = ex.centre_x;
  j["split_y"] = ex.split_y;
  j["units"] = "model coordinates in eye units (the photo's eye distance = 1)";
  j["upper"] = row_json(ex.upper, m.upper, "upper.png");
  j["lower"] = row_json(ex.lower, m.lower, "lower.png");
  nlohmann::ordered_json pts = nlohmann::ordered_json::array();
  for (const auto& p : ex.landmarks) pts.push_back({p.x, p.y});
  j["points"] = pts;
  return j.dump(2) + "\n";
}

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
    StagedDir out(a->out, a->force);
    const TeethInput in = load_teeth(a->image, a->landmarks);
    teeth::ExtractOptions eo;
    eo.predictor = a->predictor;
    const teeth::TeethExtraction ex = teeth::extract_teeth(in, eo);
    const model::TeethModel m = model::build_teeth_model(ex);
    write_image_atomic(out / "upper.png", ex.upper.texture);
    if (ex.lower.found) write_image_atomic(out / "lower.png", ex.lower.texture);
    write_image_atomic(out / "overlay.png", teeth::draw_overlay(in.image, ex));
    model::write_teeth_gltf(m, out / "teeth.glb");
    write_text_atomic(out / "teeth.json", teeth_summary_json(ex, m, std::filesystem::path(a->image).filename().string()));
    out.commit();
    if (!a->quiet) {
      std::fprintf(stderr, "innermouth teeth: landmarks %s; eye distance %.1f px; upper tip (%.1f, %.1f)",
                   ex.landmarks_detected ? "detected (dlib)" : "from the file", ex.eye_distance_px, ex.upper.tip.x,
                   ex.upper.tip.y);
      if (ex.lower.found)
        std::fprintf(stderr, ", lower tip (%.1f, %.1f)", ex.lower.tip.x, ex.lower.tip.y);
      else
        std::fprintf(stderr, ", no lower teeth visible (the model has the upper row only)");
      std::fprintf(stderr, " -> %s\n", out.out().c_str());
    }
    return kExitOk;
  };
}

}  // namespace im::cli
