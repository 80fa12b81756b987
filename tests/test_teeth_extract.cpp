// Teeth extraction (src/teeth/teeth.h): the synthetic speaker's photo with and
// without its landmark file, a real photo (dlib's example Tom Cruise image),
// photos without visible teeth, and the debug overlay.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <string>

#include "core/error.h"
#include "core/image.h"
#include "formats/teeth.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "teeth/teeth.h"
#include "test_support.h"

namespace fs = std::filesystem;
using im::teeth::TeethExtraction;

namespace {

const fs::path kFaces = "/usr/share/doc/libdlib19.1/examples/faces";
const fs::path kPredictor = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

// The synthetic speaker's photo at 600x800 with its sidecar, written once.
struct SynthFiles {
  im::test::TempDir dir{"teeth-extract"};
  im::synth::TeethPhoto ph = im::synth::make_teeth_photo(11, im::synth::make_speaker(11), 600, 800);
  fs::path image = dir.path() / "teeth.png";
  fs::path lm = dir.path() / "teeth-landmarks.json";
  SynthFiles() {
    im::write_image_atomic(image, ph.image);
    std::ofstream(lm, std::ios::binary) << im::synth::teeth_landmarks_json(ph, "teeth.png");
  }
};
SynthFiles& synth() {
  static SynthFiles f;
  return f;
}

// One extraction per input, shared by the tests (dlib and mean shift are the
// slow parts).
const TeethExtraction& synth_with_landmarks() {
  static const TeethExtraction ex = im::teeth::extract_teeth(im::load_teeth(synth().image, synth().lm));
  return ex;
}
const TeethExtraction& synth_detected() {
  static const TeethExtraction ex = im::teeth::extract_teeth(im::load_teeth(synth().image, {}));
  return ex;
}
const fs::path kTom = kFaces / "Tom_Cruise_avp_2014_4.jpg";
const TeethExtraction& tom() {
  static const TeethExtraction ex = im::teeth::extract_teeth(im::load_teeth(kTom, {}));
  return ex;
}

void expect_teeth_error(const std::function<void()>& f, const std::string& file) {
  im::test::expect_input_error(f, {file, "teeth"});
}

uint8_t alpha_at(const im::teeth::TeethRow& r, float px, float py) {
  const int x = int(std::floor(px)) - r.x0, y = int(std::floor(py)) - r.y0;
  if (x < 0 || y < 0 || x >= r.texture.width || y >= r.texture.height) return 0;
  return r.texture.at(x, y)[3];
}

void expect_row_sane(const im::teeth::TeethRow& r, const TeethExtraction& ex) {
  ASSERT_TRUE(r.found);
  EXPECT_GE(r.x0, 0);
  EXPECT_GE(r.y0, 0);
  EXPECT_LE(r.x1, ex.width);
  EXPECT_LE(r.y1, ex.height);
  EXPECT_LT(r.x0, r.x1);
  EXPECT_LT(r.y0, r.y1);
  EXPECT_EQ(r.texture.width, r.x1 - r.x0);
  EXPECT_EQ(r.texture.height, r.y1 - r.y0);
  int opaque = 0;
  for (size_t i = 3; i < r.texture.px.size(); i += 4) opaque += r.texture.px[i] == 255;
  EXPECT_EQ(opaque, r.tooth_pixels);
}

}  // namespace

TEST(TeethExtractSynthetic, WithLandmarkFile) {
  const auto& ex = synth_with_landmarks();
  const auto& ph = synth().ph;
  EXPECT_FALSE(ex.landmarks_detected);
  EXPECT_EQ(ex.width, 600);
  EXPECT_EQ(ex.height, 800);
  ASSERT_EQ(ex.landmarks.size(), 68u);
  EXPECT_NEAR(ex.eye_distance_px, 210.0f, 20.0f);
  expect_row_sane(ex.upper, ex);
  expect_row_sane(ex.lower, ex);
  std::printf("synthetic (file): upper tip (%.2f, %.2f) truth (%.2f, %.2f); lower tip (%.2f, %.2f) truth (%.2f, %.2f); "
              "split_y %.2f truth %.2f; pixels %d / %d\n",
              ex.upper.tip.x, ex.upper.tip.y, ph.upper_tip[0], ph.upper_tip[1], ex.lower.tip.x, ex.lower.tip.y,
              ph.lower_tip[0], ph.lower_tip[1], ex.split_y, ph.split_y, ex.upper.tooth_pixels, ex.lower.tooth_pixels);
  EXPECT_LT(glm::length(ex.upper.tip - glm::vec2(ph.upper_tip[0], ph.upper_tip[1])), 2.0f);
  EXPECT_LT(glm::length(ex.lower.tip - glm::vec2(ph.lower_tip[0], ph.lower_tip[1])), 2.0f);
  EXPECT_NEAR(ex.split_y, ph.split_y, 3.0f);
  EXPECT_GT(ex.lower.tip.y, ex.upper.tip.y);
  // Known geometry: 8 px above the upper tip at the midline +- 10 px is
  // central incisor; the gap (split line) is not; the upper lip (4 px above
  // point 62) and the lower lip (4 px below 66) are in neither row.
  const glm::vec2 ut(ph.upper_tip[0], ph.upper_tip[1]), lt(ph.lower_tip[0], ph.lower_tip[1]);
  for (float dx : {-10.0f, 10.0f}) {
    EXPECT_EQ(alpha_at(ex.upper, ut.x + dx, ut.y - 8), 255) << dx;
    EXPECT_EQ(alpha_at(ex.lower, lt.x + dx, lt.y + 8), 255) << dx;
    EXPECT_EQ(alpha_at(ex.upper, ut.x + dx, ut.y + 8), 0) << dx;  // the lower row
    EXPECT_EQ(alpha_at(ex.lower, lt.x + dx, lt.y - 8), 0) << dx;  // the upper row
  }
  EXPECT_EQ(alpha_at(ex.upper, ut.x, ph.split_y), 0);
  EXPECT_EQ(alpha_at(ex.lower, lt.x, ph.split_y), 0);
  EXPECT_EQ(alpha_at(ex.upper, ph.points[62][0], ph.points[62][1] - 4), 0);
  EXPECT_EQ(alpha_at(ex.lower, ph.points[66][0], ph.points[66][1] + 4), 0);
  // The split runs through the gap across the mouth, inside the inner lip.
  ASSERT_FALSE(ex.split.empty());
  EXPECT_LE(ex.split_x0, int(ph.points[60][0]));
  EXPECT_GE(ex.split_x0 + int(ex.split.size()), int(ph.points[64][0]));
  EXPECT_NEAR(ex.centre_x, ph.points[62][0], 2.0f);
}

TEST(TeethExtractSynthetic, DetectedLandmarks) {
  const auto& ex = synth_detected();
  const auto& ph = synth().ph;
  EXPECT_TRUE(ex.landmarks_detected);
  ASSERT_EQ(ex.landmarks.size(), 68u);
  expect_row_sane(ex.upper, ex);
  expect_row_sane(ex.lower, ex);
  std::printf("synthetic (dlib): upper tip (%.2f, %.2f) lower tip (%.2f, %.2f) split_y %.2f eye distance %.1f\n",
              ex.upper.tip.x, ex.upper.tip.y, ex.lower.tip.x, ex.lower.tip.y, ex.split_y, ex.eye_distance_px);
  EXPECT_LT(glm::length(ex.upper.tip - glm::vec2(ph.upper_tip[0], ph.upper_tip[1])), 4.0f);
  EXPECT_LT(glm::length(ex.lower.tip - glm::vec2(ph.lower_tip[0], ph.lower_tip[1])), 4.0f);
  EXPECT_NEAR(ex.split_y, ph.split_y, 4.0f);
  EXPECT_NEAR(ex.eye_distance_px, synth_with_landmarks().eye_distance_px, 0.1f * synth_with_landmarks().eye_distance_px);
}

TEST(TeethExtractReal, TomCruise) {
  const auto& ex = tom();
  EXPECT_TRUE(ex.landmarks_detected);
  EXPECT_EQ(ex.width, 565);
  EXPECT_EQ(ex.height, 800);
  std::printf("Tom: eye distance %.1f centre_x %.1f upper tip (%.2f, %.2f) pixels %d, lower found %d pixels %d tip (%.2f, "
              "%.2f) split_y %.2f\n",
              ex.eye_distance_px, ex.centre_x, ex.upper.tip.x, ex.upper.tip.y, ex.upper.tooth_pixels, int(ex.lower.found),
              ex.lower.tooth_pixels, ex.lower.tip.x, ex.lower.tip.y, ex.split_y);
  if (const char* d = std::getenv("IM_TEETH_DEBUG"))
    im::write_image_atomic(fs::path(d) / "overlay.png", im::teeth::draw_overlay(im::read_image(kTom), ex));
  expect_row_sane(ex.upper, ex);
  // Reference measured by hand on the unfiltered photo (oiiotool --cut
  // ... --dumpdata, luma per pixel): the seam between the central incisors
  // is the dark column pair x = 274/275 on rows 585-600 (luma ~200 against
  // ~218), so its centre line is x ~ 275.0; the incisal edge in columns
  // 260-285 falls between row 605 (luma ~195, tooth) and row 606 (~154, the
  // shadow above the lower teeth), so y ~ 606.0.
  EXPECT_NEAR(ex.upper.tip.x, 275.0f, 6.0f);
  EXPECT_NEAR(ex.upper.tip.y, 606.0f, 6.0f);
  // Eye centres seen on the overlay at about (193, 380) and (371, 395): 178 px.
  EXPECT_NEAR(ex.eye_distance_px, 178.0f, 15.0f);
  // The lower incisors show only as a thin sliver in the middle, right under
  // the upper edge (about 3 px high): well below 8% of the upper row's pixels,
  // so the lower row is reported as not found (no error).
  EXPECT_FALSE(ex.lower.found);
  EXPECT_LT(ex.lower.tooth_pixels, ex.upper.tooth_pixels / 12);
  EXPECT_GT(ex.upper.tooth_pixels, 1500);
  // The split runs just below the upper incisors at the centre line.
  EXPECT_GT(ex.split_y, ex.upper.tip.y - 3.0f);
  EXPECT_LT(ex.split_y, ex.upper.tip.y + 6.0f);
}

TEST(TeethExtractNoTeeth, ClosedMouthRealFace) {
  // Jason Statham in dlib's bald_guys.jpg collage: frontal, mouth closed.
  const im::Rgba8Image all = im::read_image(kFaces / "bald_guys.jpg");
  const int X = 295, Y = 670, W = 420, H = 460;
  im::Rgba8Image face(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) std::copy_n(all.at(X + x, Y + y), 4, face.at(x, y));
  im::TeethInput in{face, {}, "statham.png"};
  // dlib finds the face (so the error below is about the teeth).
  EXPECT_EQ(im::teeth::detect_face_landmarks(face, in.image_path, kPredictor).size(), 68u);
  expect_teeth_error([&] { im::teeth::extract_teeth(in); }, "statham.png");
}

TEST(TeethExtractNoTeeth, SyntheticMouthPaintedOver) {
  // The opening filled with the lip colour (sampled on the lower lip).
  const auto& ph = synth().ph;
  im::TeethInput in = im::load_teeth(synth().image, synth().lm);
  const auto& p = ph.points;
  const uint8_t* lip = ph.image.at(int(p[57][0]), int((p[57][1] + p[66][1]) / 2));
  const std::array<uint8_t, 4> col{lip[0], lip[1], lip[2], 255};
  for (int y = int(p[62][1]) - 6; y <= int(p[66][1]) + 6; ++y)
    for (int x = int(p[60][0]) - 6; x <= int(p[64][0]) + 6; ++x) std::copy_n(col.data(), 4, in.image.at(x, y));
  in.image_path = "painted.png";
  expect_teeth_error([&] { im::teeth::extract_teeth(in); }, "painted.png");
}

TEST(TeethExtractOverlay, DrawsMarksOnly) {
  const auto& ex = synth_with_landmarks();
  const auto& photo = synth().ph.image;
  const im::Rgba8Image o = im::teeth::draw_overlay(photo, ex);
  ASSERT_EQ(o.width, photo.width);
  ASSERT_EQ(o.height, photo.height);
  auto differs = [&](glm::vec2 q) {
    const int x = int(q.x), y = int(q.y);
    return !std::equal(o.at(x, y), o.at(x, y) + 3, photo.at(x, y));
  };
  EXPECT_TRUE(differs(ex.upper.tip));
  EXPECT_TRUE(differs(ex.lower.tip));
  EXPECT_TRUE(differs(ex.landmarks[8]));
  EXPECT_FALSE(differs({5, 5}));
  EXPECT_FALSE(differs({590, 790}));
  EXPECT_FALSE(differs({300, 120}));  // forehead
}

TEST(TeethExtractSynthetic, OtherSpeakers) {
  // A few more seeds (landmarks from the photo generator): tips within 2 px.
  for (uint64_t seed : {1u, 2u, 5u}) {
    const auto ph = im::synth::make_teeth_photo(seed, im::synth::make_speaker(seed), 600, 800);
    im::TeethInput in{ph.image, ph.points, "seed" + std::to_string(seed) + ".png"};
    const auto ex = im::teeth::extract_teeth(in);
    ASSERT_TRUE(ex.upper.found && ex.lower.found) << seed;
    EXPECT_LT(glm::length(ex.upper.tip - glm::vec2(ph.upper_tip[0], ph.upper_tip[1])), 2.0f) << seed;
    EXPECT_LT(glm::length(ex.lower.tip - glm::vec2(ph.lower_tip[0], ph.lower_tip[1])), 2.0f) << seed;
    EXPECT_NEAR(ex.split_y, ph.split_y, 3.0f) << seed;
  }
}
