// `innermouth teeth` through the real binary (src/cli/cmd_teeth.cpp): the
// synthetic speaker's photo with and without its landmark file, a real photo
// without a visible lower row (dlib's Tom Cruise example), a closed mouth
// (refused, nothing left behind), and the usage errors. The written teeth.glb
// goes through the Khronos glTF validator.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;
using im::test::run_cli;
using im::test::slurp;
using im::test::TempDir;

namespace {

const fs::path kFaces = "/usr/share/doc/libdlib19.1/examples/faces";
const fs::path kTom = kFaces / "Tom_Cruise_avp_2014_4.jpg";
const char* const kFiles[] = {"upper.png", "lower.png", "overlay.png", "teeth.glb", "teeth.json"};

// The synthetic speaker's photo (600x800) with its landmarks, a landmarks
// file made for a 300x400 photo under the same image name, and the
// closed-mouth crop of bald_guys.jpg, written once for the file.
struct Inputs {
  TempDir dir{"teeth-cli"};
  im::synth::TeethPhoto ph = im::synth::make_teeth_photo(11, im::synth::make_speaker(11), 600, 800);
  fs::path image = dir.path() / "teeth.png";
  fs::path lm = dir.path() / "teeth-landmarks.json";
  fs::path lm_small = dir.path() / "teeth-landmarks-300x400.json";
  fs::path closed = dir.path() / "statham.png";
  Inputs() {
    im::write_image_atomic(image, ph.image);
    std::ofstream(lm, std::ios::binary) << im::synth::teeth_landmarks_json(ph, "teeth.png");
    const auto small = im::synth::make_teeth_photo(11, im::synth::make_speaker(11), 300, 400);
    std::ofstream(lm_small, std::ios::binary) << im::synth::teeth_landmarks_json(small, "teeth.png");
    // Jason Statham in dlib's bald_guys.jpg collage: frontal, mouth closed.
    const im::Rgba8Image all = im::read_image(kFaces / "bald_guys.jpg");
    const int X = 295, Y = 670, W = 420, H = 460;
    im::Rgba8Image face(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) std::copy_n(all.at(X + x, Y + y), 4, face.at(x, y));
    im::write_image_atomic(closed, face);
  }
};
Inputs& inputs() {
  static Inputs in;
  return in;
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

// Every entry of a directory, by name.
std::vector<std::string> entries(const fs::path& d) {
  std::vector<std::string> v;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(d, ec)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

bool has_partial(const fs::path& parent) {
  for (const auto& n : entries(parent))
    if (n.find(".partial-") != std::string::npos) return true;
  return false;
}

// The PNG's IHDR colour type (6: RGBA, 4: grey + alpha), -1 when not a PNG.
int png_colour_type(const fs::path& p) {
  const std::string b = slurp(p);
  if (b.size() < 26 || b.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0 || b.compare(12, 4, "IHDR") != 0)
    return -1;
  return (unsigned char)b[25];
}

}  // namespace

TEST(TeethCli, SyntheticPhotoWithLandmarksWritesEverything) {
  const Inputs& in = inputs();
  TempDir t("teeth-cli-run");
  const fs::path out = t.path() / "teeth";
  const auto r = run_cli("teeth --image " + q(in.image) + " --landmarks " + q(in.lm) + " --out " + q(out), t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : kFiles) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  EXPECT_EQ(entries(out).size(), std::size(kFiles));
  EXPECT_FALSE(has_partial(t.path()));
  EXPECT_NE(r.err.find("from the file"), std::string::npos) << r.err;

  const json j = json::parse(slurp(out / "teeth.json"));
  EXPECT_EQ(j["format"], "innermouth-teeth");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["image"], "teeth.png");
  EXPECT_EQ(j["width"], 600);
  EXPECT_EQ(j["height"], 800);
  EXPECT_EQ(j["landmarks"], "file");
  EXPECT_EQ(j["points"].size(), 68u);
  ASSERT_TRUE(j["upper"]["found"].get<bool>());
  ASSERT_TRUE(j["lower"]["found"].get<bool>());
  EXPECT_EQ(j["upper"]["texture"], "upper.png");
  EXPECT_EQ(j["lower"]["texture"], "lower.png");
  const float ux = j["upper"]["tip"][0], uy = j["upper"]["tip"][1];
  const float lx = j["lower"]["tip"][0], ly = j["lower"]["tip"][1];
  std::printf("[ info ] teeth.json upper tip (%.2f, %.2f) truth (%.2f, %.2f); lower tip (%.2f, %.2f) truth (%.2f, %.2f)\n",
              ux, uy, in.ph.upper_tip[0], in.ph.upper_tip[1], lx, ly, in.ph.lower_tip[0], in.ph.lower_tip[1]);
  EXPECT_LT(std::hypot(ux - in.ph.upper_tip[0], uy - in.ph.upper_tip[1]), 2.0f);
  EXPECT_LT(std::hypot(lx - in.ph.lower_tip[0], ly - in.ph.lower_tip[1]), 2.0f);
  EXPECT_EQ(j["upper"]["model"]["layers"].size(), 10u);
  EXPECT_EQ(j["lower"]["model"]["layers"].size(), 10u);
  // The rectangle matches the written texture.
  const im::Rgba8Image up = im::read_image(out / "upper.png");
  const auto& rect = j["upper"]["rect"];
  EXPECT_EQ(up.width, rect[2].get<int>() - rect[0].get<int>());
  EXPECT_EQ(up.height, rect[3].get<int>() - rect[1].get<int>());

  // upper.png carries alpha (tooth pixels opaque, the rest transparent).
  EXPECT_EQ(png_colour_type(out / "upper.png"), 6);
  int opaque = 0, clear = 0;
  for (size_t i = 3; i < up.px.size(); i += 4) opaque += up.px[i] == 255, clear += up.px[i] == 0;
  EXPECT_EQ(opaque, j["upper"]["tooth_pixels"].get<int>());
  EXPECT_GT(clear, 0);
  const im::Rgba8Image ov = im::read_image(out / "overlay.png");
  EXPECT_EQ(ov.width, 600);
  EXPECT_EQ(ov.height, 800);

  // teeth.glb passes the Khronos validator.
  std::string vout;
  EXPECT_TRUE(im::test::khronos_validate(out / "teeth.glb", vout, " 0 errors"));
  std::printf("%s", vout.c_str());
}

TEST(TeethCli, SyntheticPhotoWithoutLandmarksUsesDlib) {
  const Inputs& in = inputs();
  TempDir t("teeth-cli-run");
  const fs::path out = t.path() / "teeth";
  const auto r = run_cli("teeth --image " + q(in.image) + " --out " + q(out), t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("detected (dlib)"), std::string::npos) << r.err;
  const json j = json::parse(slurp(out / "teeth.json"));
  EXPECT_NE(j["landmarks"].get<std::string>().find("dlib"), std::string::npos) << j["landmarks"];
  EXPECT_TRUE(j["upper"]["found"].get<bool>());
  for (const char* f : kFiles) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
}

TEST(TeethCli, RealPhotoWithoutLowerRow) {
  TempDir t("teeth-cli-run");
  const fs::path out = t.path() / "tom";
  const auto r = run_cli("teeth --image " + q(kTom) + " --out " + q(out), t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out / "teeth.json"));
  EXPECT_EQ(j["image"], "Tom_Cruise_avp_2014_4.jpg");
  EXPECT_NE(j["landmarks"].get<std::string>().find("dlib"), std::string::npos);
  EXPECT_TRUE(j["upper"]["found"].get<bool>());
  EXPECT_FALSE(j["lower"]["found"].get<bool>());
  EXPECT_EQ(j["lower"].size(), 1u) << j["lower"];  // only "found"
  EXPECT_TRUE(fs::is_regular_file(out / "upper.png"));
  EXPECT_FALSE(fs::exists(out / "lower.png"));
  EXPECT_TRUE(fs::is_regular_file(out / "overlay.png"));
  EXPECT_TRUE(fs::is_regular_file(out / "teeth.glb"));
  EXPECT_NE(r.err.find("no lower teeth"), std::string::npos) << r.err;
}

TEST(TeethCli, ClosedMouthIsRefusedAndLeavesNothing) {
  const Inputs& in = inputs();
  TempDir t("teeth-cli-run");
  const fs::path parent = t.path() / "outs";
  fs::create_directories(parent);
  const fs::path out = parent / "teeth";
  const auto r = run_cli("teeth --image " + q(in.closed) + " --out " + q(out), t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("statham.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("teeth"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(entries(parent).empty()) << (entries(parent).empty() ? "" : entries(parent)[0]);
  EXPECT_FALSE(has_partial(parent));
}

TEST(TeethCli, UsageErrorsAndForce) {
  const Inputs& in = inputs();
  TempDir t("teeth-cli-run");
  const fs::path out = t.path() / "teeth";

  // No --image: a usage error, nothing written.
  auto r = run_cli("teeth --out " + q(out), t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--image"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  // An existing --out without --force: usage error, the old directory untouched.
  fs::create_directories(out);
  std::ofstream(out / "old.txt") << "keep me";
  r = run_cli("teeth -q --image " + q(in.image) + " --landmarks " + q(in.lm) + " --out " + q(out), t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(entries(out), std::vector<std::string>{"old.txt"});
  EXPECT_EQ(slurp(out / "old.txt"), "keep me");
  EXPECT_FALSE(has_partial(t.path()));

  // With --force: replaced by the new output (the old file gone).
  r = run_cli("teeth -q --force --image " + q(in.image) + " --landmarks " + q(in.lm) + " --out " + q(out), t.path());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // -q
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  for (const char* f : kFiles) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  EXPECT_FALSE(has_partial(t.path()));
  for (const auto& n : entries(t.path())) EXPECT_TRUE(n == "teeth" || n.ends_with(".txt")) << n;

  // A landmarks file made for another image size: bad input naming the field.
  const fs::path out2 = t.path() / "teeth2";
  r = run_cli("teeth --image " + q(in.image) + " --landmarks " + q(in.lm_small) + " --out " + q(out2), t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("teeth-landmarks-300x400.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("width"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("another image size"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out2));
  EXPECT_FALSE(has_partial(t.path()));
}
