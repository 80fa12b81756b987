// Real footage (issue 13): the pose of a filmed face (model/face_pose.h)
// against known answers, `innermouth restore` on real photos Debian ships
// (dlib's examples/johns) and on a video made of them, and `innermouth eval`
// on a small part of the repository's real protocol (tools/eval/).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"
#include "core/image.h"
#include "example/dlib_example.h"
#include "model/face_pose.h"
#include "formats/teeth.h"
#include "pipeline/eval_job.h"
#include "pipeline/restore_job.h"
#include "teeth/teeth.h"
#include "tonguedb/tongue_db.h"
#include "test_support.h"
#include "video/decoder.h"
#include "video/encoder.h"

namespace fs = std::filesystem;
using im::Rgba8Image;
using nlohmann::json;

namespace {

const fs::path kJohns = "/usr/share/doc/libdlib19.1/examples/johns";

glm::dmat3 rot(double yaw_deg, double pitch_deg, double roll_deg) {
  const double y = yaw_deg * std::numbers::pi / 180, p = pitch_deg * std::numbers::pi / 180,
               r = roll_deg * std::numbers::pi / 180;
  const glm::dmat3 Ry(std::cos(y), 0, -std::sin(y), 0, 1, 0, std::sin(y), 0, std::cos(y));
  const glm::dmat3 Rx(1, 0, 0, 0, std::cos(p), std::sin(p), 0, -std::sin(p), std::cos(p));
  const glm::dmat3 Rz(std::cos(r), std::sin(r), 0, -std::sin(r), std::cos(r), 0, 0, 0, 1);
  const glm::dmat3 front(1, 0, 0, 0, -1, 0, 0, 0, -1);  // head y up -> camera y down, head z -> camera -z
  return front * Ry * Rx * Rz;
}

// The generic face's modelled points seen by a known pose (others left at 0).
std::vector<glm::vec2> landmarks_of(const im::model::FacePose& p) {
  std::vector<glm::vec2> lm(68, glm::vec2(0));
  for (int i = 0; i < 68; ++i) {
    try {
      lm[size_t(i)] = glm::vec2(p.project(im::model::generic_face_point(i)));
    } catch (const im::InputError&) {
    }
  }
  return lm;
}

double angle_between(const glm::dmat3& a, const glm::dmat3& b) {
  const glm::dmat3 d = glm::transpose(a) * b;
  return std::acos(std::clamp((d[0][0] + d[1][1] + d[2][2] - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi;
}

Rgba8Image upscaled(const fs::path& jpg, double s) {
  const Rgba8Image img = im::read_image(jpg);
  cv::Mat src(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data())), dst;
  cv::resize(src, dst, cv::Size(int(img.width * s), int(img.height * s)), 0, 0, cv::INTER_CUBIC);
  Rgba8Image out(dst.cols, dst.rows);
  std::copy(dst.data, dst.data + out.px.size(), out.px.begin());
  return out;
}

// dlib's example mouth database (other people than the Johns), made once per test process.
const fs::path& example_db() {
  static const im::test::TempDir dir("example-db");
  static const fs::path db = [] {
    im::make_dlib_example(dir.path());
    return dir.path() / "mouth-db";
  }();
  return db;
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

}  // namespace

TEST(FacePose, RecoversAKnownPoseFromItsLandmarks) {
  const im::model::CameraIntrinsics cam = im::model::default_camera(640, 480);
  for (const auto& [yaw, pitch, roll] : {std::tuple{0.0, 0.0, 0.0}, {20.0, -10.0, 5.0}, {-33.0, 8.0, -12.0}}) {
    im::model::FacePose truth;
    truth.R = rot(yaw, pitch, roll);
    truth.t = {12, -7, 640};
    truth.cam = cam;
    const std::vector<glm::vec2> lm = landmarks_of(truth);
    const im::model::FacePose got = im::model::estimate_pose(lm, cam);
    EXPECT_LT(angle_between(got.R, truth.R), 0.05) << yaw << " " << pitch << " " << roll;
    EXPECT_LT(glm::length(got.t - truth.t), 0.5);
    EXPECT_LT(got.rms_px, 0.01);
    const glm::dvec3 a = got.angles_deg();
    EXPECT_NEAR(a.x, truth.angles_deg().x, 0.05);
    EXPECT_NEAR(a.y, truth.angles_deg().y, 0.05);
    EXPECT_NEAR(a.z, truth.angles_deg().z, 0.05);
    if (yaw != 0) {
      EXPECT_EQ(a.x > 0, yaw > 0) << "rot(yaw > 0) points the face toward image right";
    }
    // A guess from a nearby pose (video) gives the same answer.
    im::model::FacePose near = truth;
    near.R = rot(yaw + 4, pitch - 3, roll);
    near.t += glm::dvec3(5, 5, 30);
    EXPECT_LT(angle_between(im::model::estimate_pose(lm, cam, &near).R, truth.R), 0.05);
  }
}

TEST(FacePose, BackProjectionClipMatrixAndProjectionAgree) {
  im::model::FacePose p;
  p.R = rot(25, -5, 3);
  p.t = {-20, 10, 500};
  p.cam = im::model::default_camera(321, 239);  // odd sizes: the principal point off the pixel grid
  const glm::mat4 clip = im::model::clip_from_camera(p.cam, 50, 5000);
  for (int i : {8, 27, 30, 33, 36, 45, 48, 54, 62, 66}) {
    const glm::dvec3 h = im::model::generic_face_point(i);
    const glm::dvec2 px = p.project(h);
    const glm::dvec3 back = p.back_project(px, h.z);
    EXPECT_LT(glm::length(back - h), 1e-6) << i;
    const glm::vec4 c = clip * glm::vec4(glm::vec3(p.to_camera(h)), 1.0f);
    EXPECT_NEAR((c.x / c.w + 1) * 0.5 * 321, px.x, 1e-3) << i;
    EXPECT_NEAR((c.y / c.w + 1) * 0.5 * 239, px.y, 1e-3) << i;
    EXPECT_GT(c.z / c.w, 0.0f);
    EXPECT_LT(c.z / c.w, 1.0f);
  }
}

TEST(FacePose, TheJawOpensTheLowerRowAboutItsHingeAndTheUpperRowStays) {
  im::model::FacePose p;
  p.R = rot(0, 0, 0);
  p.t = {0, 0, 600};
  p.cam = im::model::default_camera(640, 480);
  std::vector<glm::vec2> lm = landmarks_of(p);
  const double shut = im::model::jaw_angle(p, lm);
  lm[8].y += 12;  // the chin drops 12 px
  const double open = im::model::jaw_angle(p, lm);
  EXPECT_GT(open, shut + 0.05);
  im::model::TeethPlacement place;
  place.upper_tip = {0, -24, -5};
  place.lower_tip = {0, -25, -7};
  place.photo_jaw = shut;
  const im::model::TeethPose a = im::model::pose_teeth(place, p, shut), b = im::model::pose_teeth(place, p, open);
  EXPECT_EQ(a.upper, b.upper);
  EXPECT_NEAR(b.jaw_delta, open - shut, 1e-12);
  // The lower tip (row-space origin) moves down the image (camera +y) and back (camera +z).
  EXPECT_GT(b.lower[3].y, a.lower[3].y + 1);
  EXPECT_GT(b.lower[3].z, a.lower[3].z);
  // At the photo's own jaw the tips sit where the placement put them.
  EXPECT_NEAR(a.lower[3].y, float(p.to_camera(place.lower_tip).y), 1e-3);
  EXPECT_NEAR(a.upper[3].x, float(p.to_camera(place.upper_tip).x), 1e-3);
}

TEST(Eval, MaskedLumaPsnrIsEquationFour) {
  Rgba8Image a(8, 4), b(8, 4);
  std::fill(a.px.begin(), a.px.end(), uint8_t(160));
  b = a;
  std::vector<uint8_t> mask(32, 0);
  for (int i = 0; i < 16; ++i) {
    mask[size_t(i)] = 255;
    for (int c = 0; c < 3; ++c) b.px[size_t(i) * 4 + c] = 170;  // luma differs by 10 inside
  }
  for (int i = 16; i < 32; ++i) b.px[size_t(i) * 4] = 0;  // outside: not counted
  EXPECT_NEAR(im::pipeline::masked_luma_psnr(a, b, mask), 10 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
  EXPECT_TRUE(std::isinf(im::pipeline::masked_luma_psnr(a, a, mask)));
  EXPECT_TRUE(std::isnan(im::pipeline::masked_luma_psnr(a, b, std::vector<uint8_t>(32, 0))));
  // Only luminance counts: a change of hue with the same Rec. 601 luma is no error.
  Rgba8Image c = a;
  c.px[0] = 160 + 58;   // +58 R (0.299 * 58 = 17.342) ...
  c.px[2] = 160 - 152;  // ... -152 B (0.114 * 152 = 17.328): luma moves by 0.014
  EXPECT_GT(im::pipeline::masked_luma_psnr(a, c, mask), 60);
}

class RestoreCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::is_directory(kJohns)) GTEST_SKIP() << kJohns << " missing (Debian package libdlib19.1)";
    const fs::path J = kJohns / "John_Salley";
    im::write_image_atomic(dir_.path() / "teeth.png", upscaled(J / "000179_02159509.jpg", 3));
    im::write_image_atomic(dir_.path() / "target.png", upscaled(J / "000183_02159543.jpg", 3));
  }
  std::string common() const {
    const fs::path ds = im::test::render_dataset();
    return "--teeth " + q(dir_.path() / "teeth.png") + " --tongue-db " + q(ds / "tongue-db") + " --wall " +
           q(ds / "wall.png") + " --mouth-db " + q(example_db());
  }
  im::test::TempDir dir_{"restore"};
};

TEST_F(RestoreCli, ARealPhotoChangesOnlyInsideItsInnerLips) {
  const fs::path out = dir_.path() / "out";
  const auto r = im::test::run_cli("restore -q --input " + q(dir_.path() / "target.png") + " " + common() +
                                       " --out " + q(out),
                                   dir_.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(im::test::slurp(out / "restore.json"));
  EXPECT_EQ(j["summary"]["restored"], 1);
  EXPECT_EQ(j["validation"]["errors"], 0);
  const json& f = j["frames"][0];
  EXPECT_EQ(f["status"], "restored");
  EXPECT_EQ(f["landmarks"], "dlib");
  EXPECT_LT(std::fabs(f["pose"]["yaw_deg"].get<double>()), 20);  // a frontal photo
  const Rgba8Image in = im::read_image(dir_.path() / "target.png");
  const Rgba8Image res = im::read_image(out / "frames" / "0000.png");
  const std::vector<uint8_t> mask = im::read_mask(out / "mask" / "0000.png", in.width, in.height);
  ASSERT_EQ(res.width, in.width);
  int inside = 0, changed_inside = 0, changed_outside = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    const bool diff = !std::equal(&in.px[i * 4], &in.px[i * 4] + 3, &res.px[i * 4]);
    if (mask[i] > 127) {
      ++inside;
      changed_inside += diff;
    } else {
      changed_outside += diff;
    }
  }
  EXPECT_EQ(changed_outside, 0);
  EXPECT_GT(inside, 2000);                // the smile's inner lips at 450x450
  EXPECT_GT(changed_inside, inside / 2);  // and the mouth rebuilt inside them
  EXPECT_EQ(f["mask_pixels"], inside);
  // --force replaces; without it a second run is refused (exit 2).
  EXPECT_EQ(im::test::run_cli("restore -q --input " + q(dir_.path() / "target.png") + " " + common() + " --out " +
                                  q(out),
                              dir_.path())
                .code,
            2);
}

TEST_F(RestoreCli, FramesWithoutAFaceArePassedThroughAndListed) {
  const fs::path in = dir_.path() / "in";
  fs::create_directories(in);
  Rgba8Image grey(200, 150);
  std::fill(grey.px.begin(), grey.px.end(), uint8_t(128));
  im::write_image_atomic(in / "a-grey.png", grey);
  fs::copy_file(dir_.path() / "target.png", in / "b-face.png");
  const fs::path out = dir_.path() / "out";
  const auto r = im::test::run_cli("restore -q --no-detail --input " + q(in) + " " + common() + " --out " + q(out),
                                   dir_.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(im::test::slurp(out / "restore.json"));
  EXPECT_EQ(j["summary"]["frames"], 2);
  EXPECT_EQ(j["summary"]["passed_through"], 1);
  ASSERT_EQ(j["passed_through"].size(), 1u);
  EXPECT_EQ(j["passed_through"][0]["frame"], 0);
  EXPECT_EQ(j["passed_through"][0]["reason"], "no face found");
  EXPECT_EQ(im::read_image(out / "frames" / "0000.png").px, grey.px);
  EXPECT_FALSE(fs::exists(out / "mask" / "0000.png"));
  EXPECT_EQ(j["frames"][1]["status"], "restored");
  EXPECT_TRUE(fs::exists(out / "raster" / "0001.png"));
  // A landmark file that is not there is an input error naming it (exit 1).
  const auto bad = im::test::run_cli("restore -q --force --input " + q(in / "b-face.png") + " --landmarks " +
                                         q(dir_.path() / "none.json") + " " + common() + " --out " + q(out),
                                     dir_.path());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("none.json"), std::string::npos) << bad.err;
}

TEST_F(RestoreCli, ATimingPutsTheTongueOnItsScheduleEvenWhenItOutlastsTheInput) {
  // "te" at frame 0: the tongue of D-A(te)-B(ta) in its "in" part; the
  // timing runs past the one-frame input (planned whole, not refused).
  std::ofstream(dir_.path() / "syl.txt") << "te: 0\nta: 8\n_: 20\n";
  const fs::path out = dir_.path() / "out";
  const auto r = im::test::run_cli("restore -q --no-detail --input " + q(dir_.path() / "target.png") + " " + common() +
                                       " --syllables " + q(dir_.path() / "syl.txt") + " --out " + q(out),
                                   dir_.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(im::test::slurp(out / "restore.json"));
  EXPECT_GE(j["frames"][0]["tongue_image"].get<int>(), 0);
  // Without a timing no tongue is drawn.
  const auto r2 = im::test::run_cli("restore -q --no-detail --force --input " + q(dir_.path() / "target.png") + " " +
                                        common() + " --out " + q(out),
                                    dir_.path());
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(json::parse(im::test::slurp(out / "restore.json"))["frames"][0]["tongue_image"], -1);
}

TEST_F(RestoreCli, AVideoKeepsItsRateAndSpeechAndGetsAFlickerScore) {
  // Six frames of the photo drifting 2 px a frame, at 24000/1001 fps, with speech.
  const Rgba8Image photo = im::read_image(dir_.path() / "target.png");
  im::test::write_wav(dir_.path() / "s.wav", 16000, 0.4);
  im::video::EncodeOptions eo;
  eo.fps = 24000.0 / 1001.0;
  eo.audio = dir_.path() / "s.wav";
  {
    im::video::Mp4Writer w(dir_.path() / "in.mp4", photo.width, photo.height, eo);
    for (int k = 0; k < 6; ++k) {
      Rgba8Image f = photo;
      for (int y = 0; y < photo.height; ++y)
        for (int x = 0; x < photo.width; ++x)
          std::copy_n(photo.at(std::max(0, x - 2 * k), y), 4, f.at(x, y));
      w.add(f);
    }
    w.finish();
  }
  const fs::path out = dir_.path() / "out";
  const auto r = im::test::run_cli("restore -q --input " + q(dir_.path() / "in.mp4") + " " + common() + " --out " +
                                       q(out) + " --video " + q(dir_.path() / "out.mp4"),
                                   dir_.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(im::test::slurp(out / "restore.json"));
  EXPECT_EQ(j["summary"]["frames"], 6);
  EXPECT_EQ(j["summary"]["restored"], 6);
  ASSERT_TRUE(j.contains("flicker"));
  EXPECT_EQ(j["flicker"]["pairs"], 5);
  EXPECT_GT(j["flicker"]["score"].get<double>(), 0.0);
  EXPECT_NEAR(j["summary"]["fps_input"].get<double>(), 24000.0 / 1001.0, 1e-3);
  im::video::VideoReader v(dir_.path() / "out.mp4");
  EXPECT_NEAR(v.info().fps(), 24000.0 / 1001.0, 1e-3);
  EXPECT_TRUE(v.info().has_audio);
  Rgba8Image f;
  int n = 0;
  while (v.next(f)) ++n;
  EXPECT_EQ(n, 6);
}

// A Restorer caches each teeth photo's drawing: a later photo loaded where
// a freed one lay (the same address) must not be drawn with the old one's
// cache (eval loads two photos per person; this gave every person after the
// first someone else's teeth).
TEST(RestoreLib, ATeethPhotoLoadedAfterAnotherIsDrawnAsItself) {
  if (!fs::is_directory(kJohns)) GTEST_SKIP() << kJohns << " missing (Debian package libdlib19.1)";
  im::test::TempDir dir("restore-lib");
  const fs::path ds = im::test::render_dataset();
  const im::TongueDb tdb = im::load_tongue_db_any(ds / "tongue-db");
  const Rgba8Image wall = im::load_wall(ds / "wall.png");
  for (const auto& [name, file] : {std::pair{"a.png", "John_Salley/000179_02159509.jpg"},
                                   std::pair{"b.png", "John_Savage/000264_01099001.jpg"},
                                   std::pair{"t.png", "John_Salley/000183_02159543.jpg"}})
    im::write_image_atomic(dir.path() / name, upscaled(kJohns / file, 3));
  const Rgba8Image target = im::read_image(dir.path() / "t.png");
  const auto lm = im::teeth::find_face_landmarks(target, dir.path() / "t.png", im::teeth::ExtractOptions{}.predictor);
  ASSERT_TRUE(lm);
  im::pipeline::RestoreOptions ro;
  ro.detail = false;
  const auto errors_before = im::test::ctx().validation_errors();
  im::pipeline::Restorer first(im::test::ctx(), tdb, wall, {}, false, im::SearchMode::Auto, false);
  Rgba8Image with_a;
  {
    const auto a = im::pipeline::load_restore_teeth(dir.path() / "a.png", {});
    with_a = first.restore(target, *lm, *a, {}, ro).out;
  }
  const auto b = im::pipeline::load_restore_teeth(dir.path() / "b.png", {});
  const Rgba8Image b_after_a = first.restore(target, *lm, *b, {}, ro).out;
  im::pipeline::Restorer fresh(im::test::ctx(), tdb, wall, {}, false, im::SearchMode::Auto, false);
  const Rgba8Image b_alone = fresh.restore(target, *lm, *b, {}, ro).out;
  EXPECT_TRUE(b_after_a.px == b_alone.px);
  EXPECT_FALSE(b_alone.px == with_a.px);  // the two photos' teeth differ
  EXPECT_EQ(im::test::ctx().validation_errors(), errors_before);
}

TEST(EvalCli, RunsOnASmallPartOfTheRealProtocol) {
  if (!fs::is_directory(kJohns)) GTEST_SKIP() << kJohns << " missing (Debian package libdlib19.1)";
  im::test::TempDir dir("eval");
  std::string log;
  const std::string tool = std::string(INNERMOUTH_SOURCE_DIR) + "/tools/eval/make-protocol.sh";
  ASSERT_EQ(im::test::run_shell("bash " + tool + " --out " + q(dir.path() / "p") + " --innermouth " +
                                    q(INNERMOUTH_CLI) + " --dataset " + q(im::test::render_dataset()) +
                                    " --mouth-db " + q(example_db()) + " --people 2 2>&1",
                                log),
            0)
      << log;
  const json p = json::parse(im::test::slurp(dir.path() / "p" / "protocol.json"));
  ASSERT_EQ(p["people"].size(), 2u);
  EXPECT_EQ(p["people"][0]["name"], "John_Salley");
  const auto r = im::test::run_cli("eval -q --protocol " + q(dir.path() / "p" / "protocol.json") + " --out " +
                                       q(dir.path() / "e") + " --max-targets 2",
                                   dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json e = json::parse(im::test::slurp(dir.path() / "e" / "eval.json"));
  EXPECT_EQ(e["validation"]["errors"], 0);
  EXPECT_EQ(e["targets"].size() + e["skipped"].size(), 4u);
  ASSERT_GE(e["targets"].size(), 2u);
  for (const char* a : {"full", "other_teeth", "still_tongue", "no_detail", "telea"}) {
    const double m = e["approaches"][a]["mean_db"].get<double>();
    EXPECT_GT(m, 3.0) << a;
    EXPECT_LT(m, 60.0) << a;
    EXPECT_TRUE(fs::exists(dir.path() / "e" / (std::string("sheet-") + a + ".png"))) << a;
  }
  EXPECT_EQ(e["gaps"].size(), 5u);
  EXPECT_EQ(e["approaches"]["full"]["paper_db"], 15.65);
  EXPECT_TRUE(fs::exists(dir.path() / "e" / "table.png"));
}

TEST(EvalCli, RefusesADatabaseThatKnowsThePersonAndATeethPhotoAmongTheTargets) {
  if (!fs::is_directory(kJohns)) GTEST_SKIP() << kJohns << " missing (Debian package libdlib19.1)";
  im::test::TempDir dir("eval-refuse");
  const im::MouthDb db = im::load_mouth_db_manifest(example_db());
  const fs::path ds = im::test::render_dataset();
  const fs::path J = kJohns / "John_Salley";
  auto protocol = [&](const std::string& subject, const fs::path& target) {
    json p;
    p["format"] = "innermouth-eval-protocol";
    p["version"] = 1;
    p["mouth_db"] = example_db().string();
    p["tongue_db"] = (ds / "tongue-db").string();
    p["wall"] = (ds / "wall.png").string();
    p["people"] = json::array({{{"name", "John_Salley"}, {"subject", subject},
                                {"teeth", (J / "000179_02159509.jpg").string()},
                                {"other_teeth", (kJohns / "John_Savage" / "000264_01099001.jpg").string()},
                                {"targets", json::array({{{"image", target.string()}}})}}});
    std::ofstream(dir.path() / "p.json") << p.dump(1);
    return im::test::run_cli("eval -q --protocol " + q(dir.path() / "p.json") + " --out " + q(dir.path() / "e"),
                             dir.path());
  };
  auto r = protocol(db.entries.at(3).subject, J / "000183_02159543.jpg");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("people[0].subject"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("holds an image of"), std::string::npos) << r.err;
  r = protocol("John_Salley", J / "000179_02159509.jpg");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("people[0].targets[0].image"), std::string::npos) << r.err;
}
