// The quasi-3D teeth model (see teeth_model.h).
#include "model/teeth_model.h"

#include "formats/glb_builder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace im::model {

namespace {

using nlohmann::json;

double lerp_layer(double first, double last, int k) {
  if (k <= 0) return first;
  if (k >= kTeethLayers - 1) return last;  // exact end values
  const double t = double(k) / double(kTeethLayers - 1);
  return first + (last - first) * t;
}

// Half-width of the row around its tip (eye units): the farthest tooth pixel
// (alpha > 127) column edge from the tip, either side; the texture rectangle
// when the texture has no tooth pixel.
float row_half_width(const teeth::TeethRow& r, float eye_px) {
  int cmin = -1, cmax = -1;
  const Rgba8Image& t = r.texture;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x)
      if (t.at(x, y)[3] > 127) {
        if (cmin < 0 || x < cmin) cmin = x;
        if (x > cmax) cmax = x;
      }
  double left, right;  // photo x of the tooth extent's edges
  if (cmin < 0) {
    left = r.x0;
    right = r.x1;
  } else {
    left = r.x0 + cmin;
    right = r.x0 + cmax + 1;
  }
  const double w = std::max(std::abs(r.tip.x - left), std::abs(right - r.tip.x));
  return float(w / eye_px);
}

TeethRowModel build_row(const teeth::TeethRow& r, float eye_px, const TeethModelOptions& opt, const char* what) {
  TeethRowModel m;
  if (!r.found) return m;
  if (r.x1 <= r.x0 || r.y1 <= r.y0)
    throw InputError(where("teeth", what, "empty texture rectangle"));
  if (r.texture.width != r.x1 - r.x0 || r.texture.height != r.y1 - r.y0 ||
      r.texture.px.size() != size_t(r.texture.width) * r.texture.height * 4)
    throw InputError(where("teeth", what, "texture size does not match its rectangle"));
  m.present = true;
  m.texture = r.texture;
  m.tip_px = r.tip;
  // Row space: relative to the tip, eye units, y up.
  m.X0 = float((r.x0 - r.tip.x) / eye_px);
  m.X1 = float((r.x1 - r.tip.x) / eye_px);
  m.Y0 = float(-(r.y1 - r.tip.y) / eye_px);
  m.Y1 = float(-(r.y0 - r.tip.y) / eye_px);
  m.A = row_half_width(r, eye_px);
  if (!(m.A > 0) || !std::isfinite(m.A)) throw InputError(where("teeth", what, "row has no width"));
  for (int k = 0; k < kTeethLayers; ++k) {
    m.a[k] = float(double(m.A) * double(layer_ratio_minor(k)) / kLayerMinorFirst);
    m.b[k] = float(double(m.A) / kLayerMinorFirst * double(layer_ratio_major(k)));
  }
  m.centre_z = -m.b[0];

  // Arch angles where u = (A sin th - X0) / (X1 - X0) lies in [0, 1].
  const double s0 = std::clamp(double(m.X0) / m.A, -1.0, 1.0), s1 = std::clamp(double(m.X1) / m.A, -1.0, 1.0);
  m.theta0 = float(std::asin(s0));
  m.theta1 = float(std::asin(s1));
  if (!(m.theta1 > m.theta0)) throw InputError(where("teeth", what, "the tip lies outside the texture rectangle"));

  const int N = std::max(1, opt.arch_segments);
  const float du = m.X1 - m.X0;
  m.layer_first_index.reserve(kTeethLayers + 1);
  for (int k = 0; k < kTeethLayers; ++k) {
    const uint32_t base = uint32_t(m.mesh.positions.size());
    m.layer_first_index.push_back(uint32_t(m.mesh.indices.size()));
    for (int c = 0; c <= N; ++c) {
      const double th = double(m.theta0) + (double(m.theta1) - double(m.theta0)) * double(c) / double(N);
      const double sn = std::sin(th), cs = std::cos(th);
      const float x = float(m.a[k] * sn), z = float(m.centre_z + m.b[k] * cs);
      const float u = std::clamp(float((m.A * sn - m.X0) / du), 0.0f, 1.0f);
      m.mesh.positions.push_back({x, m.Y1, z});
      m.mesh.uvs.push_back({u, 0.0f});  // v = (Y1 - y) / (Y1 - Y0) at y = Y1
      m.mesh.positions.push_back({x, m.Y0, z});
      m.mesh.uvs.push_back({u, 1.0f});  // at y = Y0
    }
    for (int c = 0; c < N; ++c) {
      const uint32_t t0 = base + 2 * c, b0 = t0 + 1, t1 = t0 + 2, b1 = t0 + 3;
      // Counter-clockwise seen from the front (+Z).
      m.mesh.indices.insert(m.mesh.indices.end(), {t0, b0, b1, t0, b1, t1});
    }
  }
  m.layer_first_index.push_back(uint32_t(m.mesh.indices.size()));
  return m;
}

std::vector<uint8_t> encode_png(const Rgba8Image& img) {
  cv::Mat rgba(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data()));
  cv::Mat bgra;
  cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", bgra, png, {cv::IMWRITE_PNG_COMPRESSION, 6}))
    throw std::runtime_error("write_teeth_gltf: PNG encoding failed");
  return png;
}

}  // namespace

float layer_ratio_minor(int k) { return float(lerp_layer(kLayerMinorFirst, kLayerMinorLast, k)); }
float layer_ratio_major(int k) { return float(lerp_layer(kLayerMajorFirst, kLayerMajorLast, k)); }

TeethModel build_teeth_model(const teeth::TeethExtraction& ex, const TeethModelOptions& opt) {
  if (!ex.upper.found) throw InputError(where("teeth", "upper", "no upper teeth row in the extraction"));
  if (!(ex.eye_distance_px > 0) || !std::isfinite(ex.eye_distance_px))
    throw InputError(where("teeth", "eye_distance_px", "expected a positive eye distance"));
  TeethModel m;
  m.photo_eye_distance_px = ex.eye_distance_px;
  m.upper = build_row(ex.upper, ex.eye_distance_px, opt, "upper");
  m.lower = build_row(ex.lower, ex.eye_distance_px, opt, "lower");
  return m;
}

void write_teeth_gltf(const TeethModel& m, const std::filesystem::path& out, float scale) {
  if (!m.upper.present) throw InputError(where(out.string(), "upper", "the teeth model has no upper row"));
  GlbBuilder g;
  json meshes = json::array(), nodes = json::array(), materials = json::array(), textures = json::array(),
       images = json::array(), scene_nodes = json::array();
  const float D = m.photo_eye_distance_px > 0 ? m.photo_eye_distance_px : 1.0f;
  const TeethRowModel* rows[2] = {&m.upper, &m.lower};
  const char* names[2] = {"upper_teeth", "lower_teeth"};
  for (int r = 0; r < 2; ++r) {
    const TeethRowModel& row = *rows[r];
    if (!row.present) continue;
    const int mat = int(materials.size());
    const std::vector<uint8_t> png = encode_png(row.texture);
    const int v_png = g.view(png.data(), png.size(), 0);
    images.push_back({{"name", names[r]}, {"bufferView", v_png}, {"mimeType", "image/png"}});
    textures.push_back({{"sampler", 0}, {"source", int(images.size()) - 1}});
    materials.push_back({{"name", names[r]},
                         {"pbrMetallicRoughness",
                          {{"baseColorTexture", {{"index", int(textures.size()) - 1}}},
                           {"metallicFactor", 0.0},
                           {"roughnessFactor", 0.5}}},
                         {"alphaMode", "MASK"},
                         {"alphaCutoff", 0.5},
                         {"doubleSided", true}});
    json prims = json::array();
    for (int k = 0; k < kTeethLayers; ++k) {
      const uint32_t i0 = row.layer_first_index[k], i1 = row.layer_first_index[k + 1];
      if (i1 <= i0) continue;
      uint32_t vmin = UINT32_MAX, vmax = 0;
      for (uint32_t i = i0; i < i1; ++i) {
        vmin = std::min(vmin, row.mesh.indices[i]);
        vmax = std::max(vmax, row.mesh.indices[i]);
      }
      std::vector<float> pos, uv;
      for (uint32_t v = vmin; v <= vmax; ++v) {
        const glm::vec3 p = row.mesh.positions[v] * scale;
        pos.insert(pos.end(), {p.x, p.y, p.z});
        const glm::vec2 t = v < row.mesh.uvs.size() ? row.mesh.uvs[v] : glm::vec2(0);
        uv.insert(uv.end(), {t.x, t.y});
      }
      std::vector<uint32_t> idx(row.mesh.indices.begin() + i0, row.mesh.indices.begin() + i1);
      for (uint32_t& i : idx) i -= vmin;
      const int a_pos = g.floats(pos, 3, "VEC3", 34962, true);
      const int a_uv = g.floats(uv, 2, "VEC2", 34962, false);
      const int a_idx = g.indices(idx);
      prims.push_back({{"attributes", {{"POSITION", a_pos}, {"TEXCOORD_0", a_uv}}},
                       {"indices", a_idx},
                       {"material", mat},
                       {"mode", 4},
                       {"extras", {{"layer", k + 1}}}});
    }
    meshes.push_back({{"name", names[r]}, {"primitives", prims}});
    // The node at the row's tip: the upper tip is the origin; the lower one
    // sits where the photo has it relative to the upper (eye units, y up).
    const glm::vec2 d = (row.tip_px - m.upper.tip_px) / D;
    const glm::vec3 t = glm::vec3(d.x, -d.y, 0.0f) * scale;
    json node = {{"name", names[r]}, {"mesh", int(meshes.size()) - 1}};
    if (t != glm::vec3(0)) node["translation"] = {t.x, t.y, t.z};
    nodes.push_back(node);
    scene_nodes.push_back(int(nodes.size()) - 1);
  }
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "innermouth model::write_teeth_gltf"}};
  doc["scene"] = 0;
  doc["scenes"] = json::array({{{"name", "teeth"}, {"nodes", scene_nodes}}});
  doc["nodes"] = nodes;
  doc["meshes"] = meshes;
  doc["materials"] = materials;
  doc["samplers"] = json::array({{{"magFilter", 9729}, {"minFilter", 9729}, {"wrapS", 33071}, {"wrapT", 33071}}});
  doc["textures"] = textures;
  doc["images"] = images;
  const std::vector<uint8_t> bytes = g.finish(doc);
  const std::string glb(bytes.begin(), bytes.end());
  write_text_atomic(out, glb);
}

}  // namespace im::model
