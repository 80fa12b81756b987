// The synthetic talking head (issue 3): generator determinism, the Khronos
// validator, the loader's round trip and its refusals, the mouth and head
// motion, and the software renderer.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "formats/animation.h"
#include "synth/head_gltf.h"
#include "synth/sentence.h"
#include "synth/soft_render.h"
#include "synth/speaker.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr uint64_t kSeed = 7;

struct Shared {
  im::test::TempDir tmp{"head"};  // removed at exit
  fs::path dir = tmp.path();
  fs::path glb = dir / "animation.glb", sidecar = dir / "landmarks.json";
  im::synth::HeadAsset asset;
  double gen_seconds = 0;
  im::Animation anim;
};

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream o(p, std::ios::binary);
  o.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
void write_text(const fs::path& p, const std::string& s) {
  std::ofstream o(p, std::ios::binary);
  o << s;
}

// One generated asset for the whole file (generation is the slow part).
Shared& shared() {
  static Shared s;
  static const bool made = [] {
    const auto t0 = std::chrono::steady_clock::now();
    s.asset = im::synth::make_head(kSeed, im::synth::make_speaker(kSeed), im::synth::demo_sentence(), im::synth::kFrames,
                                   im::synth::kFps);
    s.gen_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.anim = im::test::write_and_load_head(s.dir, s.asset);
    return true;
  }();
  (void)made;
  return s;
}

// GLB <-> (JSON, BIN) for building broken variants of the asset.
struct Glb {
  json doc;
  std::vector<uint8_t> bin;
};
uint32_t rd32(const std::vector<uint8_t>& b, size_t o) {
  uint32_t v;
  std::memcpy(&v, b.data() + o, 4);
  return v;
}
Glb split(const std::vector<uint8_t>& glb) {
  Glb g;
  const uint32_t jl = rd32(glb, 12);
  g.doc = json::parse(std::string(reinterpret_cast<const char*>(glb.data()) + 20, jl));
  const size_t bo = 20 + jl;
  const uint32_t bl = rd32(glb, bo);
  g.bin.assign(glb.begin() + bo + 8, glb.begin() + bo + 8 + bl);
  return g;
}
std::vector<uint8_t> join(Glb g) {
  while (g.bin.size() % 4) g.bin.push_back(0);
  g.doc["buffers"][0]["byteLength"] = g.bin.size();
  std::string js = g.doc.dump();
  while (js.size() % 4) js.push_back(' ');
  std::vector<uint8_t> out;
  auto put = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k)));
  };
  put(0x46546C67u);
  put(2);
  put(uint32_t(28 + js.size() + g.bin.size()));
  put(uint32_t(js.size()));
  put(0x4E4F534Au);
  out.insert(out.end(), js.begin(), js.end());
  put(uint32_t(g.bin.size()));
  put(0x004E4942u);
  out.insert(out.end(), g.bin.begin(), g.bin.end());
  return out;
}

// Expects load_animation to throw InputError on one line naming `names`.
void expect_refused(const fs::path& file, const fs::path& sidecar, const std::string& names,
                    const std::string& needle = "") {
  try {
    im::load_animation(file, sidecar);
    ADD_FAILURE() << "no InputError for " << file << " / " << sidecar;
  } catch (const im::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(names), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    if (!needle.empty()) {
      EXPECT_NE(m.find(needle), std::string::npos) << m;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

fs::path variant(const std::string& name, const Glb& g) {
  const fs::path p = shared().dir / name;
  write_bytes(p, join(g));
  return p;
}

fs::path sidecar_variant(const std::string& name, const std::function<void(json&)>& edit) {
  json j = json::parse(shared().asset.landmarks_json);
  edit(j);
  const fs::path p = shared().dir / name;
  write_text(p, j.dump());
  return p;
}

float yaw_range_max(const im::Animation& a) {
  float m = -1e9f;
  for (int f = 0; f < a.frames(); ++f) m = std::max(m, a.head_yaw_deg(f));
  return m;
}

}  // namespace

TEST(HeadGltf, DeterministicBytes) {
  const Shared& s = shared();
  std::printf("[ info ] make_head: %.2f s, %zu bytes\n", s.gen_seconds, s.asset.glb.size());
  const im::synth::HeadAsset again = im::synth::make_head(kSeed, im::synth::make_speaker(kSeed), im::synth::demo_sentence(),
                                                          im::synth::kFrames, im::synth::kFps);
  EXPECT_TRUE(again.glb == s.asset.glb) << "same seed gave different bytes";
  EXPECT_EQ(again.landmarks_json, s.asset.landmarks_json);
  ASSERT_GE(s.asset.glb.size(), 12u);
  EXPECT_EQ(std::memcmp(s.asset.glb.data(), "glTF", 4), 0);
  EXPECT_EQ(rd32(s.asset.glb, 8), s.asset.glb.size());
  // Another seed is another (slightly different) speaker and motion.
  const auto other = im::synth::mouth_track(kSeed + 1, im::synth::demo_sentence(), im::synth::kFrames, im::synth::kFps);
  const auto mine = im::synth::mouth_track(kSeed, im::synth::demo_sentence(), im::synth::kFrames, im::synth::kFps);
  EXPECT_NE(other[37].jaw_deg, mine[37].jaw_deg);
}

TEST(HeadGltf, PassesKhronosValidator) {
  const Shared& s = shared();
  const fs::path src(INNERMOUTH_SOURCE_DIR);
  std::string out;
  EXPECT_TRUE(im::test::khronos_validate(s.glb, out, " 0 errors, 0 warnings"));
  std::printf("%s", out.c_str());
  // The script's own contract: a non-glTF file is an error (1), a missing one an I/O problem (2).
  const fs::path junk = s.dir / "junk.glb";
  write_text(junk, "not a gltf");
  EXPECT_EQ(im::test::run_shell("node \"" + (src / "tools" / "gltf_validate.mjs").string() + "\" \"" + junk.string() + "\"", out), 1) << out;
  EXPECT_EQ(im::test::run_shell("node \"" + (src / "tools" / "gltf_validate.mjs").string() + "\" \"" + (s.dir / "nope.glb").string() + "\"", out), 2) << out;
}

TEST(HeadGltf, LandmarksFromExtrasEqualSidecar) {
  const Shared& s = shared();
  const im::Animation ex = im::load_animation(s.glb, {});
  const im::LandmarkIndices& a = ex.landmark_indices();
  const im::LandmarkIndices& b = s.anim.landmark_indices();
  EXPECT_EQ(a.mesh, b.mesh);
  EXPECT_EQ(a.ans, b.ans);
  EXPECT_EQ(a.chin, b.chin);
  EXPECT_EQ(a.eye_left, b.eye_left);
  EXPECT_EQ(a.eye_right, b.eye_right);
  EXPECT_EQ(a.inner_lip, b.inner_lip);
  const json side = json::parse(s.asset.landmarks_json);
  const Glb g = split(s.asset.glb);
  EXPECT_EQ(g.doc["meshes"][0]["extras"]["innermouth_landmarks"], side);
  EXPECT_EQ(side["format"], "innermouth-landmarks");
  EXPECT_EQ(side["version"], 1);

  // Shape of the loaded animation.
  EXPECT_EQ(s.anim.frames(), im::synth::kFrames);
  EXPECT_EQ(s.anim.fps(), 30);
  EXPECT_EQ(s.anim.morph_targets().size(), 5u);
  ASSERT_EQ(s.anim.target_names().size(), 5u);
  EXPECT_EQ(s.anim.target_names()[3], "lip_tuck");
  EXPECT_TRUE(s.anim.skinned());
  EXPECT_EQ(s.anim.texture().width, 1024);
  EXPECT_EQ(s.anim.uvs().size(), s.anim.vertex_count());

  // Landmarks where a face has them (rest pose, frame 0: head not turned).
  const im::Landmarks l = s.anim.landmarks(0);
  const float eye_d = glm::length(l.eye_left - l.eye_right);
  EXPECT_NEAR(eye_d, im::synth::make_speaker(kSeed).eye_distance_m, 0.004f);
  EXPECT_GT(l.eye_left.x, l.eye_right.x);  // subject's left = +X
  glm::vec3 lip_c(0);
  for (const auto& p : l.inner_lip) lip_c += p / float(l.inner_lip.size());
  EXPECT_GT(l.ans.y, lip_c.y + 0.01f);
  EXPECT_LT(l.ans.y, l.eye_left.y - 0.02f);
  EXPECT_LT(l.chin.y, lip_c.y - 0.025f);
  EXPECT_NEAR(l.ans.x, 0.0f, 0.01f);
  EXPECT_NEAR(l.chin.x, 0.0f, 0.01f);
  // The inner lip loop starts at the corner with the smallest X and runs
  // along the upper lip first.
  // along the upper lip first (checked in the head's own frame: the mesh's
  // rest positions, and the open mouth measured along the chin-to-eyes axis).
  const std::vector<glm::vec3>& rest = s.anim.base_positions();
  const std::vector<uint32_t>& loop = a.inner_lip;
  size_t kmin = 0;
  for (size_t k = 0; k < loop.size(); ++k)
    if (rest[loop[k]].x < rest[loop[kmin]].x) kmin = k;
  EXPECT_EQ(kmin, 0u);
  const im::Landmarks lo = s.anim.landmarks(37);
  const glm::vec3 up = glm::normalize((lo.eye_left + lo.eye_right) * 0.5f - lo.chin);
  EXPECT_GT(glm::dot(lo.inner_lip[loop.size() / 4], up), glm::dot(lo.inner_lip[3 * loop.size() / 4], up) + 0.005f);
}

TEST(HeadGltf, MouthClosedAtRestOpenOnA) {
  const im::Animation& a = shared().anim;
  const auto syl = im::synth::demo_sentence();
  EXPECT_LT(a.mouth_open_area(0), 1e-8f);
  EXPECT_LT(a.mouth_open_area(a.frames() - 1), 1e-8f);
  EXPECT_LT(a.mouth_open_area(syl.front().frame - 1), 1e-8f);
  EXPECT_LT(a.mouth_open_area(im::synth::kSentenceEnd), 1e-8f);
  // The /a/ syllable ("a" at frame 34 until "je" at 40): clearly open, more than on /i/ or /u/.
  int fa = -1;
  for (size_t i = 0; i + 1 < syl.size(); ++i)
    if (syl[i].text == "a") fa = (syl[i].frame + syl[i + 1].frame) / 2;
  ASSERT_GE(fa, 0);
  const float open_a = a.mouth_open_area(fa);
  std::printf("[ info ] mouth area at rest %.3g m^2, on /a/ (frame %d) %.3g m^2\n", a.mouth_open_area(0), fa, open_a);
  EXPECT_GT(open_a, 2.5e-4f);  // 2.5 cm^2
  EXPECT_LT(open_a, 1.5e-3f);
  // /b/ of "buk" (frame 57): the lips meet.
  EXPECT_LT(a.mouth_open_area(58), 0.25f * open_a);
  int open_frames = 0;
  for (int f = 0; f < a.frames(); ++f) open_frames += a.mouth_open_area(f) > 2e-5f;
  EXPECT_GT(open_frames, 35);
}

TEST(HeadGltf, HeadTurnsAbout33Degrees) {
  const im::Animation& a = shared().anim;
  EXPECT_NEAR(a.head_yaw_deg(0), 0.0f, 2.0f);
  const float ymax = yaw_range_max(a);
  EXPECT_GE(ymax, 30.0f);
  EXPECT_LE(ymax, 36.0f);
  // Held while the mouth moves: many open-mouth frames at 30..36 degrees.
  int held_open = 0;
  for (int f = 0; f < a.frames(); ++f) {
    const float y = a.head_yaw_deg(f);
    held_open += y >= 30 && y <= 36 && a.mouth_open_area(f) > 2e-5f;
  }
  EXPECT_GE(held_open, 30);
}

TEST(HeadGltf, RenderFrameShowsAFace) {
  const im::Animation& a = shared().anim;
  const auto t0 = std::chrono::steady_clock::now();
  const im::Rgba8Image img = im::synth::render_frame(a, 37, 320, 320);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ info ] render_frame 320x320: %.3f s\n", secs);
  EXPECT_LT(secs, 1.0);
  ASSERT_EQ(img.width, 320);
  ASSERT_EQ(img.height, 320);
  // Not flat: many distinct values, face pixels warm (R > B) and the background grey.
  double mean = 0, var = 0;
  int warm = 0;
  for (int y = 0; y < 320; ++y)
    for (int x = 0; x < 320; ++x) {
      const uint8_t* p = img.at(x, y);
      mean += p[1];
      var += double(p[1]) * p[1];
      warm += p[0] > p[2] + 20;
    }
  mean /= 320 * 320;
  var = var / (320 * 320) - mean * mean;
  EXPECT_GT(std::sqrt(var), 15.0);
  EXPECT_GT(warm, 320 * 320 / 6);
  const uint8_t* corner = img.at(2, 2);
  EXPECT_EQ(corner[0], corner[1]);
  EXPECT_EQ(corner[1], corner[2]);
  // Open mouth: dark red cavity pixels; closed at rest: none.
  auto cavity = [](const im::Rgba8Image& im) {
    int n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const uint8_t* p = im.at(x, y);
        n += p[0] < 90 && p[0] > p[1] + 25 && p[1] < 40;
      }
    return n;
  };
  // (At rest only the shadowed seam between the closed lips shows a few.)
  const int open_px = cavity(img), rest_px = cavity(im::synth::render_frame(a, 0, 320, 320));
  std::printf("[ info ] cavity pixels: /a/ %d, rest %d\n", open_px, rest_px);
  EXPECT_GT(open_px, 300);
  EXPECT_LT(rest_px * 5, open_px);

  // Pictures for a person to look at: INNERMOUTH_HEAD_DEBUG_DIR=/tmp/x.
  if (const char* dbg = std::getenv("INNERMOUTH_HEAD_DEBUG_DIR")) {
    const int frames[] = {0, 16, 24, 37, 44, 52, 58, 70, 90, 119};
    const int n = int(std::size(frames)), cell = 320;
    im::Rgba8Image sheet(cell * 5, cell * 3);
    auto blit = [&](const im::Rgba8Image& src, int cx, int cy) {
      for (int y = 0; y < cell; ++y)
        for (int x = 0; x < cell; ++x) std::memcpy(sheet.at(cx * cell + x, cy * cell + y), src.at(x, y), 4);
    };
    for (int k = 0; k < n; ++k) blit(im::synth::render_frame(a, frames[k], cell, cell), k % 5, k / 5);
    im::synth::RenderOptions side;
    const float orbits[] = {-90, -45, 45, 90};
    for (int k = 0; k < 4; ++k) {
      side.orbit_yaw_deg = orbits[k];
      blit(im::synth::render_frame(a, k < 2 ? 0 : 37, cell, cell, side), k, 2);
    }
    side.orbit_yaw_deg = 0;
    side.orbit_pitch_deg = -35;
    blit(im::synth::render_frame(a, 37, cell, cell, side), 4, 2);
    im::write_image_atomic(fs::path(dbg) / "head_sheet.png", sheet);
    im::write_image_atomic(fs::path(dbg) / "head_a_big.png", im::synth::render_frame(a, 37, 800, 800));
    im::write_image_atomic(fs::path(dbg) / "head_rest_big.png", im::synth::render_frame(a, 0, 800, 800));
    im::write_image_atomic(fs::path(dbg) / "head_texture.png", a.texture());
    std::string csv = "frame,mouth_area_mm2,yaw_deg,jaw_deg,open,wide,round,lip_tuck,close\n";
    const auto mt = im::synth::mouth_track(kSeed, im::synth::demo_sentence(), a.frames(), 30);
    for (int f = 0; f < a.frames(); ++f) {
      char line[256];
      std::snprintf(line, sizeof line, "%d,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f\n", f, a.mouth_open_area(f) * 1e6,
                    a.head_yaw_deg(f), mt[f].jaw_deg, mt[f].weights[0], mt[f].weights[1], mt[f].weights[2],
                    mt[f].weights[3], mt[f].weights[4]);
      csv += line;
    }
    im::write_text_atomic(fs::path(dbg) / "head_tracks.csv", csv);
    {
      // Every viseme once: f-a u v-i m-o e, peaks rendered in a row.
      const std::vector<im::synth::TimedSyllable> syl = {{"fa", 12}, {"u", 22}, {"vi", 30}, {"mo", 40}, {"e", 50}};
      const im::synth::HeadAsset v = im::synth::make_head(3, im::synth::make_speaker(3), syl, 100, 30);
      write_bytes(fs::path(dbg) / "visemes.glb", v.glb);
      const im::Animation va = im::load_animation(fs::path(dbg) / "visemes.glb", {});
      const int peaks[] = {13, 17, 26, 31, 35, 41, 45, 54};
      // The mouth, magnified, seen from the face's front.
      const int cw = 320, ch = 200;
      im::Rgba8Image row(cw * 4, ch * 2);
      for (int k = 0; k < 8; ++k) {
        im::synth::RenderOptions front;
        front.orbit_yaw_deg = float(va.head_yaw_deg(peaks[k]));
        front.follow = front.on_mouth = true;
        front.zoom = 4;
        const im::Rgba8Image img = im::synth::render_frame(va, peaks[k], cw, cw, front);
        for (int y = 0; y < ch; ++y)
          for (int x = 0; x < cw; ++x) std::memcpy(row.at((k % 4) * cw + x, (k / 4) * ch + y), img.at(x, 60 + y), 4);
      }
      im::write_image_atomic(fs::path(dbg) / "head_visemes.png", row);
    }
    im::synth::RenderOptions prof;
    prof.orbit_yaw_deg = 90;
    im::write_image_atomic(fs::path(dbg) / "head_profile_big.png", im::synth::render_frame(a, 0, 600, 600, prof));
  }
}

// --- Loader refusals -------------------------------------------------------

TEST(Animation, MissingOrNotGltf) {
  const Shared& s = shared();
  expect_refused(s.dir / "missing.glb", {}, "missing.glb", "no such file");
  const fs::path txt = s.dir / "hello.glb";
  write_text(txt, "hello, I am not glTF");
  expect_refused(txt, {}, "hello.glb", "not a glTF");
  const fs::path trunc = s.dir / "truncated.glb";
  write_bytes(trunc, std::vector<uint8_t>(s.asset.glb.begin(), s.asset.glb.begin() + 5000));
  expect_refused(trunc, {}, "truncated.glb");
  const fs::path bad_json = s.dir / "broken.gltf";
  write_text(bad_json, "{ \"asset\": { \"version\": \"2.0\" ");
  expect_refused(bad_json, {}, "broken.gltf", "JSON");
  const fs::path v1 = s.dir / "old.gltf";
  write_text(v1, R"({"asset": {"version": "1.0"}})");
  expect_refused(v1, {}, "old.gltf", "asset.version");
  // A bufferView past its buffer never reaches tinygltf.
  Glb g = split(s.asset.glb);
  g.doc["bufferViews"][0]["byteLength"] = 1u << 30;
  expect_refused(variant("view_overflow.glb", g), {}, "view_overflow.glb", "bufferViews[0]");
}

TEST(Animation, NoMeshNoPositionNoAnimation) {
  const Shared& s = shared();
  const fs::path empty = s.dir / "empty.gltf";
  write_text(empty, R"({"asset": {"version": "2.0"}})");
  expect_refused(empty, s.sidecar, "empty.gltf", "no mesh");
  Glb g = split(s.asset.glb);
  g.doc["meshes"][0]["primitives"][0]["attributes"].erase("POSITION");
  expect_refused(variant("nopos.glb", g), {}, "nopos.glb", "POSITION");
  g = split(s.asset.glb);
  g.doc.erase("animations");
  expect_refused(variant("noanim.glb", g), {}, "noanim.glb", "no animation");
  g = split(s.asset.glb);
  g.doc["meshes"][0]["extras"].erase("innermouth_landmarks");
  expect_refused(variant("nolm.glb", g), {}, "nolm.glb", "landmarks");
}

TEST(Animation, LandmarkKeysAndTypes) {
  const Shared& s = shared();
  auto bad = [&](const std::string& name, const std::function<void(json&)>& edit, const std::string& needle) {
    expect_refused(s.glb, sidecar_variant(name, edit), name, needle);
  };
  bad("lm_missing.json", [](json& j) { j.erase("chin"); }, "chin");
  bad("lm_unknown.json", [](json& j) { j["nose"] = 3; }, "nose");
  bad("lm_format.json", [](json& j) { j["format"] = "landmarks"; }, "format");
  bad("lm_range.json", [](json& j) { j["ans"] = 10000000; }, "ans");
  bad("lm_negative.json", [](json& j) { j["eye_left"] = -1; }, "eye_left");
  bad("lm_string.json", [](json& j) { j["ans"] = "12"; }, "ans");
  bad("lm_real.json", [](json& j) { j["chin"] = 1.5; }, "chin");
  bad("lm_huge.json", [](json& j) { j["chin"] = 5000000000LL; }, "chin");
  bad("lm_mesh.json", [](json& j) { j["mesh"] = 3; }, "mesh");
  bad("lm_short.json", [](json& j) { j["inner_lip"] = {1, 2, 3, 4, 5}; }, "inner_lip");
  bad("lm_dup.json", [](json& j) { j["inner_lip"][5] = j["inner_lip"][2]; }, "inner_lip[5]");
  bad("lm_notarray.json", [](json& j) { j["inner_lip"] = 4; }, "inner_lip");
  bad("lm_elem.json", [](json& j) { j["inner_lip"][0] = "x"; }, "inner_lip[0]");
  expect_refused(s.glb, s.dir / "lm_absent.json", "lm_absent.json", "no such file");
  const fs::path nj = s.dir / "lm_garbage.json";
  write_text(nj, "{ nope");
  expect_refused(s.glb, nj, "lm_garbage.json", "JSON");
  // The same checks on landmarks in the extras name the glTF file and the field.
  Glb g = split(s.asset.glb);
  g.doc["meshes"][0]["extras"]["innermouth_landmarks"]["ans"] = 99999999;
  expect_refused(variant("extras_range.glb", g), {}, "extras_range.glb", "meshes[0].extras.innermouth_landmarks.ans");
}

TEST(Animation, NonFiniteAndImageBomb) {
  const Shared& s = shared();
  Glb g = split(s.asset.glb);
  {
    // NaN in the first vertex position.
    const int acc = g.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
    const int bv = g.doc["accessors"][acc]["bufferView"];
    const size_t off = g.doc["bufferViews"][bv]["byteOffset"];
    const float nan = std::nanf("");
    std::memcpy(g.bin.data() + off, &nan, 4);
    expect_refused(variant("nan.glb", g), {}, "nan.glb", "non-finite");
  }
  {
    // A PNG header that declares 30000 x 30000 pixels (never decoded).
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
    for (uint32_t v : {30000u, 30000u})
      for (int k = 3; k >= 0; --k) png.push_back(uint8_t(v >> (8 * k)));
    png.insert(png.end(), {8, 6, 0, 0, 0, 0, 0, 0, 0});  // depth, colour type, ..., (bogus) CRC
    g = split(s.asset.glb);
    while (g.bin.size() % 4) g.bin.push_back(0);
    const size_t off = g.bin.size();
    g.bin.insert(g.bin.end(), png.begin(), png.end());
    g.doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", off}, {"byteLength", png.size()}});
    g.doc["images"][0]["bufferView"] = g.doc["bufferViews"].size() - 1;
    expect_refused(variant("bomb.glb", g), {}, "bomb.glb", "30000x30000");
  }
  {
    g = split(s.asset.glb);
    const int acc = g.doc["animations"][0]["samplers"][0]["output"];
    const int bv = g.doc["accessors"][acc]["bufferView"];
    const size_t off = g.doc["bufferViews"][bv]["byteOffset"];
    const float inf = INFINITY;
    std::memcpy(g.bin.data() + off + 16, &inf, 4);
    expect_refused(variant("inf.glb", g), {}, "inf.glb", "non-finite");
  }
}
