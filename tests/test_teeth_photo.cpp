// Tests of the synthetic teeth photo and wall texture (src/synth/teeth_photo.h,
// src/synth/wall.h) and of their loaders (src/formats/teeth.h). Every bad
// input must give a one-line InputError naming the file (and the field).
#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "core/problems.h"
#include "formats/teeth.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "synth/wall.h"

namespace fs = std::filesystem;
using nlohmann::json;
using im::synth::TeethPhoto;

namespace {

using TeethTempDir = im::test::TempDir;

// The full-size photo of seed 1, made once for the whole file.
const TeethPhoto& photo() {
  static const TeethPhoto p = im::synth::make_teeth_photo(1, im::synth::make_speaker(1));
  return p;
}

float lum(const im::Rgba8Image& img, int x, int y) {
  const uint8_t* p = img.at(x, y);
  return 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
}
bool tooth_coloured(const im::Rgba8Image& img, int x, int y) {
  const uint8_t* p = img.at(x, y);
  return lum(img, x, y) > 140.0f && int(p[0]) - int(p[1]) < 35 && p[2] > 110;
}
std::array<float, 2> mean_point(const TeethPhoto& ph, int from, int to) {
  std::array<float, 2> m{0, 0};
  for (int i = from; i < to; ++i) {
    m[0] += ph.points[size_t(i)][0] / float(to - from);
    m[1] += ph.points[size_t(i)][1] / float(to - from);
  }
  return m;
}

// Local luminance minima along a row that are at least `depth` below the
// brightest pixel within `reach` px on both sides: the gaps between teeth.
int count_dips(const im::Rgba8Image& img, int y, int x0, int x1, float depth, int reach) {
  std::vector<float> l;
  for (int x = x0; x <= x1; ++x) l.push_back(lum(img, x, y));
  int dips = 0, last = -100;
  for (int i = 1; i + 1 < int(l.size()); ++i) {
    if (l[size_t(i)] > l[size_t(i - 1)] || l[size_t(i)] > l[size_t(i + 1)]) continue;
    float left = 0, right = 0;
    for (int k = std::max(0, i - reach); k < i; ++k) left = std::max(left, l[size_t(k)]);
    for (int k = i + 1; k <= std::min(int(l.size()) - 1, i + reach); ++k) right = std::max(right, l[size_t(k)]);
    if (left - l[size_t(i)] >= depth && right - l[size_t(i)] >= depth && i - last > 3) {
      ++dips;
      last = i;
    }
  }
  return dips;
}

}  // namespace

// ---- the photo ----------------------------------------------------------------

TEST(TeethPhoto, DeterministicInTheSeed) {
  // Small sizes keep this quick; the code path is the same at every size.
  const auto a = im::synth::make_teeth_photo(1, im::synth::make_speaker(1), 150, 200);
  const auto again = im::synth::make_teeth_photo(1, im::synth::make_speaker(1), 150, 200);
  EXPECT_EQ(again.image.px, a.image.px);
  EXPECT_EQ(again.points, a.points);
  EXPECT_EQ(again.upper_tip, a.upper_tip);
  EXPECT_EQ(again.lower_tip, a.lower_tip);
  const auto b = im::synth::make_teeth_photo(2, im::synth::make_speaker(2), 150, 200);
  EXPECT_NE(a.image.px, b.image.px);
  EXPECT_NE(a.points, b.points);
}

TEST(TeethPhoto, SizeAndOpaque) {
  const auto& ph = photo();
  ASSERT_EQ(ph.image.width, 600);
  ASSERT_EQ(ph.image.height, 800);
  for (size_t i = 3; i < ph.image.px.size(); i += 4) ASSERT_EQ(ph.image.px[i], 255);
  EXPECT_THROW(im::synth::make_teeth_photo(1, im::synth::make_speaker(1), 100, 100), std::invalid_argument);
}

TEST(TeethPhoto, LandmarksInsideAndConsistent) {
  for (const TeethPhoto* ph : {&photo()}) {
    ASSERT_EQ(ph->points.size(), 68u);
    for (const auto& p : ph->points) {
      EXPECT_GE(p[0], 0.0f); EXPECT_LE(p[0], float(ph->image.width));
      EXPECT_GE(p[1], 0.0f); EXPECT_LE(p[1], float(ph->image.height));
    }
    const auto& P = ph->points;
    const auto le = mean_point(*ph, 36, 42), re = mean_point(*ph, 42, 48), mouth = mean_point(*ph, 48, 68);
    EXPECT_LT(le[0], re[0]);
    EXPECT_GT(re[0] - le[0], 150.0f);  // eye distance at 600x800
    EXPECT_LT(le[1], P[30][1]);        // eyes above the nose tip
    EXPECT_LT(re[1], P[30][1]);
    EXPECT_LT(P[30][1], P[33][1]);     // tip above the nostril base
    EXPECT_LT(P[33][1], P[51][1]);     // nose above the mouth
    EXPECT_LT(P[30][1], mouth[1]);
    EXPECT_LT(mouth[1], P[8][1]);      // mouth above the chin
    for (int i = 0; i < 17; ++i) EXPECT_LE(P[size_t(i)][1], P[8][1]);
    for (int i = 27; i < 30; ++i) EXPECT_LT(P[size_t(i)][1], P[size_t(i + 1)][1]);
    for (int i = 17; i < 22; ++i) EXPECT_LT(P[size_t(i)][1], le[1]);  // brows above the eyes
    for (int i = 22; i < 27; ++i) EXPECT_LT(P[size_t(i)][1], re[1]);
    // Eye corners: 36 left of 39, 42 left of 45; lids above / below.
    EXPECT_LT(P[36][0], P[39][0]);
    EXPECT_LT(P[42][0], P[45][0]);
    EXPECT_LT(P[37][1], P[41][1]);
    EXPECT_LT(P[44][1], P[46][1]);
    // Inner lip inside the outer lip.
    std::vector<cv::Point2f> outer;
    for (int i = 48; i < 60; ++i) outer.push_back({P[size_t(i)][0], P[size_t(i)][1]});
    for (int i = 60; i < 68; ++i)
      EXPECT_GE(cv::pointPolygonTest(outer, cv::Point2f(P[size_t(i)][0], P[size_t(i)][1]), true), -0.5) << i;
    EXPECT_GT(P[62][1], P[51][1]);
    EXPECT_LT(P[66][1], P[57][1]);
    EXPECT_GT(P[66][1] - P[62][1], 50.0f);  // lips parted wide
    EXPECT_GT(P[54][0] - P[48][0], 200.0f);  // mouth ~ 200-260 px
    EXPECT_LT(P[54][0] - P[48][0], 260.0f);
    // The ground truth lies in the opening, in order.
    EXPECT_GT(ph->upper_tip[1], P[62][1]);
    EXPECT_LT(ph->upper_tip[1], ph->split_y);
    EXPECT_LT(ph->split_y, ph->lower_tip[1]);
    EXPECT_LT(ph->lower_tip[1], P[66][1]);
    EXPECT_NEAR(ph->upper_tip[0], P[62][0], 4.0f);
  }
}

TEST(TeethPhoto, TipsAreTeethAndTheGapIsDark) {
  const auto& ph = photo();
  const auto& img = ph.image;
  const int ux = int(ph.upper_tip[0]), uy = int(ph.upper_tip[1]);
  const int lx = int(ph.lower_tip[0]), ly = int(ph.lower_tip[1]);
  // Just inside the incisal edges, left and right of the midline contact.
  for (int dx : {-7, 7}) {
    EXPECT_TRUE(tooth_coloured(img, ux + dx, uy - 3)) << dx;
    EXPECT_TRUE(tooth_coloured(img, lx + dx, ly + 3)) << dx;
  }
  const float gap = ph.lower_tip[1] - ph.upper_tip[1];
  EXPECT_GE(gap, 4.0f);
  EXPECT_LE(gap, 10.0f);
  for (int dx : {-10, 0, 10}) EXPECT_LT(lum(img, ux + dx, int(ph.split_y)), 70.0f) << dx;
  // Teeth are distinct from the gums and lips: the lip at 51..62, gum just under the lip.
  const auto& P = ph.points;
  const uint8_t* lip = img.at(int(P[51][0]), int(0.5f * (P[51][1] + P[62][1])));
  EXPECT_GT(int(lip[0]) - int(lip[1]), 40);
}

TEST(TeethPhoto, RowsHaveSeveralDistinctTeeth) {
  const auto& ph = photo();
  const auto& P = ph.points;
  const int x0 = int(P[60][0]) + 2, x1 = int(P[64][0]) - 2;
  EXPECT_GE(count_dips(ph.image, int(ph.upper_tip[1]) - 8, x0, x1, 15.0f, 8), 8);
  EXPECT_GE(count_dips(ph.image, int(ph.lower_tip[1]) + 8, x0, x1, 15.0f, 8), 8);
}

TEST(TeethPhoto, MeanShiftSeparatesTheRows) {
  const auto& ph = photo();
  const auto& P = ph.points;
  const int x0 = int(P[60][0]), x1 = int(P[64][0]), y0 = int(P[62][1]), y1 = int(P[66][1]);
  cv::Mat rgba(ph.image.height, ph.image.width, CV_8UC4, const_cast<uint8_t*>(ph.image.px.data()));
  cv::Mat bgr, ms;
  cv::cvtColor(rgba(cv::Rect(x0, y0, x1 - x0, y1 - y0)), bgr, cv::COLOR_RGBA2BGR);
  cv::pyrMeanShiftFiltering(bgr, ms, 8, 24, 1);
  auto msl = [&](int x, int y) {
    const cv::Vec3b p = ms.at<cv::Vec3b>(y - y0, x - x0);
    return 0.114f * p[0] + 0.587f * p[1] + 0.299f * p[2];
  };
  // Brightest filtered pixel of a row within +-5 px of x (steps over the
  // dark lines between teeth).
  auto bright = [&](int x, int y) {
    float m = 0;
    for (int k = -5; k <= 5; ++k) m = std::max(m, msl(x + k, y));
    return m;
  };
  const int mx = int(ph.upper_tip[0]);
  for (int dx = -30; dx <= 30; dx += 10) {
    EXPECT_LT(bright(mx + dx, int(ph.split_y)), 80.0f) << dx;  // the gap survives the filtering
    EXPECT_GT(bright(mx + dx, int(ph.upper_tip[1]) - 6), 150.0f) << dx;
    EXPECT_GT(bright(mx + dx, int(ph.lower_tip[1]) + 6), 130.0f) << dx;
  }
}

TEST(TeethPhoto, OtherSizesScale) {
  const auto ph = im::synth::make_teeth_photo(5, im::synth::make_speaker(5), 300, 300);
  ASSERT_EQ(ph.points.size(), 68u);
  for (const auto& p : ph.points) {
    EXPECT_GE(p[0], 0.0f); EXPECT_LE(p[0], 300.0f);
    EXPECT_GE(p[1], 0.0f); EXPECT_LE(p[1], 300.0f);
  }
  EXPECT_LT(lum(ph.image, int(ph.upper_tip[0]), int(ph.split_y)), 80.0f);
}

TEST(TeethPhoto, SidecarJson) {
  const auto& ph = photo();
  const json j = json::parse(im::synth::teeth_landmarks_json(ph, "teeth.png"));
  EXPECT_EQ(j["format"], "innermouth-teeth-landmarks");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["image"], "teeth.png");
  EXPECT_EQ(j["width"], 600);
  EXPECT_EQ(j["height"], 800);
  EXPECT_EQ(j["scheme"], "ibug68");
  ASSERT_EQ(j["points"].size(), 68u);
  EXPECT_FLOAT_EQ(j["points"][30][1].get<float>(), ph.points[30][1]);
  EXPECT_FLOAT_EQ(j["upper_incisor_tip"][1].get<float>(), ph.upper_tip[1]);
}

// ---- the wall -------------------------------------------------------------------

TEST(WallTexture, DeterministicNotFlatAndTileable) {
  const auto sp = im::synth::make_speaker(1);
  const auto a = im::synth::make_wall(1, sp, 256), b = im::synth::make_wall(1, sp, 256);
  EXPECT_EQ(a.px, b.px);
  EXPECT_NE(a.px, im::synth::make_wall(2, sp, 256).px);
  ASSERT_EQ(a.width, 256);
  double sum = 0, sum2 = 0, r = 0, g = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const float l = lum(a, x, y);
      sum += l; sum2 += double(l) * l;
      r += a.at(x, y)[0]; g += a.at(x, y)[1];
      ASSERT_EQ(a.at(x, y)[3], 255);
    }
  const double n = double(a.width) * a.height, mean = sum / n;
  EXPECT_GT(std::sqrt(sum2 / n - mean * mean), 4.0);  // not flat
  EXPECT_GT(r / n, g / n + 30.0);                     // pink-red
  // Seamless: the wrap-around step is like any other step between neighbours.
  auto col_step = [&](int x0, int x1) {
    double d = 0;
    for (int y = 0; y < a.height; ++y) d += std::fabs(lum(a, x0, y) - lum(a, x1, y));
    return d / a.height;
  };
  double inner = 0;
  for (int x = 0; x + 1 < a.width; ++x) inner += col_step(x, x + 1) / (a.width - 1);
  EXPECT_LT(col_step(a.width - 1, 0), 2.0 * inner + 1.0);
  EXPECT_THROW(im::synth::make_wall(1, sp, 8), std::invalid_argument);
}

// ---- loaders ---------------------------------------------------------------------

namespace {

// A small photo, its PNG and sidecar in one temp dir for all loader tests.
struct TeethFiles {
  TeethTempDir dir;
  TeethPhoto ph = im::synth::make_teeth_photo(3, im::synth::make_speaker(3), 150, 200);
  fs::path image = dir.path() / "teeth.png";
  fs::path lm = dir.path() / "teeth.json";
  json sidecar;
  TeethFiles() {
    im::write_image_atomic(image, ph.image);
    sidecar = json::parse(im::synth::teeth_landmarks_json(ph, "teeth.png"));
    write(lm, sidecar.dump());
  }
  static void write(const fs::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
  }
};
TeethFiles& files() {
  static TeethFiles f;
  return f;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Runs `f`, expecting an InputError with every part in its one-line message.
using im::test::expect_input_error;

// Writes the sidecar modified by `edit` to its own file and expects the
// loader to refuse it with a message naming that file and `parts`.
void expect_sidecar_error(const std::string& name, const std::function<void(json&)>& edit,
                          std::initializer_list<std::string> parts) {
  json j = files().sidecar;
  edit(j);
  const fs::path p = files().dir.path() / (name + ".json");
  TeethFiles::write(p, j.dump());
  std::vector<std::string> all{p.string()};
  all.insert(all.end(), parts.begin(), parts.end());
  try {
    im::load_teeth(files().image, p);
    ADD_FAILURE() << name << ": no InputError";
  } catch (const im::InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    for (const auto& s : all) EXPECT_NE(m.find(s), std::string::npos) << name << ": missing \"" << s << "\" in: " << m;
  }
}

// A PNG whose header declares w x h pixels (valid CRCs, a token IDAT).
using im::test::png_declaring;

}  // namespace

TEST(TeethLoader, LoadsPhotoAndSidecar) {
  const auto in = im::load_teeth(files().image, files().lm);
  EXPECT_EQ(in.image.px, files().ph.image.px);
  ASSERT_EQ(in.points.size(), 68u);
  for (size_t i = 0; i < 68; ++i) {
    EXPECT_NEAR(in.points[i][0], files().ph.points[i][0], 1e-3);
    EXPECT_NEAR(in.points[i][1], files().ph.points[i][1], 1e-3);
  }
  EXPECT_EQ(in.image_path, files().image);
}

TEST(TeethLoader, NoLandmarksFileLeavesPointsEmpty) {
  const auto in = im::load_teeth(files().image, {});
  EXPECT_EQ(in.image.width, 150);
  EXPECT_TRUE(in.points.empty());
}

TEST(TeethLoader, MissingImage) {
  const fs::path p = files().dir.path() / "nope.png";
  expect_input_error([&] { im::load_teeth(p, files().lm); }, {p.string(), "no such file"});
}

TEST(TeethLoader, CorruptImage) {
  const fs::path p = files().dir.path() / "corrupt.png";
  TeethFiles::write(p, "this is not a PNG at all, just text pretending");
  expect_input_error([&] { im::load_teeth(p, {}); }, {p.string(), "cannot decode"});
}

TEST(TeethLoader, TruncatedImage) {
  const std::string png = slurp(files().image);
  const fs::path p = files().dir.path() / "truncated.png";
  TeethFiles::write(p, png.substr(0, png.size() / 2));
  expect_input_error([&] { im::load_teeth(p, {}); }, {p.string()});
}

TEST(TeethLoader, ImageBombRefusedFromTheHeader) {
  const fs::path p = files().dir.path() / "bomb.png";
  TeethFiles::write(p, png_declaring(100000, 100000));
  expect_input_error([&] { im::load_teeth(p, {}); }, {p.string(), "size", "100000x100000"});
}

TEST(TeethLoader, ImageTooSmall) {
  const fs::path p = files().dir.path() / "tiny.png";
  im::write_image_atomic(p, im::Rgba8Image(16, 16));
  expect_input_error([&] { im::load_teeth(p, {}); }, {p.string(), "size", "at least 32x32"});
}

TEST(TeethLoader, MissingLandmarksFile) {
  const fs::path p = files().dir.path() / "absent.json";
  expect_input_error([&] { im::load_teeth(files().image, p); }, {p.string(), "no such file"});
}

TEST(TeethLoader, BadJsonGivesTheParserPosition) {
  const fs::path p = files().dir.path() / "syntax.json";
  TeethFiles::write(p, "{\"format\": \"innermouth-teeth-landmarks\",, }");
  expect_input_error([&] { im::load_teeth(files().image, p); }, {p.string(), "invalid JSON at byte ", "column"});
}

TEST(TeethLoader, TopLevelNotAnObject) {
  const fs::path p = files().dir.path() / "array.json";
  TeethFiles::write(p, "[1, 2]");
  expect_input_error([&] { im::load_teeth(files().image, p); }, {p.string(), "JSON object"});
}

TEST(TeethLoader, WrongFormat) {
  expect_sidecar_error("format", [](json& j) { j["format"] = "innermouth-mouth-db"; }, {"format", "innermouth-teeth-landmarks"});
  expect_sidecar_error("noformat", [](json& j) { j.erase("format"); }, {"format", "missing"});
}

TEST(TeethLoader, WrongVersion) {
  expect_sidecar_error("version", [](json& j) { j["version"] = 2; }, {"version", "expected 1"});
  expect_sidecar_error("version_str", [](json& j) { j["version"] = "1"; }, {"version", "expected 1"});
}

TEST(TeethLoader, WrongScheme) {
  expect_sidecar_error("scheme", [](json& j) { j["scheme"] = "dlib5"; }, {"scheme", "ibug68", "dlib5"});
  expect_sidecar_error("noscheme", [](json& j) { j.erase("scheme"); }, {"scheme", "missing"});
}

TEST(TeethLoader, PointsNot68) {
  expect_sidecar_error("count", [](json& j) { j["points"].erase(j["points"].size() - 1); }, {"points", "68", "got 67"});
  expect_sidecar_error("nopoints", [](json& j) { j.erase("points"); }, {"points", "missing"});
  expect_sidecar_error("pointsobj", [](json& j) { j["points"] = json::object(); }, {"points", "array"});
}

TEST(TeethLoader, PointNotAPairOfNumbers) {
  expect_sidecar_error("single", [](json& j) { j["points"][5] = json::array({1.0}); }, {"points[5]", "[x, y] pair"});
  expect_sidecar_error("string", [](json& j) { j["points"][7][1] = "12"; }, {"points[7]", "[x, y] pair"});
  expect_sidecar_error("triple", [](json& j) { j["points"][9].push_back(3); }, {"points[9]", "[x, y] pair"});
}

TEST(TeethLoader, NonFiniteNumber) {
  // JSON has no NaN/Infinity; an overflowing literal is the way one sneaks in.
  std::string text = files().sidecar.dump();
  const std::string key = "\"points\":[[";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const size_t end = text.find(',', at + key.size());
  text.replace(at + key.size(), end - at - key.size(), "1e999");
  const fs::path p = files().dir.path() / "inf.json";
  TeethFiles::write(p, text);
  expect_input_error([&] { im::load_teeth(files().image, p); }, {p.string()});
}

TEST(TeethLoader, PointOutsideTheImage) {
  expect_sidecar_error("outside", [](json& j) { j["points"][12] = json::array({151.0, 40.0}); },
                       {"points[12]", "outside the 150x200 image"});
  expect_sidecar_error("negative", [](json& j) { j["points"][3] = json::array({10.0, -0.5}); }, {"points[3]", "outside"});
}

TEST(TeethLoader, SizeMismatch) {
  expect_sidecar_error("width", [](json& j) { j["width"] = 600; }, {"width", "expected 150", "got 600"});
  expect_sidecar_error("height", [](json& j) { j["height"] = 800; }, {"height", "expected 200", "got 800"});
  expect_sidecar_error("nowidth", [](json& j) { j.erase("width"); }, {"width", "missing"});
  expect_sidecar_error("badheight", [](json& j) { j["height"] = -3; }, {"height", "positive integer"});
}

TEST(TeethLoader, ImageKeyNamingAnotherFile) {
  expect_sidecar_error("otherimage", [](json& j) { j["image"] = "someone_else.png"; },
                       {"image", "someone_else.png", "teeth.png"});
  expect_sidecar_error("imagenum", [](json& j) { j["image"] = 3; }, {"image", "string"});
  // The same file name in another directory is fine, and so is no key at all.
  json j = files().sidecar;
  j["image"] = "photos/2015/teeth.png";
  const fs::path p = files().dir.path() / "samename.json";
  TeethFiles::write(p, j.dump());
  EXPECT_EQ(im::load_teeth(files().image, p).points.size(), 68u);
  j.erase("image");
  TeethFiles::write(p, j.dump());
  EXPECT_EQ(im::load_teeth(files().image, p).points.size(), 68u);
}

TEST(TeethLoader, EyesInTheWrongOrder) {
  expect_sidecar_error("mirrored", [](json& j) {
    for (int i = 36; i < 42; ++i) std::swap(j["points"][size_t(i)], j["points"][size_t(i + 6)]);
  }, {"points[36..47]", "iBUG order"});
}

TEST(TeethLoader, CheckCollectsEveryProblem) {
  json j = files().sidecar;
  j["version"] = 3;
  j["scheme"] = "other";
  j["width"] = 10;
  j["points"][0] = json::array({-1.0, 0.0});
  j["points"][1] = "x";
  const fs::path p = files().dir.path() / "many.json";
  TeethFiles::write(p, j.dump());
  im::Problems pr(im::Problems::Mode::kCollectAll);
  EXPECT_FALSE(im::check_teeth(files().image, p, pr));
  const auto lines = pr.lines();
  EXPECT_EQ(lines.size(), 5u);
  for (const auto& l : lines) EXPECT_EQ(l.rfind(p.string(), 0), 0u) << l;
  im::Problems ok(im::Problems::Mode::kCollectAll);
  EXPECT_TRUE(im::check_teeth(files().image, files().lm, ok));
  EXPECT_TRUE(ok.empty());
  // A missing image and a bad sidecar: both reported.
  im::Problems two(im::Problems::Mode::kCollectAll);
  EXPECT_FALSE(im::check_teeth(files().dir.path() / "gone.png", p, two));
  EXPECT_GE(two.size(), 4u);
}

TEST(WallLoader, LoadsAndIgnoresAlpha) {
  im::Rgba8Image w = im::synth::make_wall(4, im::synth::make_speaker(4), 32);
  for (size_t i = 3; i < w.px.size(); i += 4) w.px[i] = 100;
  const fs::path p = files().dir.path() / "wall.png";
  im::write_image_atomic(p, w);
  const auto got = im::load_wall(p);
  ASSERT_EQ(got.width, 32);
  for (size_t i = 0; i < got.px.size(); ++i) EXPECT_EQ(got.px[i], i % 4 == 3 ? 255 : w.px[i]) << i;
}

TEST(WallLoader, BadInputs) {
  const fs::path small = files().dir.path() / "wall_small.png";
  im::write_image_atomic(small, im::Rgba8Image(15, 40));
  expect_input_error([&] { im::load_wall(small); }, {small.string(), "size", "at least 16x16", "15x40"});
  const fs::path missing = files().dir.path() / "wall_missing.png";
  expect_input_error([&] { im::load_wall(missing); }, {missing.string(), "no such file"});
  const fs::path corrupt = files().dir.path() / "wall_corrupt.jpg";
  TeethFiles::write(corrupt, "\xff\xd8\xff garbage");
  expect_input_error([&] { im::load_wall(corrupt); }, {corrupt.string()});
  const fs::path bomb = files().dir.path() / "wall_bomb.png";
  TeethFiles::write(bomb, png_declaring(100000, 100000));
  expect_input_error([&] { im::load_wall(bomb); }, {bomb.string(), "size"});
  im::Problems pr(im::Problems::Mode::kCollectAll);
  EXPECT_FALSE(im::check_wall(small, pr));
  EXPECT_EQ(pr.size(), 1u);
}
