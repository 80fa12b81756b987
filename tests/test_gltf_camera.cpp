// The glTF camera (formats/animation.h has_camera .. camera_aspect, and
// preview::Scene::camera): the synthetic head with a perspective camera
// added on a node of its own (the GLB's JSON chunk edited, the BIN chunk
// kept), the loader's reading and its refusals, and the scene's camera built
// from it on Vulkan (validation layer on).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "formats/animation.h"
#include "formats/teeth.h"
#include "model/rig.h"
#include "model/teeth_model.h"
#include "phonetics/planner.h"
#include "preview/scene.h"
#include "synth/head_gltf.h"
#include "synth/sentence.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "teeth/teeth.h"
#include "test_support.h"
#include "tonguedb/tongue_db.h"

namespace fs = std::filesystem;
using nlohmann::json;
using im::test::ctx;

namespace {

constexpr uint64_t kSeed = 7;
constexpr int kFrames = 40;
constexpr float kYfov = 0.5f, kZnear = 0.05f;

void write_bytes(const fs::path& p, const std::string& b) { std::ofstream(p, std::ios::binary) << b; }

uint32_t rd32(const std::string& b, size_t o) {
  uint32_t v;
  std::memcpy(&v, b.data() + o, 4);
  return v;
}
void put32(std::string& s, uint32_t v) {
  for (int k = 0; k < 4; ++k) s.push_back(char(uint8_t(v >> (8 * k))));
}

// GLB <-> (JSON, the BIN chunk as it is: length, type and bytes).
struct Glb {
  json doc;
  std::string bin_chunk;
};
Glb split(const std::string& glb) {
  Glb g;
  const uint32_t jl = rd32(glb, 12);
  g.doc = json::parse(glb.substr(20, jl));
  g.bin_chunk = glb.substr(20 + jl);
  return g;
}
// 12-byte header, the JSON chunk padded with spaces to 4 bytes, the BIN chunk unchanged.
std::string join(const Glb& g) {
  std::string js = g.doc.dump();
  while (js.size() % 4) js.push_back(' ');
  std::string out;
  put32(out, 0x46546C67u);  // "glTF"
  put32(out, 2);
  put32(out, uint32_t(12 + 8 + js.size() + g.bin_chunk.size()));
  put32(out, uint32_t(js.size()));
  put32(out, 0x4E4F534Au);  // "JSON"
  out += js;
  out += g.bin_chunk;
  return out;
}

json perspective(double yfov, double znear) {
  return {{"type", "perspective"}, {"perspective", {{"yfov", yfov}, {"znear", znear}}}};
}

// The camera: 0.6 m in front of the rest mouth (the head frame's +Z), turned
// 10 degrees about its y and tilted 5 degrees about its x, looking at the mouth.
struct Shared {
  im::test::TempDir dir{"gltf-camera"};
  std::string glb;                      // the head as generated
  fs::path plain, with_camera;
  glm::vec3 t{0};
  glm::quat q{1, 0, 0, 0};
  glm::vec3 mouth{0};
  int camera_node = -1;
  std::unique_ptr<im::Animation> anim0, anim;  // without and with the camera

  Shared() {
    const im::synth::HeadAsset a =
        im::synth::make_head(kSeed, im::synth::make_speaker(kSeed), {{"fa", 10}, {"a", 20}}, kFrames, im::synth::kFps);
    glb.assign(a.glb.begin(), a.glb.end());
    plain = dir.path() / "plain.glb";
    write_bytes(plain, glb);
    anim0 = std::make_unique<im::Animation>(im::load_animation(plain, {}));
    const im::Landmarks lm = anim0->landmarks(0);
    const im::model::HeadFrame h = im::model::head_frame(lm);
    for (const glm::vec3& p : lm.inner_lip) mouth += p / float(lm.inner_lip.size());
    q = glm::normalize(glm::quat_cast(h.R) * glm::angleAxis(glm::radians(10.0f), glm::vec3(0, 1, 0)) *
                       glm::angleAxis(glm::radians(-5.0f), glm::vec3(1, 0, 0)));
    t = mouth + glm::mat3_cast(q) * glm::vec3(0, 0, 0.6f);
    const Glb g = camera_variant(perspective(kYfov, kZnear));
    camera_node = int(g.doc["nodes"].size()) - 1;
    with_camera = variant("camera.glb", g);
    anim = std::make_unique<im::Animation>(im::load_animation(with_camera, {}));
  }

  Glb camera_variant(const json& camera) const {
    Glb g = split(glb);
    g.doc["cameras"] = json::array({camera});
    json node = {{"name", "camera"}, {"camera", 0}, {"translation", {t.x, t.y, t.z}}, {"rotation", {q.x, q.y, q.z, q.w}}};
    g.doc["nodes"].push_back(node);
    g.doc["scenes"][0]["nodes"].push_back(g.doc["nodes"].size() - 1);
    return g;
  }
  fs::path variant(const std::string& name, const Glb& g) const {
    const fs::path p = dir.path() / name;
    write_bytes(p, join(g));
    return p;
  }
};

Shared& shared() {
  static Shared s;
  return s;
}

glm::mat4 expected_world() {
  const Shared& s = shared();
  return glm::translate(glm::mat4(1.0f), s.t) * glm::mat4_cast(s.q);
}

float max_diff(const glm::mat4& a, const glm::mat4& b) {
  float m = 0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m = std::max(m, std::fabs(a[c][r] - b[c][r]));
  return m;
}

void expect_refused(const fs::path& file, const std::string& field) {
  im::test::expect_input_error([&] { im::load_animation(file, {}); }, {file.filename().string(), field},
                               "load_animation(" + file.string() + ")");
}

class GltfCameraScene : public im::test::VkTest {};

}  // namespace

TEST(GltfCamera, ReadsThePerspectiveCameraAndItsNode) {
  const Shared& s = shared();
  const im::Animation& a = *s.anim;
  ASSERT_TRUE(a.has_camera());
  EXPECT_FLOAT_EQ(a.camera_yfov(), kYfov);
  EXPECT_FLOAT_EQ(a.camera_znear(), kZnear);
  EXPECT_EQ(a.camera_aspect(), 0.0f);  // not given
  const glm::mat4 want = expected_world();
  for (int f : {0, kFrames / 2, kFrames - 1}) EXPECT_LT(max_diff(a.camera_world(f), want), 1e-5f) << "frame " << f;
  EXPECT_LT(max_diff(a.node_world(s.camera_node, 0), want), 1e-5f);
  // It looks at the mouth (down its -Z) from 0.6 m.
  const glm::mat4 w = a.camera_world(0);
  const glm::vec3 eye(w[3]), fwd = -glm::vec3(w[2]);
  EXPECT_NEAR(glm::length(s.mouth - eye), 0.6f, 1e-4f);
  EXPECT_GT(glm::dot(glm::normalize(s.mouth - eye), fwd), 0.99999f);
  // The head itself is unchanged by the extra node.
  ASSERT_EQ(a.frames(), s.anim0->frames());
  ASSERT_EQ(a.vertex_count(), s.anim0->vertex_count());
  for (int f : {0, 20}) {
    const auto p = a.positions(f), p0 = s.anim0->positions(f);
    float worst = 0;
    for (size_t i = 0; i < p.size(); ++i) worst = std::max(worst, glm::length(p[i] - p0[i]));
    EXPECT_EQ(worst, 0.0f) << "frame " << f;
  }
}

TEST(GltfCamera, EditedFilePassesKhronosValidator) {
  const Shared& s = shared();
  std::string out;
  EXPECT_TRUE(im::test::khronos_validate(s.with_camera, out, " 0 errors"));
  std::printf("%s", out.c_str());
}

TEST(GltfCamera, NoPerspectiveCameraMeansNone) {
  const Shared& s = shared();
  EXPECT_FALSE(s.anim0->has_camera());
  EXPECT_EQ(s.anim0->camera_world(0), glm::mat4(1.0f));
  // An orthographic camera is not used.
  const json ortho = {{"type", "orthographic"},
                      {"orthographic", {{"xmag", 1.0}, {"ymag", 1.0}, {"znear", 0.01}, {"zfar", 100.0}}}};
  const im::Animation o = im::load_animation(s.variant("ortho.glb", s.camera_variant(ortho)), {});
  EXPECT_FALSE(o.has_camera());
}

TEST(GltfCamera, AspectRatioIsRead) {
  const Shared& s = shared();
  json cam = perspective(0.7, 0.1);
  cam["perspective"]["aspectRatio"] = 1.5;
  cam["perspective"]["zfar"] = 50.0;
  const im::Animation a = im::load_animation(s.variant("aspect.glb", s.camera_variant(cam)), {});
  ASSERT_TRUE(a.has_camera());
  EXPECT_FLOAT_EQ(a.camera_aspect(), 1.5f);
  EXPECT_FLOAT_EQ(a.camera_yfov(), 0.7f);
  EXPECT_FLOAT_EQ(a.camera_znear(), 0.1f);
  EXPECT_FLOAT_EQ(a.camera_zfar(), 50.0f);
}

TEST(GltfCamera, RefusesABadFieldOfViewOrNearPlane) {
  const Shared& s = shared();
  expect_refused(s.variant("yfov0.glb", s.camera_variant(perspective(0.0, kZnear))), "cameras[0].perspective.yfov");
  expect_refused(s.variant("yfov4.glb", s.camera_variant(perspective(4.0, kZnear))), "cameras[0].perspective.yfov");
  expect_refused(s.variant("yfovneg.glb", s.camera_variant(perspective(-0.5, kZnear))), "cameras[0].perspective.yfov");
  expect_refused(s.variant("znearneg.glb", s.camera_variant(perspective(kYfov, -0.05))), "cameras[0].perspective.znear");
  expect_refused(s.variant("znear0.glb", s.camera_variant(perspective(kYfov, 0.0))), "cameras[0].perspective.znear");
  json near_far = perspective(kYfov, kZnear);
  near_far["perspective"]["zfar"] = kZnear / 2;  // in front of the near plane
  expect_refused(s.variant("zfar.glb", s.camera_variant(near_far)), "cameras[0].perspective.zfar");
}

// The scene's camera, with the cheapest scene there is: the synthetic teeth
// photo's model, an empty tongue database and plan, a flat wall.
TEST_F(GltfCameraScene, SceneUsesTheGltfCameraUnlessAnOrbitIsAsked) {
  const Shared& s = shared();
  const auto ph = im::synth::make_teeth_photo(kSeed, im::synth::make_speaker(kSeed), 600, 800);
  const im::model::TeethModel teeth =
      im::model::build_teeth_model(im::teeth::extract_teeth(im::TeethInput{ph.image, ph.points, "teeth.png"}));
  ASSERT_TRUE(teeth.upper.present);
  const im::TongueDb db;
  const im::phon::Plan plan;
  im::Rgba8Image wall(16, 16);
  std::fill(wall.px.begin(), wall.px.end(), uint8_t(120));
  im::preview::SceneOptions so;
  so.width = 320;
  so.height = 200;
  im::preview::Scene scene(ctx(), *s.anim, teeth, db, plan, wall, so);

  const float aspect = float(so.width) / float(so.height);
  glm::mat4 proj = glm::perspectiveRH_ZO(kYfov, aspect, kZnear, kZnear * 1e5f);
  proj[1][1] *= -1.0f;
  for (int f : {0, 17, kFrames - 1}) {
    const im::preview::Camera cam = scene.camera(f, im::preview::View{});
    EXPECT_LT(max_diff(cam.view, glm::inverse(s.anim->camera_world(f))), 1e-5f) << "frame " << f;
    EXPECT_LT(max_diff(cam.proj, proj), 1e-6f) << "frame " << f;
    EXPECT_LT(cam.proj[1][1], 0.0f);  // Vulkan: y down
  }
  // An orbit view ignores the file's camera.
  im::preview::View orbit;
  orbit.orbit = true;
  const im::preview::Camera oc = scene.camera(0, orbit);
  EXPECT_GT(max_diff(oc.view, glm::inverse(s.anim->camera_world(0))), 1e-2f);
  EXPECT_GT(max_diff(oc.proj, proj), 1e-2f);

  // A rendered frame uses it too: the camera looks at the rest mouth, so the
  // mouth centre lands in the middle of the image (on the closed lips) and the face
  // fills a good part of it.
  const im::preview::SceneFrame sf = scene.render(0, im::preview::View{});
  EXPECT_LT(max_diff(sf.camera.view, glm::inverse(s.anim->camera_world(0))), 1e-5f);
  EXPECT_NEAR(sf.align.centre_px.x, 160.0f, 1.0f);
  EXPECT_NEAR(sf.align.centre_px.y, 100.0f, 1.0f);
  int face = 0;
  for (uint32_t id : sf.raster.ids) face += id == im::preview::kIdFace;
  std::printf("[ info ] glTF camera, frame 0: face on %d of %d pixels, mouth centre (%.2f, %.2f)\n", face,
              so.width * so.height, sf.align.centre_px.x, sf.align.centre_px.y);
  EXPECT_GT(face, so.width * so.height / 8);  // ~0.2 m of head in ~0.31 m of view height
  EXPECT_EQ(sf.raster.ids[size_t(so.height / 2) * so.width + so.width / 2], uint32_t(im::preview::kIdFace));

  // Without a camera in the file, the default view is the orbit camera at 0, 0.
  im::preview::Scene plain(ctx(), *s.anim0, teeth, db, plan, wall, so);
  for (int f : {0, 17}) {
    const im::preview::Camera a = plain.camera(f, im::preview::View{}), b = plain.camera(f, orbit);
    EXPECT_EQ(max_diff(a.view, b.view), 0.0f) << "frame " << f;
    EXPECT_EQ(max_diff(a.proj, b.proj), 0.0f) << "frame " << f;
  }
}
