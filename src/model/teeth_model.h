// The quasi-3D teeth model (paper 5.1.2, method.md "Teeth"): per row, ten
// stacked elliptic-cylinder surfaces with the same centre, each textured
// with the row's teeth image.
//
// Row space ("eye units": the photo's eye distance is 1): origin at the
// row's incisor centre tip, X to the subject's left (image right), Y up,
// Z toward the viewer. The dental arch is the front half of an ellipse in
// the X-Z plane; its MAJOR axis is along Z (front-back) and the minor along
// X, so that layer 1 -> 10 thins the arch by 1.9 % at the front and 20 % at
// the sides: thin anterior, thick posterior, as the paper's 1.2 mm -> 7.0
// mm. Layer k (0-based, t = k / 9):
//   ratio_minor(k) = 0.556 + (0.444 - 0.556) t     (X semi-axis / Lmajor_1)
//   ratio_major(k) = 1     + (0.981 - 1)     t     (Z semi-axis / Lmajor_1)
//   a_k = A * ratio_minor(k) / 0.556               (X semi-axis)
//   b_k = A / 0.556 * ratio_major(k)               (Z semi-axis)
// with A the row's half-width (layer 1's X semi-axis), all layers centred
// at (0, 0, -b_0), so layer 1 passes through the tip (z = 0 at x = 0).
//
// Texture mapping: a vertex at arch angle th (x = a_k sin th, z = -b_0 +
// b_k cos th) gets u = (A sin th - X0) / (X1 - X0), the same on every layer,
// so seen from the front layer 1 reproduces the photo exactly
// (orthographic). th covers the angles where u is in [0, 1]. Heights map
// linearly: v = (Y1 - y) / (Y1 - Y0). X0, X1, Y0, Y1: the texture rectangle
// in row space (from the photo rectangle, relative to the tip, divided by the
// eye distance in pixels, y flipped).
#pragma once
#include <array>
#include <filesystem>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"
#include "teeth/teeth.h"

namespace im::model {

constexpr int kTeethLayers = 10;
constexpr double kLayerMinorFirst = 0.556, kLayerMajorFirst = 1.0;
constexpr double kLayerMinorLast = 0.444, kLayerMajorLast = 0.981;
float layer_ratio_minor(int k);  // k in [0, 10)
float layer_ratio_major(int k);

struct TeethRowModel {
  bool present = false;
  Rgba8Image texture;                  // RGBA, alpha = tooth
  glm::vec2 tip_px{0};                 // the row's incisor centre tip in photo pixels (row-space origin)
  float theta0 = 0, theta1 = 0;        // arch angles covered (radians; u = 0 at theta0, 1 at theta1)
  float X0 = 0, X1 = 0, Y0 = 0, Y1 = 0;  // texture rectangle in row space (eye units)
  float A = 0;                         // layer 1's X semi-axis (eye units)
  std::array<float, kTeethLayers> a{}, b{};  // X and Z semi-axes per layer
  float centre_z = 0;                  // -b[0]
  Mesh mesh;                           // all ten layers, row space, uv per vertex
  std::vector<uint32_t> layer_first_index;  // kTeethLayers + 1 offsets into mesh.indices
};

struct TeethModel {
  TeethRowModel upper, lower;
  float photo_eye_distance_px = 0;
};

struct TeethModelOptions {
  int arch_segments = 96;  // quads around each layer's visible arch
};

// Builds both rows from an extraction. A row that was not found stays
// !present (no mesh). Throws InputError when the upper row is missing.
TeethModel build_teeth_model(const teeth::TeethExtraction& ex, const TeethModelOptions& opt = {});

// Writes the model as glTF 2.0 binary: two meshes ("upper_teeth",
// "lower_teeth"), each one primitive per layer, POSITION (row space, eye
// units, scaled by `scale`), TEXCOORD_0, indices, a material with the row's
// texture (PNG embedded, alphaMode MASK, doubleSided), one node per row
// placed at its tip. Passes the Khronos validator. Written atomically.
void write_teeth_gltf(const TeethModel& m, const std::filesystem::path& out, float scale = 1.0f);

}  // namespace im::model
