#include "pipeline/teeth_job.h"

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/staged_dir.h"

namespace im::pipeline {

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

void write_teeth_outputs(const std::filesystem::path& dir, const TeethInput& in, const teeth::TeethExtraction& ex,
                         const model::TeethModel& m, const std::string& image_name, bool with_gltf) {
  std::filesystem::create_directories(dir);
  write_image_atomic(dir / "upper.png", ex.upper.texture);
  if (ex.lower.found) write_image_atomic(dir / "lower.png", ex.lower.texture);
  write_image_atomic(dir / "overlay.png", teeth::draw_overlay(in.image, ex));
  if (with_gltf) model::write_teeth_gltf(m, dir / "teeth.glb");
  write_text_atomic(dir / "teeth.json", teeth_summary_json(ex, m, image_name));
}

TeethResult run_teeth(const TeethJob& job) {
  StagedDir out(job.out, job.force);
  const TeethInput in = load_teeth(job.image, job.landmarks);
  teeth::ExtractOptions eo;
  eo.predictor = job.predictor;
  TeethResult r{teeth::extract_teeth(in, eo), {}};
  r.model = model::build_teeth_model(r.extraction);
  write_teeth_outputs(out.path(), in, r.extraction, r.model, job.image.filename().string(), true);
  out.commit();
  return r;
}

}  // namespace im::pipeline
