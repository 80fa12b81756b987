// The glTF face beyond the synthetic head (which is skinned): small files
// built here by hand. An UNSKINNED mesh (morph targets animated by a weights
// channel, the mesh node's translation and rotation animated, under a parent
// with a static matrix) as a .gltf with the buffer in a base64 data URI, and a
// 2-joint skinned mesh as a .glb. The face's vertex shader function
// (face_eval.glsl, through evaluate_face_gpu) against the CPU evaluation
// Animation::positions, the CPU evaluation against an independent one written
// here from the keyframes, and the face renderer's ids against the CPU
// projection. All with the validation layer on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "formats/animation.h"
#include "formats/glb_builder.h"
#include "raster/raster.h"
#include "test_support.h"
#include "vk/check.h"

namespace fs = std::filesystem;
using namespace im;
using im::test::ctx;
using nlohmann::json;

namespace {

constexpr int kCols = 7, kRows = 5, kVerts = kCols * kRows;
constexpr int kTargets = 2;
// Keyframe times (s): 30 fps frames 0, 15, 30 and 39 (the last one).
const std::vector<float> kTimes = {0.0f, 0.5f, 1.0f, 1.3f};

// The project's glTF binary builder (formats/glb_builder.h): views, accessors, the container.
using GltfBuilder = im::GlbBuilder;

std::string base64(const std::vector<uint8_t>& b) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (size_t i = 0; i < b.size(); i += 3) {
    const uint32_t v = (uint32_t(b[i]) << 16) | (i + 1 < b.size() ? uint32_t(b[i + 1]) << 8 : 0u) |
                       (i + 2 < b.size() ? uint32_t(b[i + 2]) : 0u);
    s += t[(v >> 18) & 63];
    s += t[(v >> 12) & 63];
    s += i + 1 < b.size() ? t[(v >> 6) & 63] : '=';
    s += i + 2 < b.size() ? t[v & 63] : '=';
  }
  return s;
}

// The hand-made file's contents, kept so the test can evaluate it independently.
struct Spec {
  std::vector<glm::vec3> base;
  std::vector<std::vector<glm::vec3>> targets;
  std::vector<uint32_t> tris;
  std::vector<float> weight_keys;        // kTimes.size() * kTargets
  std::vector<glm::vec3> t_keys;         // mesh node (unskinned) or joint 1 (skinned)
  std::vector<glm::quat> r_keys;
  glm::mat4 parent{1.0f};
};

// A 7x5 grid 12 cm x 8 cm, slightly curved, with two random (fixed seed)
// morph targets and keyframes for the weights, a translation and a rotation.
Spec make_spec(uint32_t seed) {
  Spec s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) {
      const float x = -0.06f + 0.02f * c, y = -0.04f + 0.02f * r;
      s.base.push_back({x, y, 0.01f * std::cos(x * 20.0f) + 0.002f * u(rng)});
    }
  s.targets.assign(kTargets, {});
  for (int t = 0; t < kTargets; ++t)
    for (int i = 0; i < kVerts; ++i) s.targets[t].push_back(glm::vec3(u(rng), u(rng), u(rng)) * 0.008f);
  for (int r = 0; r + 1 < kRows; ++r)
    for (int c = 0; c + 1 < kCols; ++c) {
      const uint32_t a = uint32_t(r * kCols + c), b = a + 1, d = a + kCols, e = d + 1;
      s.tris.insert(s.tris.end(), {a, b, d, b, e, d});
    }
  s.weight_keys = {0.0f, 0.2f, 0.9f, 0.1f, 0.3f, 1.0f, 0.6f, 0.4f};
  s.t_keys = {{0.0f, 0.0f, 0.0f}, {0.04f, 0.01f, -0.01f}, {-0.03f, -0.02f, 0.02f}, {0.01f, 0.03f, 0.0f}};
  const glm::vec3 axes[4] = {{0, 1, 0}, {0.3f, 1, 0.2f}, {1, 0.2f, 0}, {0.1f, 0.4f, 1}};
  const float angles[4] = {0.1f, 0.35f, -0.3f, 0.25f};
  for (int k = 0; k < 4; ++k) s.r_keys.push_back(glm::angleAxis(angles[k], glm::normalize(axes[k])));
  s.parent = glm::translate(glm::mat4(1.0f), glm::vec3(0.05f, -0.03f, 0.02f)) *
             glm::rotate(glm::mat4(1.0f), 0.3f, glm::normalize(glm::vec3(0.2f, 1.0f, 0.1f))) *
             glm::scale(glm::mat4(1.0f), glm::vec3(1.2f, 0.9f, 1.1f));
  return s;
}

json landmarks_json() {
  // Inner lip: the boundary of the 5x3 interior block, as a loop (12 vertices).
  std::vector<int> lip;
  for (int c = 1; c <= 5; ++c) lip.push_back(1 * kCols + c);
  lip.push_back(2 * kCols + 5);
  for (int c = 5; c >= 1; --c) lip.push_back(3 * kCols + c);
  lip.push_back(2 * kCols + 1);
  return {{"format", "innermouth-landmarks"}, {"version", 1}, {"mesh", 0}, {"ans", 4 * kCols + 3}, {"chin", 3},
          {"eye_left", 4 * kCols + 6}, {"eye_right", 4 * kCols + 0}, {"inner_lip", lip}};
}

std::vector<float> flat(const std::vector<glm::vec3>& v) {
  std::vector<float> f;
  for (const glm::vec3& p : v) f.insert(f.end(), {p.x, p.y, p.z});
  return f;
}
std::vector<float> flat(const std::vector<glm::quat>& v) {
  std::vector<float> f;
  for (const glm::quat& q : v) f.insert(f.end(), {q.x, q.y, q.z, q.w});  // glTF order x, y, z, w
  return f;
}

// The glTF document (without "buffers") and its blob. skinned: nodes
// 0 root (matrix) -> {1 mesh node (skin 0), 2 joint 0 -> 3 joint 1}; the
// translation and rotation keys move joint 1. Unskinned: 0 root (matrix) ->
// 1 mesh node, whose translation and rotation are animated.
json build(const Spec& s, bool skinned, GltfBuilder& g, float weight_scale = 1.0f) {
  json prim;
  prim["attributes"]["POSITION"] = g.vec3s(s.base, 34962, true);
  prim["indices"] = g.indices(s.tris);
  prim["mode"] = 4;
  prim["targets"] = json::array();
  for (const auto& t : s.targets) prim["targets"].push_back({{"POSITION", g.vec3s(t, 34962, true)}});
  if (skinned) {
    // Joint 1 takes over from left to right (x), joint 0 the rest.
    std::vector<uint8_t> joints;
    std::vector<float> weights;
    for (int i = 0; i < kVerts; ++i) {
      const float w1 = std::clamp((s.base[i].x + 0.06f) / 0.12f, 0.0f, 1.0f);
      joints.insert(joints.end(), {0, 1, 0, 0});
      weights.insert(weights.end(), {(1.0f - w1) * weight_scale, w1 * weight_scale, 0.0f, 0.0f});
    }
    g.accessors.push_back({{"bufferView", g.view(joints.data(), joints.size(), 34962)},
                           {"componentType", 5121},
                           {"count", kVerts},
                           {"type", "VEC4"}});
    prim["attributes"]["JOINTS_0"] = int(g.accessors.size()) - 1;
    prim["attributes"]["WEIGHTS_0"] = g.floats(weights, 4, "VEC4", 34962, false);
  }
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "innermouth tests (hand-made)"}};
  doc["scene"] = 0;
  doc["scenes"] = json::array({{{"nodes", {0}}}});
  doc["meshes"] = json::array({{{"primitives", {prim}},
                                {"weights", {0.0f, 0.0f}},
                                {"extras", {{"targetNames", {"open", "smile"}}, {"innermouth_landmarks", landmarks_json()}}}}});
  std::vector<float> parent(glm::value_ptr(s.parent), glm::value_ptr(s.parent) + 16);  // column-major, as glTF
  json nodes = json::array();
  nodes.push_back({{"name", "root"}, {"matrix", parent}, {"children", skinned ? json{1, 2} : json{1}}});
  json mesh_node = {{"name", "face"}, {"mesh", 0}};
  if (skinned) mesh_node["skin"] = 0;
  nodes.push_back(mesh_node);
  if (skinned) {
    nodes.push_back({{"name", "joint0"}, {"translation", {0.0f, -0.01f, 0.0f}}, {"children", {3}}});
    nodes.push_back({{"name", "joint1"}, {"translation", {0.02f, 0.01f, 0.0f}}});
    // Inverse bind matrices: the inverse of each joint's rest transform below the root (the root's is shared).
    const glm::mat4 j0 = glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, -0.01f, 0.0f));
    const glm::mat4 j1 = j0 * glm::translate(glm::mat4(1.0f), glm::vec3(0.02f, 0.01f, 0.0f));
    std::vector<float> ibm;
    for (const glm::mat4& m : {glm::inverse(s.parent * j0), glm::inverse(s.parent * j1)})
      ibm.insert(ibm.end(), glm::value_ptr(m), glm::value_ptr(m) + 16);
    doc["skins"] = json::array({{{"joints", {2, 3}}, {"inverseBindMatrices", g.floats(ibm, 16, "MAT4", 0, false)}}});
  }
  doc["nodes"] = nodes;

  const int input = g.floats(kTimes, 1, "SCALAR", 0, true);  // min/max: the key times' range
  const int moved = skinned ? 3 : 1;
  json samplers = json::array(), channels = json::array();
  auto channel = [&](int output, int node, const char* path) {
    samplers.push_back({{"input", input}, {"output", output}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  channel(g.floats(s.weight_keys, 1, "SCALAR", 0, false), 1, "weights");
  channel(g.floats(flat(s.t_keys), 3, "VEC3", 0, false), moved, "translation");
  channel(g.floats(flat(s.r_keys), 4, "VEC4", 0, false), moved, "rotation");
  doc["animations"] = json::array({{{"name", "speech"}, {"samplers", samplers}, {"channels", channels}}});
  doc["accessors"] = g.accessors;
  doc["bufferViews"] = g.views;
  return doc;
}

void write_gltf(const Spec& s, const fs::path& p) {
  GltfBuilder g;
  json doc = build(s, false, g);
  doc["buffers"] = json::array(
      {{{"byteLength", g.bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(g.bin)}}});
  std::ofstream(p) << doc.dump(1);
}

void write_glb(const Spec& s, const fs::path& p, float weight_scale = 1.0f) {
  GltfBuilder g;
  json doc = build(s, true, g, weight_scale);
  const std::vector<uint8_t> out = g.finish(doc);
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size()));
}

struct Files {
  im::test::TempDir dir{"face-unskinned"};
  Spec unskinned = make_spec(20240611u), skinned = make_spec(77u);
  Animation a_unskinned, a_skinned;
  Files() {
    write_gltf(unskinned, dir.path() / "face.gltf");
    write_glb(skinned, dir.path() / "skinned.glb");
    a_unskinned = load_animation(dir.path() / "face.gltf", "");
    a_skinned = load_animation(dir.path() / "skinned.glb", "");
  }
};
Files& files() {
  static Files f;
  return f;
}

// The keyframe segment and fraction of frame f (LINEAR; clamped at the ends).
void segment(int f, size_t& k, float& s) {
  const float t = float(f) / kAnimationFps;
  k = 0;
  s = 0;
  if (t <= kTimes.front()) return;
  if (t >= kTimes.back()) { k = kTimes.size() - 2; s = 1; return; }
  while (t >= kTimes[k + 1]) ++k;
  s = (t - kTimes[k]) / (kTimes[k + 1] - kTimes[k]);
}

// The unskinned file evaluated here from the keyframes: parent * T * R * morphed.
std::vector<glm::vec3> expected_unskinned(const Spec& sp, int f) {
  size_t k;
  float s;
  segment(f, k, s);
  float w[kTargets];
  for (int t = 0; t < kTargets; ++t)
    w[t] = sp.weight_keys[k * kTargets + t] + (sp.weight_keys[(k + 1) * kTargets + t] - sp.weight_keys[k * kTargets + t]) * s;
  const glm::vec3 tr = glm::mix(sp.t_keys[k], sp.t_keys[k + 1], s);
  const glm::quat q = glm::slerp(sp.r_keys[k], sp.r_keys[k + 1], s);
  const glm::mat4 world = sp.parent * glm::translate(glm::mat4(1.0f), tr) * glm::mat4_cast(q);
  std::vector<glm::vec3> out;
  for (int i = 0; i < kVerts; ++i) {
    glm::vec3 p = sp.base[i];
    for (int t = 0; t < kTargets; ++t) p += w[t] * sp.targets[t][i];
    out.push_back(glm::vec3(world * glm::vec4(p, 1.0f)));
  }
  return out;
}

float extent(const std::vector<glm::vec3>& p) {
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const glm::vec3& v : p) lo = glm::min(lo, v), hi = glm::max(hi, v);
  return glm::length(hi - lo);
}

float worst_difference(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  float worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::length(a[i] - b[i]));
  return worst;
}

// First, middle key, a frame between keys, a key, the last frame.
const std::vector<int> kFrames = {0, 15, 22, 30, 39};

class FaceUnskinned : public im::test::VkTest {};
class FaceSkinned : public im::test::VkTest {};

// Clip from world for a camera 35 cm in front (+Z) of the face's rest
// position, looking at it, +Y up (Vulkan: y down).
glm::mat4 front_camera(const Animation& a, int W, int H) {
  glm::vec3 centre(0.0f);
  for (const glm::vec3& p : a.positions(0)) centre += p / float(kVerts);
  const glm::mat4 view = glm::lookAtRH(centre + glm::vec3(0.0f, 0.0f, 0.35f), centre, glm::vec3(0, 1, 0));
  glm::mat4 proj = glm::perspectiveRH_ZO(glm::radians(40.0f), float(W) / H, 0.05f, 10.0f);
  proj[1][1] = -proj[1][1];
  return proj * view;
}

}  // namespace

TEST_F(FaceUnskinned, LoadsTheHandMadeFile) {
  const Animation& a = files().a_unskinned;
  EXPECT_FALSE(a.skinned());
  EXPECT_EQ(a.frames(), 40);
  EXPECT_EQ(a.vertex_count(), size_t(kVerts));
  EXPECT_EQ(a.triangles().size(), size_t(6 * (kCols - 1) * (kRows - 1)));
  ASSERT_EQ(a.morph_targets().size(), size_t(kTargets));
  EXPECT_EQ(a.target_names(), (std::vector<std::string>{"open", "smile"}));
  EXPECT_EQ(a.landmark_indices().inner_lip.size(), 12u);
  EXPECT_EQ(a.joint_matrices(22).size(), 1u);
  // The CPU evaluation against the one written here from the keyframes (the
  // parent's matrix times the node's animated T R, after the morph).
  for (int f : kFrames) {
    const std::vector<glm::vec3> cpu = a.positions(f), want = expected_unskinned(files().unskinned, f);
    EXPECT_LT(worst_difference(cpu, want), 1e-5f * extent(want)) << "frame " << f;
  }
}

TEST_F(FaceUnskinned, GpuMatchesCpu) {
  const Animation& a = files().a_unskinned;
  ASSERT_FALSE(a.skinned());
  const auto all = raster::evaluate_face_gpu(ctx(), a, kFrames);
  ASSERT_EQ(all.size(), kFrames.size());
  for (size_t k = 0; k < kFrames.size(); ++k) {
    const int f = kFrames[k];
    const std::vector<glm::vec3> cpu = a.positions(f);
    ASSERT_EQ(all[k].size(), cpu.size());
    const float tol = 1e-5f * extent(cpu);
    EXPECT_LT(worst_difference(cpu, all[k]), tol) << "frame " << f;
    // The test would see a GPU that dropped the node's world transform (or the
    // morph): both move every vertex by far more than the tolerance.
    const std::vector<float> w = a.morph_weights(f);
    std::vector<glm::vec3> untransformed(cpu.size()), unmorphed(cpu.size());
    const glm::mat4 world = a.joint_matrices(f)[0];
    for (size_t i = 0; i < cpu.size(); ++i) {
      glm::vec3 p = a.base_positions()[i];
      for (int t = 0; t < kTargets; ++t) p += w[size_t(t)] * a.morph_targets()[size_t(t)][i];
      untransformed[i] = p;
      unmorphed[i] = glm::vec3(world * glm::vec4(a.base_positions()[i], 1.0f));
    }
    EXPECT_GT(worst_difference(cpu, untransformed), 1000 * tol) << "frame " << f;
    EXPECT_GT(worst_difference(cpu, unmorphed), 100 * tol) << "frame " << f;
  }
}

TEST_F(FaceUnskinned, RendersWithTheFaceRenderer) {
  const Animation& a = files().a_unskinned;
  constexpr int W = 96, H = 64;
  raster::Renderer r(ctx(), W, H);
  const int face = r.add_face(a);
  const glm::mat4 clip_from_world = front_camera(a, W, H);
  raster::DrawStyle style;
  glm::vec2 centres[2];
  int n = 0;
  for (int f : {15, 30}) {  // the node's translation keys differ by 7 cm
    r.draw_face(face, a, f, clip_from_world, 1, style);
    const raster::Frame fr = r.render({0, 0, 0, 1});
    ASSERT_EQ(fr.ids.size(), size_t(W) * H);
    int x0 = W, y0 = H, x1 = -1, y1 = -1, count = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const uint32_t id = fr.ids[size_t(y) * W + x];
        ASSERT_TRUE(id == 0 || id == 1) << id;
        if (id != 1) continue;
        ++count;
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    ASSERT_GT(count, 50) << "frame " << f;
    // The CPU projection of the frame's vertices, in pixels (y down).
    float px0 = 1e9f, py0 = 1e9f, px1 = -1e9f, py1 = -1e9f;
    for (const glm::vec3& p : a.positions(f)) {
      const glm::vec4 c = clip_from_world * glm::vec4(p, 1.0f);
      ASSERT_GT(c.w, 0.0f);
      const float x = (c.x / c.w * 0.5f + 0.5f) * W, y = (c.y / c.w * 0.5f + 0.5f) * H;
      px0 = std::min(px0, x), px1 = std::max(px1, x), py0 = std::min(py0, y), py1 = std::max(py1, y);
    }
    ASSERT_GT(px0, 1.0f);
    ASSERT_LT(px1, W - 1.0f);
    ASSERT_GT(py0, 1.0f);
    ASSERT_LT(py1, H - 1.0f);
    // Covered pixels [x0, x1] span the pixel edges [x0, x1 + 1].
    EXPECT_NEAR(float(x0), px0, 2.0f) << "frame " << f;
    EXPECT_NEAR(float(x1 + 1), px1, 2.0f) << "frame " << f;
    EXPECT_NEAR(float(y0), py0, 2.0f) << "frame " << f;
    EXPECT_NEAR(float(y1 + 1), py1, 2.0f) << "frame " << f;
    centres[n++] = glm::vec2(x0 + x1 + 1, y0 + y1 + 1) * 0.5f;
  }
  // The node moved: so did the face's pixels.
  EXPECT_GT(glm::length(centres[1] - centres[0]), 6.0f);
}

TEST_F(FaceUnskinned, DrawingTwiceInOneRenderIsRefused) {
  const Animation& a = files().a_unskinned;
  raster::Renderer r(ctx(), 32, 32);
  const int face = r.add_face(a);
  const glm::mat4 clip_from_world(1.0f);
  raster::DrawStyle style;
  r.draw_face(face, a, 0, clip_from_world, 1, style);
  EXPECT_THROW(r.draw_face(face, a, 5, clip_from_world, 1, style), vk::VulkanError);
  EXPECT_THROW(r.draw_face(face + 1, a, 0, clip_from_world, 1, style), vk::VulkanError);
  r.render({0, 0, 0, 1});
  // The render consumed the draw: the face may be drawn again.
  EXPECT_NO_THROW(r.draw_face(face, a, 5, clip_from_world, 1, style));
  r.render({0, 0, 0, 1});
}

TEST_F(FaceSkinned, TwoJointGlbGpuMatchesCpu) {
  const Animation& a = files().a_skinned;
  ASSERT_TRUE(a.skinned());
  EXPECT_EQ(a.frames(), 40);
  ASSERT_EQ(a.joint_matrices(0).size(), 2u);
  ASSERT_EQ(a.morph_targets().size(), size_t(kTargets));
  const auto all = raster::evaluate_face_gpu(ctx(), a, kFrames);
  ASSERT_EQ(all.size(), kFrames.size());
  for (size_t k = 0; k < kFrames.size(); ++k) {
    const int f = kFrames[k];
    const std::vector<glm::vec3> cpu = a.positions(f);
    const float tol = 1e-5f * extent(cpu);
    EXPECT_LT(worst_difference(cpu, all[k]), tol) << "frame " << f;
    // The skin matters: rigidly moving every vertex with joint 0 (or 1) alone
    // is far from it, so a GPU ignoring the weights would fail.
    const std::vector<float> w = a.morph_weights(f);
    const std::vector<glm::mat4> m = a.joint_matrices(f);
    for (int j = 0; j < 2; ++j) {
      std::vector<glm::vec3> rigid(cpu.size());
      for (size_t i = 0; i < cpu.size(); ++i) {
        glm::vec3 p = a.base_positions()[i];
        for (int t = 0; t < kTargets; ++t) p += w[size_t(t)] * a.morph_targets()[size_t(t)][i];
        rigid[i] = glm::vec3(m[size_t(j)] * glm::vec4(p, 1.0f));
      }
      EXPECT_GT(worst_difference(cpu, rigid), 100 * tol) << "frame " << f << " joint " << j;
    }
  }
  EXPECT_EQ(a.weights().size(), size_t(kVerts));
}

TEST(FaceSkinnedLoader, RefusesWeightsThatDoNotSumToOne) {
  im::test::TempDir t("skin-weights");
  write_glb(make_spec(77u), t.path() / "half.glb", 0.5f);
  try {
    load_animation(t.path() / "half.glb", "");
    FAIL() << "weights summing to 0.5 were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("WEIGHTS_0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sum to 1"), std::string::npos) << e.what();
  }
  // Within the glTF validator's tolerance: accepted.
  write_glb(make_spec(77u), t.path() / "close.glb", 1.001f);
  EXPECT_NO_THROW(load_animation(t.path() / "close.glb", ""));
}

// A mirroring parent (negative determinant) reverses the winding (glTF), and
// the renderer follows: with back faces shown dark, the mirrored sheet shows
// the same side as the unmirrored one does, not the other.
TEST_F(FaceUnskinned, MirroredNodeKeepsItsOutside) {
  im::test::TempDir t("face-mirror");
  Spec plain = make_spec(20240611u), mirrored = plain;
  mirrored.parent = plain.parent * glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f, 1.0f, 1.0f));
  write_gltf(plain, t.path() / "plain.gltf");
  write_gltf(mirrored, t.path() / "mirrored.gltf");
  const Animation ap = load_animation(t.path() / "plain.gltf", ""), am = load_animation(t.path() / "mirrored.gltf", "");
  constexpr int W = 96, H = 64;
  auto dark_fraction = [&](const Animation& a) {
    raster::Renderer r(ctx(), W, H);
    const int face = r.add_face(a);
    raster::DrawStyle style;
    style.dark_back_faces = true;
    r.draw_face(face, a, 0, front_camera(a, W, H), 1, style);
    const raster::Frame fr = r.render({0, 0, 0, 1});
    int covered = 0, dark = 0;
    for (size_t i = 0; i < fr.ids.size(); ++i) {
      if (fr.ids[i] != 1) continue;
      ++covered;
      const uint8_t* c = &fr.colour.px[i * 4];
      dark += c[0] == 59 && c[1] == 18 && c[2] == 18;  // the back-face red (0.23, 0.07, 0.07)
    }
    EXPECT_GT(covered, 50);
    return double(dark) / std::max(covered, 1);
  };
  const double d_plain = dark_fraction(ap), d_mirrored = dark_fraction(am);
  // The sheet faces the camera one way or the other, all of it.
  EXPECT_TRUE(d_plain < 0.05 || d_plain > 0.95) << d_plain;
  EXPECT_NEAR(d_mirrored, d_plain, 0.05);
}
