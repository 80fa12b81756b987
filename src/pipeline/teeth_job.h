// `innermouth teeth` as a library call (paper 5.1): one frontal teeth photo
// -> the rows' textures, the debug overlay, the quasi-3D model as glTF and
// teeth.json (docs/formats.md "Teeth").
#pragma once
#include <filesystem>
#include <string>

#include "formats/teeth.h"
#include "model/teeth_model.h"
#include "teeth/teeth.h"

namespace im::pipeline {

// teeth.json: the extraction and the model's numbers; `image` is the photo's
// file name as recorded.
std::string teeth_summary_json(const teeth::TeethExtraction& ex, const model::TeethModel& m, const std::string& image);

// Writes upper.png, lower.png (when the lower row was found), overlay.png,
// teeth.json and, with_gltf, teeth.glb into `dir` (created).
void write_teeth_outputs(const std::filesystem::path& dir, const TeethInput& in, const teeth::TeethExtraction& ex,
                         const model::TeethModel& m, const std::string& image_name, bool with_gltf);

struct TeethJob {
  std::filesystem::path image, landmarks, out;
  std::filesystem::path predictor = teeth::ExtractOptions{}.predictor;
  bool force = false;
};
struct TeethResult {
  teeth::TeethExtraction extraction;
  model::TeethModel model;
};
// The whole command: `out` written in full or not at all.
TeethResult run_teeth(const TeethJob& job);

}  // namespace im::pipeline
