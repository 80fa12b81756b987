// The raster pass of issue 5 on the synthetic speaker: the face's vertex
// shader against the CPU evaluation, the scene's mask, ids and mouth
// alignment, golden images at two viewpoints (OpenImageIO idiff-style
// tolerances, one reference set per driver), and the `preview` and `teeth`
// commands through the binary. All with the validation layer on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "formats/animation.h"
#include "phonetics/syllables.h"
#include "formats/teeth.h"
#include "model/teeth_model.h"
#include "phonetics/planner.h"
#include "preview/scene.h"
#include "raster/raster.h"
#include "vk/check.h"
#include "synth/dataset.h"
#include "teeth/teeth.h"
#include "pipeline/inputs.h"
#include "pipeline/preview_job.h"
#include "test_support.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"

namespace fs = std::filesystem;
using namespace im;
using im::test::ctx;

namespace {

// One small synthetic dataset (11 mouth images: the mouth database is not
// used here) and everything the scene needs, for the whole file.
struct World {
  im::test::TempDir tmp{"preview"};  // removed at exit
  fs::path dir = tmp.path();
  std::unique_ptr<pipeline::SceneInputs> in;  // the inputs as preview and render load them
  const Animation* anim = nullptr;
  const TeethInput* teeth_in = nullptr;
  const teeth::TeethExtraction* ex = nullptr;
  const model::TeethModel* teeth = nullptr;
  const TongueDb* db = nullptr;
  const phon::Plan* plan = nullptr;
  const Rgba8Image* wall = nullptr;
};

World& world() {
  static World w;
  static const bool made = [] {
    synth::DatasetOptions o;
    o.out = w.dir / "ds";
    o.mouth_images = 11;
    synth::make_dataset(o);
    w.in = pipeline::load_scene_inputs(pipeline::dataset_files(o.out));
    w.anim = &w.in->anim;
    w.teeth_in = &w.in->teeth_in;
    w.ex = &w.in->extraction;
    w.teeth = &w.in->teeth;
    w.db = &w.in->tongue_db;
    w.plan = &w.in->plan;
    w.wall = &w.in->wall;
    return true;
  }();
  (void)made;
  return w;
}

preview::Scene& scene(int w, int h) {
  static std::map<std::pair<int, int>, std::unique_ptr<preview::Scene>> scenes;
  auto& s = scenes[{w, h}];
  if (!s) {
    World& W = world();
    preview::SceneOptions so;
    so.width = w;
    so.height = h;
    s = std::make_unique<preview::Scene>(ctx(), *W.anim, *W.teeth, *W.db, *W.plan, *W.wall, so);
  }
  return *s;
}

// The frame with the widest mouth opening.
int widest_frame() {
  const Animation& a = *world().anim;
  int best = 0;
  for (int f = 1; f < a.frames(); ++f)
    if (a.mouth_open_area(f) > a.mouth_open_area(best)) best = f;
  return best;
}

class Preview : public im::test::VkTest {};

}  // namespace

TEST_F(Preview, FaceVertexShaderMatchesTheCpuEvaluation) {
  const Animation& a = *world().anim;
  ASSERT_TRUE(a.skinned());
  ASSERT_GE(a.morph_targets().size(), 5u);
  const std::vector<int> frames = {0, 13, 22, widest_frame(), 57, a.frames() - 1};
  const auto all = raster::evaluate_face_gpu(ctx(), a, frames);
  ASSERT_EQ(all.size(), frames.size());
  for (size_t k = 0; k < frames.size(); ++k) {
    const int f = frames[k];
    const std::vector<glm::vec3> cpu = a.positions(f), &gpu = all[k];
    ASSERT_EQ(cpu.size(), gpu.size());
    float worst = 0;
    for (size_t i = 0; i < cpu.size(); ++i) worst = std::max(worst, glm::length(cpu[i] - gpu[i]));
    // Metres; the head is ~0.2 m across, so this is float rounding (FMA).
    EXPECT_LT(worst, 2e-6f) << "frame " << f;
  }
}

TEST_F(Preview, MaskIsEmptyWhenTheLipsAreClosed) {
  preview::Scene& s = scene(640, 360);
  const Animation& a = *world().anim;
  // The rest frame and every frame whose opening is float rounding only.
  std::vector<int> closed = {s.rig().rest_frame()};
  for (int f = 0; f < a.frames(); f += 7)
    if (a.mouth_open_area(f) < 1e-9f) closed.push_back(f);
  ASSERT_GE(closed.size(), 3u);
  for (int f : closed) {
    const preview::SceneFrame sf = s.render(f, {});
    EXPECT_EQ(sf.mask_pixels, 0) << "frame " << f << " (opening " << a.mouth_open_area(f) << " m^2)";
    // The face covers the mouth, and no inside of the head shows.
    for (uint32_t id : sf.raster.ids) ASSERT_TRUE(id == preview::kIdNone || id == preview::kIdFace) << "frame " << f;
  }
}

TEST_F(Preview, OpenMouthShowsTeethTongueAndWallOnlyBetweenTheLips) {
  const int W = 640, H = 360;
  preview::Scene& s = scene(W, H);
  const int f = widest_frame();
  const preview::SceneFrame sf = s.render(f, {});
  ASSERT_GT(sf.mask_pixels, 500);
  int count[6] = {};
  for (uint32_t id : sf.raster.ids) count[std::min<uint32_t>(id, 5)]++;
  EXPECT_GT(count[preview::kIdUpperTeeth] + count[preview::kIdLowerTeeth], 100);
  EXPECT_GT(count[preview::kIdWall], 10);
  EXPECT_EQ(sf.mask_pixels, count[2] + count[3] + count[4] + count[5]);
  // Every mask pixel lies inside the projected inner-lip contour (2 px slack).
  const Landmarks lm = world().anim->landmarks(f);
  std::vector<cv::Point2f> poly;
  for (const glm::vec3& p : lm.inner_lip) {
    const glm::vec4 q = sf.camera.clip_from_world() * glm::vec4(p, 1.0f);
    poly.push_back({(q.x / q.w + 1) * 0.5f * W, (q.y / q.w + 1) * 0.5f * H});
  }
  int outside = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (sf.mask[size_t(y) * W + x] && cv::pointPolygonTest(poly, cv::Point2f(x + 0.5f, y + 0.5f), true) < -2.0)
        ++outside;
  EXPECT_EQ(outside, 0);
  // Depth: the face in front of the inner mouth (depth test on).
  for (size_t i = 0; i < sf.raster.depth.size(); ++i)
    if (sf.mask[i]) {
      ASSERT_LT(sf.raster.depth[i], 1.0f);
    }
}

TEST_F(Preview, TongueShowsOnItsScheduledFrames) {
  preview::Scene& s = scene(640, 360);
  int with = 0, shown = 0;
  for (int f = 0; f < world().anim->frames(); f += 3) {
    const im::TongueFrame tf = im::tongue_frame(*world().plan, *world().db, f);
    const preview::SceneFrame sf = s.render(f, {});
    EXPECT_EQ(sf.tongue_image, tf.image) << f;
    EXPECT_EQ(sf.curl, tf.curl) << f;
    if (tf.image < 0) {
      for (uint32_t id : sf.raster.ids) ASSERT_NE(id, preview::kIdTongue) << "frame " << f;
      continue;
    }
    ++with;
    shown += std::count(sf.raster.ids.begin(), sf.raster.ids.end(), uint32_t(preview::kIdTongue)) > 0;
    // The pose: tip between tip lines P and A, unless curled to the alveolar point.
    const model::TongueShape& sh = s.tongue_shape();
    if (!sf.curl) {
      EXPECT_GE(sf.tongue.z_tip, sh.z_posterior - 1e-5f);
      EXPECT_LE(sf.tongue.z_tip, sh.z_anterior + 1e-5f);
    }
  }
  EXPECT_GT(with, 10);
  EXPECT_GT(shown, 3);  // behind the teeth and lips it is not always in sight
}

TEST_F(Preview, MouthAlignmentMapsTheMouthCentreAndInverts) {
  preview::Scene& s = scene(640, 360);
  for (int f : {0, 22, widest_frame()}) {
    for (preview::View v : {preview::View{}, preview::View{true, 30, 10}}) {
      const preview::Camera cam = s.camera(f, v);
      const composite::MouthAlign al = s.align(f, cam);
      const glm::vec3 c = al.to_db * glm::vec3(al.centre_px, 1);
      EXPECT_NEAR(c.x, 120.5f, 1e-3f);
      EXPECT_NEAR(c.y, 93.0f, 1e-3f);
      const glm::mat3 id = al.to_frame * al.to_db;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(id[i][j], i == j ? 1.0f : 0.0f, 1e-4f);
      // A similarity: equal column norms, orthogonal.
      const glm::vec2 c0(al.to_db[0]), c1(al.to_db[1]);
      EXPECT_NEAR(glm::length(c0), glm::length(c1), 1e-4f);
      EXPECT_NEAR(glm::dot(c0, c1), 0.0f, 1e-4f);
      EXPECT_GT(al.scale, 0.05f);
      EXPECT_LT(al.scale, 20.0f);
    }
  }
  // The cropped mask of the widest opening sits around the database frame's centre.
  const preview::SceneFrame sf = s.render(widest_frame(), {});
  const std::vector<uint8_t> m = composite::crop_mask_to_db(sf.mask, 640, 360, sf.align);
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < 201; ++y)
    for (int x = 0; x < 241; ++x)
      if (m[size_t(y) * 241 + x]) sx += x + 0.5, sy += y + 0.5, ++n;
  ASSERT_GT(n, 100);
  // Not exactly centred: with the head turned 33 degrees the visible part of
  // the cavity lies toward the far side of the opening.
  EXPECT_NEAR(sx / n, 120.5, 30);
  EXPECT_NEAR(sy / n, 93.0, 30);
}

TEST_F(Preview, CropAndPasteBackRoundTrip) {
  const int W = 640, H = 360;
  preview::Scene& s = scene(W, H);
  const preview::SceneFrame sf = s.render(widest_frame(), preview::View{true, 33, 0});
  const Rgba8Image crop = composite::crop_to_db(sf.raster.colour, sf.align);
  const std::vector<uint8_t> cmask = composite::crop_mask_to_db(sf.mask, W, H, sf.align);
  // Paste a flat colour back: it lands exactly on the frame's mask (up to the
  // nearest-neighbour resampling at the edge) and nowhere else.
  Rgba8Image flat(crop.width, crop.height);
  for (size_t i = 0; i < flat.px.size(); i += 4) flat.px[i] = 255, flat.px[i + 3] = 255;
  const Rgba8Image out = composite::paste_from_db(sf.raster.colour, flat, cmask, sf.align);
  int changed = 0, on_mask = 0, off_mask_changed = 0;
  for (size_t i = 0; i < sf.mask.size(); ++i) {
    const bool diff = !std::equal(out.px.begin() + i * 4, out.px.begin() + i * 4 + 4, sf.raster.colour.px.begin() + i * 4);
    changed += diff;
    on_mask += sf.mask[i] != 0;
    if (diff && !sf.mask[i]) {
      // Off the mask only next to it.
      const int x = int(i % W), y = int(i / W);
      bool near = false;
      for (int dy = -3; dy <= 3 && !near; ++dy)
        for (int dx = -3; dx <= 3 && !near; ++dx) {
          const int xx = x + dx, yy = y + dy;
          near = xx >= 0 && yy >= 0 && xx < W && yy < H && sf.mask[size_t(yy) * W + xx];
        }
      off_mask_changed += !near;
    }
  }
  ASSERT_GT(on_mask, 200);
  EXPECT_NEAR(double(changed), double(on_mask), 0.25 * on_mask);
  EXPECT_EQ(off_mask_changed, 0);
  // The crop itself pasted back reproduces the frame inside the mask, up to
  // two bilinear resamplings.
  const Rgba8Image same = composite::paste_from_db(sf.raster.colour, crop, cmask, sf.align);
  double err = 0;
  int n = 0;
  for (size_t i = 0; i < sf.mask.size(); ++i)
    if (sf.mask[i])
      for (int c = 0; c < 3; ++c) err += std::abs(int(same.px[i * 4 + c]) - int(sf.raster.colour.px[i * 4 + c])), ++n;
  EXPECT_LT(err / n, 12.0);
  EXPECT_THROW(composite::paste_from_db(sf.raster.colour, Rgba8Image(10, 10), cmask, sf.align), InputError);
}

TEST_F(Preview, TipsFollowTheRig) {
  preview::Scene& s = scene(320, 180);
  for (int f : {0, 30, widest_frame()}) {
    const preview::SceneFrame sf = s.render(f, {});
    EXPECT_EQ(sf.upper_tip, s.rig().upper_tip(f));
    EXPECT_EQ(sf.lower_tip, s.rig().lower_tip(f));
  }
}

TEST_F(Preview, TongueDrawRefusesAMismatchedTexture) {
  raster::Renderer r(ctx(), 64, 48);
  const int t = r.add_texture(Rgba8Image(16, 8));
  model::TongueParams p{};
  p.width = 17;
  p.height = 8;
  EXPECT_THROW(r.draw_tongue(p, t, glm::mat4(1), 4, {}), vk::VulkanError);
  EXPECT_THROW(r.draw_tongue(p, 5, glm::mat4(1), 4, {}), vk::VulkanError);
}

// --- golden images -------------------------------------------------------

namespace {

// OpenImageIO idiff's rule with the numbers: fail when more than
// 0.02 % of the values (every channel of every pixel, in [0, 1]) differ by
// more than 0.004, or any by more than 0.012.
struct Diff {
  double frac_over = 0, max = 0;
  bool pass() const { return frac_over <= 0.0002 && max <= 0.012; }
};
Diff compare(const Rgba8Image& a, const Rgba8Image& b) {
  Diff d;
  size_t over = 0;
  for (size_t i = 0; i < a.px.size(); ++i) {
    const double e = std::abs(int(a.px[i]) - int(b.px[i])) / 255.0;
    d.max = std::max(d.max, e);
    over += e > 0.004;
  }
  d.frac_over = double(over) / double(a.px.size());
  return d;
}

// "llvmpipe (LLVM 15.0.6, 256 bits)" -> "llvmpipe".
std::string driver_key() {
  std::string n = ctx().device_name(), k;
  for (char c : n) {
    if (c == ' ' || c == '(') break;
    k += char(std::tolower(static_cast<unsigned char>(c)));
  }
  return k.empty() ? "unknown" : k;
}

}  // namespace

TEST_F(Preview, GoldenImagesAtTwoViewpoints) {
  const fs::path dir = fs::path(INNERMOUTH_SOURCE_DIR) / "tests" / "golden" / driver_key();
  const bool update = std::getenv("INNERMOUTH_UPDATE_GOLDEN") != nullptr;
  if (!update && !fs::exists(dir))
    GTEST_SKIP() << "no golden images for the driver \"" << ctx().device_name() << "\" in " << dir
                 << " (make them with INNERMOUTH_UPDATE_GOLDEN=1)";
  preview::Scene& s = scene(400, 224);
  const preview::View views[2] = {{}, {true, 30, 12}};
  const int frames[3] = {22, widest_frame(), 60};
  for (int v = 0; v < 2; ++v)
    for (int f : frames) {
      const preview::SceneFrame sf = s.render(f, views[v]);
      const fs::path ref = dir / ("frame" + std::to_string(f) + "-view" + std::to_string(v) + ".png");
      if (update) {
        fs::create_directories(dir);
        write_image_atomic(ref, sf.raster.colour);
        continue;
      }
      ASSERT_TRUE(fs::exists(ref)) << ref;
      const Rgba8Image want = read_image(ref);
      ASSERT_EQ(want.width, sf.raster.colour.width);
      ASSERT_EQ(want.height, sf.raster.colour.height);
      const Diff d = compare(sf.raster.colour, want);
      EXPECT_TRUE(d.pass()) << ref << ": " << d.frac_over * 100 << " % of values differ by more than 0.004, max "
                            << d.max;
      EXPECT_GT(sf.mask_pixels, 0) << "frame " << f << " view " << v << " should show the inner mouth";
    }
}

// --- the commands ---------------------------------------------------------

TEST(PreviewCli, WritesEveryPerFrameImageAndTheJson) {
  im::test::TempDir t("pvcli");
  const fs::path ds = world().dir / "ds", out = t.path() / "pv";
  const int f = widest_frame();
  const std::string frames = std::to_string(f) + "-" + std::to_string(f + 1);
  auto r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + out.string() + " --frames " + frames +
                                 " --size 320x180 --view 10,5",
                             t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* sub : {"colour", "mask", "ids", "depth", "mouth", "mouth-mask", "mouth-ids"})
    for (int k : {f, f + 1}) {
      char name[16];
      std::snprintf(name, sizeof name, "%04d.png", k);
      EXPECT_TRUE(fs::exists(out / sub / name)) << sub << "/" << name;
    }
  EXPECT_TRUE(fs::exists(out / "teeth" / "upper.png"));
  char first[16];
  std::snprintf(first, sizeof first, "%04d.png", f);
  const Rgba8Image mouth = read_image(out / "mouth" / first);
  EXPECT_EQ(mouth.width, 241);
  EXPECT_EQ(mouth.height, 201);
  const nlohmann::json j = nlohmann::json::parse(im::test::slurp(out / "frames.json"));
  EXPECT_EQ(j["format"], "innermouth-preview");
  EXPECT_EQ(j["camera"], "orbit");
  ASSERT_EQ(j["frames"].size(), 2u);
  EXPECT_EQ(j["frames"][0]["frame"], f);
  EXPECT_GT(j["frames"][0]["mask_pixels"].get<int>(), 0);
  EXPECT_EQ(j["frames"][0]["to_db"].size(), 2u);
  EXPECT_FALSE(fs::exists(out.string() + ".partial-" + std::to_string(::getpid())));

  // mouth-ids/ is cropped as mouth-mask/ is (nearest, the same map), so its
  // ids 2-5 (the inner mouth) are exactly the mask's pixels; and `detail
  // --ids` reads it for the colour breakdown (issue 14).
  const std::vector<uint8_t> ids = im::pipeline::read_ids_image(out / "mouth-ids" / first, 241, 201);
  const std::vector<uint8_t> mm = im::read_mask(out / "mouth-mask" / first, 241, 201);
  size_t teeth = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    ASSERT_EQ(mm[i] > 127, ids[i] >= 2 && ids[i] <= 5) << "pixel " << i;
    teeth += ids[i] == 2 || ids[i] == 3;
  }
  EXPECT_GT(teeth, 50u);
  const fs::path rep = t.path() / "detail.json";
  r = im::test::run_cli("detail -q --input " + (out / "mouth" / first).string() + " --mask " +
                            (out / "mouth-mask" / first).string() + " --ids " + (out / "mouth-ids" / first).string() +
                            " --mouth-db " + (ds / "mouth-db").string() + " --out " + (t.path() / "d.png").string() +
                            " --report " + rep.string() + " --detail-colour paper",
                        t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json d = nlohmann::json::parse(im::test::slurp(rep));
  ASSERT_EQ(d["frames"].size(), 1u);
  const nlohmann::json& fr = d["frames"][0];
  EXPECT_EQ(fr["teeth_selection"], "ids");
  EXPECT_EQ(fr["teeth_pixels"].get<size_t>(), teeth);
  ASSERT_TRUE(fr.contains("breakdown"));
  EXPECT_TRUE(fr["breakdown"]["boundary"].contains("tooth"));  // on the mask's edge the lips meet the teeth
  EXPECT_EQ(d["options"]["poisson_agree"], -1);
  // A picture that is not an id image is refused, naming the pixel.
  r = im::test::run_cli("detail -q --input " + (out / "mouth" / first).string() + " --mask " +
                            (out / "mouth-mask" / first).string() + " --ids " + (out / "mouth" / first).string() +
                            " --mouth-db " + (ds / "mouth-db").string() + " --out " + (t.path() / "e.png").string(),
                        t.path());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("pixel ("), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path() / "e.png"));
}

TEST(PreviewCli, MouthCropsFollowTheMouthDatabasesFrame) {
  // The same frame aligned to the dataset's mouth database (its manifest's
  // frame: (120.5, 93), half width 62) and to one framed otherwise.
  im::test::TempDir t("pvframe");
  const fs::path ds = world().dir / "ds";
  nlohmann::json m = nlohmann::json::parse(im::test::slurp(ds / "mouth-db" / "manifest.json"));
  ASSERT_EQ(m["version"], 2);
  ASSERT_EQ(m["frame"]["mouth_centre"], nlohmann::json::array({120.5, 93.0}));
  m["frame"] = {{"mouth_centre", {100.0, 80.0}}, {"mouth_half_width", 50.0}};
  fs::create_directories(t.path() / "mdb");
  write_text_atomic(t.path() / "mdb" / "manifest.json", m.dump());  // the manifest alone is read
  const std::string f = std::to_string(widest_frame());
  auto run = [&](const std::string& name, const std::string& extra) {
    auto r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + (t.path() / name).string() +
                                   " --frames " + f + " --size 320x180 --view 10,5" + extra,
                               t.path());
    EXPECT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(im::test::slurp(t.path() / name / "frames.json"));
    const auto& a = j["frames"][0];
    auto mat = [](const nlohmann::json& r) {
      glm::mat3 M(1.0f);
      for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 3; ++k) M[k][i] = r[i][k].get<float>();
      return M;
    };
    return std::pair{mat(a["to_db"]), mat(a["to_frame"])};
  };
  const auto [to_db0, to_frame0] = run("default", "");
  const auto [to_db1, to_frame1] = run("framed", " --mouth-db " + (t.path() / "mdb").string());
  const glm::vec3 centre = to_db1 * (to_frame0 * glm::vec3(120.5f, 93.0f, 1.0f));
  EXPECT_NEAR(centre.x, 100.0f, 1e-2);
  EXPECT_NEAR(centre.y, 80.0f, 1e-2);
  EXPECT_NEAR(glm::length(glm::vec2(to_db1[0])) / glm::length(glm::vec2(to_db0[0])), 50.0f / 62.0f, 1e-4);
  (void)to_frame1;
}

TEST(PreviewCli, BadArgumentsAndInputsExitCleanly) {
  im::test::TempDir t("pvbad");
  const fs::path ds = world().dir / "ds", out = t.path() / "pv";
  auto r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + out.string() + " --frames 5-2", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + out.string() + " --frames 0-100000", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + out.string() + " --view 10,abc", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  r = im::test::run_cli("preview --animation " + (ds / "animation.glb").string() + " --out " + out.string(), t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--teeth"), std::string::npos) << r.err;
  // A broken input: exit 1 naming it, and nothing left at --out.
  r = im::test::run_cli("preview --animation " + (ds / "animation.glb").string() + " --landmarks " +
                            (ds / "landmarks.json").string() + " --teeth " + (ds / "teeth.png").string() +
                            " --teeth-landmarks " + (ds / "teeth-landmarks.json").string() + " --syllables " +
                            (ds / "nope.txt").string() + " --tongue-db " + (ds / "tongue-db").string() + " --wall " +
                            (ds / "wall.png").string() + " --out " + out.string(),
                        t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("nope.txt"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(t.path()))
    EXPECT_EQ(e.path().filename().string().find("pv.partial"), std::string::npos) << e.path();
  // An existing --out without --force.
  fs::create_directories(out);
  r = im::test::run_cli("preview --dataset " + ds.string() + " --out " + out.string() + " --frames 0", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
}
