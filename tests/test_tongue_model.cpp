// The tongue model (model/tongue_model.h): the shape from the lower teeth,
// the pose rules (depth from the mean luma, height from the brightest pixel,
// the /re/ curl), the CPU grid against the GPU shader function
// (shaders/tongue_eval.glsl through tongue_eval.comp), the grid mesh, and the
// per-frame image choice from a plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "model/teeth_model.h"
#include "model/tongue_model.h"
#include "phonetics/combinations.h"
#include "phonetics/phonemes.h"
#include "phonetics/planner.h"
#include "synth/speaker.h"
#include "synth/tongue_images.h"
#include "teeth/teeth.h"
#include "test_support.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"
#include "vk/compute.h"
#include "vk/context.h"
#include "vk/recorder.h"
#include "vk/resources.h"

using im::model::TongueParams;
using im::model::TongueShape;

namespace {

const im::TongueDb& db() {
  static const im::TongueDb d = im::synth::make_tongue_db(19, im::synth::make_speaker(19), 0);
  return d;
}

im::teeth::TeethRow row(int x0, int y0, int x1, int y1, glm::vec2 tip) {
  im::teeth::TeethRow r;
  r.found = true;
  r.x0 = x0, r.y0 = y0, r.x1 = x1, r.y1 = y1;
  r.tip = tip;
  r.texture = im::Rgba8Image(x1 - x0, y1 - y0);
  for (size_t i = 0; i < r.texture.px.size(); i += 4) r.texture.px[i] = 230, r.texture.px[i + 3] = 255;
  return r;
}

im::model::TeethModel teeth(bool lower = true) {
  im::teeth::TeethExtraction ex;
  ex.width = 421, ex.height = 333;
  ex.eye_distance_px = 117.3f;
  ex.upper = row(163, 170, 262, 199, {211.4f, 198.6f});
  if (lower) ex.lower = row(170, 201, 255, 223, {212.2f, 201.3f});
  return im::model::build_teeth_model(ex);
}

const TongueShape& shape() {
  static const TongueShape s = im::model::tongue_shape(teeth());
  return s;
}

// Grid vertex coordinates as the header's formula writes them (double).
double grid_x(const TongueParams& p, int i) { return (i + 0.5 - p.width / 2.0) * p.px_scale; }
double grid_y(const TongueParams& p, int j) { return p.y_floor + (p.height - j - 0.5) * p.px_scale; }

// The image with the smallest / largest tongue mean luma.
int extreme_image(bool brightest) {
  int best = 0;
  double v = brightest ? -1 : 1e9;
  for (int i = 0; i < db().image_count(); ++i) {
    const double m = db().image_mean_luma(i);
    if (brightest ? m > v : m < v) v = m, best = i;
  }
  return best;
}

}  // namespace

TEST(TongueModel, ShapeFromLowerLayerTen) {
  const im::model::TeethModel t = teeth();
  const TongueShape& s = shape();
  EXPECT_FLOAT_EQ(s.a_t, 0.9f * t.lower.a[9]);
  EXPECT_FLOAT_EQ(s.b_t, 0.9f * t.lower.b[9]);
  EXPECT_FLOAT_EQ(s.z_posterior, t.lower.centre_z);
  EXPECT_FLOAT_EQ(s.z_anterior, t.lower.centre_z + t.lower.b[9] - im::model::kTipLineMargin);
  EXPECT_FLOAT_EQ(s.y_floor, -im::model::kTongueFloorDrop * s.a_t);
  // Tip line A lies in front of tip line P, both behind the incisors (z = 0).
  EXPECT_LT(s.z_posterior, s.z_anterior);
  EXPECT_LT(s.z_anterior, 0.0f);
  // Similar to layer 10: the same axis ratio.
  EXPECT_NEAR(s.b_t / s.a_t, t.lower.b[9] / t.lower.a[9], 1e-6);
  // No lower row: the upper row's layer 10 stands in.
  const im::model::TeethModel up = teeth(false);
  const TongueShape su = im::model::tongue_shape(up);
  EXPECT_FLOAT_EQ(su.a_t, 0.9f * up.upper.a[9]);
  EXPECT_FLOAT_EQ(su.z_posterior, up.upper.centre_z);
}

TEST(TongueModel, DepthLinearInMeanLumaBetweenTipLines) {
  const im::TongueDb& d = db();
  const double dark = d.darkest_set_mean(), bright = d.brightest_set_mean();
  ASSERT_LT(dark, bright);
  const TongueShape& s = shape();
  const int id = extreme_image(false), ib = extreme_image(true);
  EXPECT_DOUBLE_EQ(d.image_mean_luma(id), dark);
  EXPECT_DOUBLE_EQ(d.image_mean_luma(ib), bright);
  const TongueParams pd = im::model::pose_tongue(s, d.image(id), d.width, d.height, dark, bright);
  const TongueParams pb = im::model::pose_tongue(s, d.image(ib), d.width, d.height, dark, bright);
  EXPECT_FLOAT_EQ(pd.z_tip, s.z_posterior);
  EXPECT_FLOAT_EQ(pb.z_tip, s.z_anterior);
  std::printf("[ info ] %d images, mean luma %.1f .. %.1f -> z_tip %.4f .. %.4f\n", d.image_count(), dark, bright,
              pd.z_tip, pb.z_tip);
  int between = 0;
  for (int i = 0; i < d.image_count(); ++i) {
    const TongueParams p = im::model::pose_tongue(s, d.image(i), d.width, d.height, dark, bright);
    EXPECT_GE(p.z_tip, s.z_posterior - 1e-6f) << i;
    EXPECT_LE(p.z_tip, s.z_anterior + 1e-6f) << i;
    const double t = (d.image_mean_luma(i) - dark) / (bright - dark);
    EXPECT_NEAR(p.z_tip, s.z_posterior + t * (s.z_anterior - s.z_posterior), 1e-6) << i;
    EXPECT_FLOAT_EQ(p.mean_luma, float(d.image_mean_luma(i)));
    between += t > 0.1 && t < 0.9;
  }
  EXPECT_GT(between, 10);
  // Outside the database's range: clamped to the tip lines.
  std::vector<uint8_t> white(size_t(d.width) * d.height * 4, 255), grey(white.size(), 255);
  for (size_t k = 0; k < grey.size(); k += 4) grey[k] = grey[k + 1] = grey[k + 2] = 20;
  EXPECT_FLOAT_EQ(im::model::pose_tongue(s, white.data(), d.width, d.height, dark, bright).z_tip, s.z_anterior);
  EXPECT_FLOAT_EQ(im::model::pose_tongue(s, grey.data(), d.width, d.height, dark, bright).z_tip, s.z_posterior);
}

TEST(TongueModel, TipAtTheBrightestPixelGetsZTip) {
  const im::TongueDb& d = db();
  const TongueShape& s = shape();
  const double dark = d.darkest_set_mean(), bright = d.brightest_set_mean();
  for (int i = 0; i < d.image_count(); i += 7) {
    const im::TongueImageStats st = d.stats(i);
    const TongueParams p = im::model::pose_tongue(s, d.image(i), d.width, d.height, dark, bright);
    EXPECT_NEAR(p.mu, grid_y(p, st.by), 1e-6) << i;
    EXPECT_NEAR(p.x_tip, grid_x(p, st.bx), 1e-6) << i;
    EXPECT_FLOAT_EQ(p.px_scale, 2 * s.a_t / d.width);
    EXPECT_FLOAT_EQ(p.sigma, 0.314f);
    EXPECT_EQ(p.curl, 0);
    const std::vector<glm::vec3> pos = im::model::tongue_positions(p, d.image(i));
    ASSERT_EQ(pos.size(), size_t(d.width) * d.height);
    const glm::vec3 tip = pos[size_t(st.by) * d.width + st.bx];
    EXPECT_EQ(tip.x, p.x_tip);
    EXPECT_EQ(tip.y, p.mu);
    const double disp = p.k_disp * (im::luma601(d.image(i) + 4 * (size_t(st.by) * d.width + st.bx)) - p.mean_luma) / 255;
    EXPECT_NEAR(tip.z - disp, p.z_tip, 1e-6) << i;
    // The tip is the front-most point of the undisplaced surface: every
    // vertex minus its displacement lies behind it.
    double front = -1e9;
    for (size_t k = 0; k < pos.size(); ++k) {
      const double dk = p.k_disp * (im::luma601(d.image(i) + 4 * k) - p.mean_luma) / 255;
      front = std::max(front, pos[k].z - dk);
    }
    EXPECT_LE(front, p.z_tip + 1e-6) << i;
    EXPECT_GE(front, p.z_tip - 1e-6) << i;
  }
  // A crafted image of awkward size: one bright pixel among dim tongue pixels.
  const int W = 61, H = 45;
  std::vector<uint8_t> img(size_t(W) * H * 4, 0);
  for (int j = 10; j < H; ++j)
    for (int x = 5; x < W - 5; ++x) {
      uint8_t* q = &img[(size_t(j) * W + x) * 4];
      q[0] = 120, q[1] = 60, q[2] = 70, q[3] = 255;
    }
  uint8_t* b = &img[(size_t(13) * W + 17) * 4];
  b[0] = b[1] = b[2] = 250;
  // Brighter but transparent: not a tongue pixel.
  uint8_t* t = &img[(size_t(3) * W + 40) * 4];
  t[0] = t[1] = t[2] = 255, t[3] = 100;
  const TongueParams p = im::model::pose_tongue(s, img.data(), W, H, 50, 140);
  EXPECT_EQ(p.width, W);
  EXPECT_EQ(p.height, H);
  EXPECT_NEAR(p.mu, s.y_floor + (H - 13 - 0.5) * (2 * s.a_t / W), 1e-6);
  EXPECT_NEAR(p.x_tip, (17 + 0.5 - W / 2.0) * (2 * s.a_t / W), 1e-6);
}

TEST(TongueModel, CurlPutsTheTipAtTheAlveolarPoint) {
  const im::TongueDb& d = db();
  const TongueShape& s = shape();
  const int i = extreme_image(true);
  const im::TongueImageStats st = d.stats(i);
  const TongueParams flat = im::model::pose_tongue(s, d.image(i), d.width, d.height, d.darkest_set_mean(),
                                                   d.brightest_set_mean());
  // The alveolar point at grid row j0 (so a vertex lies exactly on it).
  const int j0 = 9;
  const glm::vec3 alv(0.0f, flat.y_floor + (float(d.height - j0) - 0.5f) * flat.px_scale, s.z_anterior + 0.05f);
  const TongueParams c = im::model::pose_tongue(s, d.image(i), d.width, d.height, d.darkest_set_mean(),
                                                d.brightest_set_mean(), true, alv);
  EXPECT_EQ(c.curl, 1);
  EXPECT_EQ(c.mu, alv.y);
  EXPECT_EQ(c.z_tip, alv.z);
  EXPECT_EQ(c.x_tip, flat.x_tip);
  EXPECT_FLOAT_EQ(c.k_curl, im::model::kTongueCurl);
  const std::vector<glm::vec3> pc = im::model::tongue_positions(c, d.image(i));
  const size_t k0 = size_t(j0) * d.width + st.bx;
  const double disp = c.k_disp * (im::luma601(d.image(i) + 4 * k0) - c.mean_luma) / 255;
  EXPECT_NEAR(pc[k0].y, alv.y, 1e-7);
  EXPECT_NEAR(pc[k0].z - disp, alv.z, 1e-6);
  // Above the tip the body curls back by k_curl (y - mu)^2 / sigma; below, none.
  TongueParams nc = c;
  nc.curl = 0;
  const std::vector<glm::vec3> pn = im::model::tongue_positions(nc, d.image(i));
  for (int j = 0; j < d.height; j += 5)
    for (int x = 0; x < d.width; x += 7) {
      const size_t k = size_t(j) * d.width + x;
      const double dy = grid_y(c, j) - c.mu;
      const double want = dy > 0 ? c.k_curl * dy * dy / c.sigma : 0.0;
      EXPECT_NEAR(pn[k].z - pc[k].z, want, 1e-5) << j << "," << x;
    }
}

TEST(TongueModel, GridTopologyAndTexelCentreUvs) {
  const int W = 131, H = 77;
  const im::Mesh m = im::model::tongue_grid(W, H);
  ASSERT_EQ(m.positions.size(), size_t(W) * H);
  ASSERT_EQ(m.uvs.size(), size_t(W) * H);
  ASSERT_EQ(m.indices.size(), size_t(W - 1) * (H - 1) * 2 * 3);
  for (int j = 0; j < H; j += 3)
    for (int i = 0; i < W; i += 4) {
      EXPECT_FLOAT_EQ(m.uvs[size_t(j) * W + i].x, (i + 0.5f) / W);
      EXPECT_FLOAT_EQ(m.uvs[size_t(j) * W + i].y, (j + 0.5f) / H);
    }
  // Every quad is covered by its two triangles; they face +Z on the posed grid.
  std::vector<uint8_t> grey(size_t(W) * H * 4, 128);
  TongueParams p = im::model::pose_tongue(shape(), grey.data(), W, H, 50, 140);
  const std::vector<glm::vec3> pos = im::model::tongue_positions(p, grey.data());
  std::vector<int> used(size_t(W) * H, 0);
  double area = 0;
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    const uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
    ASSERT_LT(std::max({a, b, c}), uint32_t(W * H));
    ++used[a], ++used[b], ++used[c];
    const glm::vec3 A = pos[a], B = pos[b], C = pos[c];
    const double cz = double(B.x - A.x) * (C.y - A.y) - double(B.y - A.y) * (C.x - A.x);
    ASSERT_GT(cz, 0.0) << "triangle " << t / 3;
    area += cz / 2;
  }
  const double s = p.px_scale;
  EXPECT_NEAR(area, (W - 1) * s * (H - 1) * s, 1e-6 * area);
  EXPECT_EQ(used[0], 2);                        // corner: two triangles of one quad
  EXPECT_EQ(used[size_t(W) + 1], 6);            // interior vertex
  EXPECT_EQ(used[size_t(W) * H - 1], 2);
  EXPECT_TRUE(im::model::tongue_grid(0, 5).indices.empty());
}

TEST(TongueModel, FrameImageAndCurlFromThePlan) {
  const im::TongueDb& d = db();
  std::vector<im::phon::ParsedSyllable> syl;
  const std::vector<std::pair<std::string, int>> script = {{"a", 0},   {"re", 6},  {"ku", 15}, {"ra", 21}, {"bu", 29},
                                                           {"te", 35}, {"re", 43}, {"i", 52},  {"_", 58}, {"ri", 63}};
  for (const auto& [t, f] : script) syl.push_back(im::phon::make_syllable(t, f));
  const int frames = 71;
  const im::phon::Plan plan = im::phon::plan_tongue(syl, frames, im::shapes_from_db(d));
  int none = 0, curled = 0, peak_plain = 0;
  for (int f = 0; f < frames; ++f) {
    const im::phon::PlanFrame& pf = plan.frames[size_t(f)];
    const im::TongueFrame tf = im::tongue_frame(plan, d, f);
    if (pf.combination < 0) {
      EXPECT_EQ(tf.image, -1) << f;
      EXPECT_FALSE(tf.curl) << f;
      ++none;
      continue;
    }
    const im::phon::PlanCombination& c = plan.combinations[size_t(pf.combination)];
    const im::TongueDb::Set* set = d.find(c.index);
    ASSERT_NE(set, nullptr);
    EXPECT_EQ(tf.image, set->first_image + pf.image) << f;
    ASSERT_GE(tf.image, 0);
    ASSERT_LT(tf.image, d.image_count());
    // Curl: exactly the peak frames of an A(re) / B(ra) unit's visible frames.
    bool want = false;
    if (pf.part == im::phon::FramePart::kPeak)
      for (const im::phon::PlanUnit& u : plan.units)
        if ((u.pattern == im::phon::Pattern::kAre || u.pattern == im::phon::Pattern::kBra) && f >= u.visible_first &&
            f < u.visible_end)
          want = true;
    EXPECT_EQ(tf.curl, want) << "frame " << f << " in " << c.name;
    if (tf.curl) {
      ++curled;
      EXPECT_EQ(pf.part, im::phon::FramePart::kPeak);
      EXPECT_TRUE(c.name.find("A(re)") != std::string::npos || c.name.find("B(ra)") != std::string::npos) << c.name;
    } else if (pf.part == im::phon::FramePart::kPeak) {
      ++peak_plain;
    }
  }
  std::printf("[ info ] %zu combinations, frames: %d without tongue, %d curled, %d other peak\n",
              plan.combinations.size(), none, curled, peak_plain);
  EXPECT_GT(none, 0);
  EXPECT_GT(curled, 0);
  EXPECT_GT(peak_plain, 0);  // A(te)'s peak frames do not curl
  // Out of range: no tongue.
  EXPECT_EQ(im::tongue_frame(plan, d, -1).image, -1);
  EXPECT_EQ(im::tongue_frame(plan, d, frames).image, -1);
  // A database without the plan's set is an error, not a silent -1.
  im::TongueDb partial;
  partial.width = d.width, partial.height = d.height;
  int f_any = -1;
  for (int f = 0; f < frames && f_any < 0; ++f)
    if (plan.frames[size_t(f)].combination >= 0) f_any = f;
  ASSERT_GE(f_any, 0);
  EXPECT_THROW(im::tongue_frame(plan, partial, f_any), im::InputError);
}

// --- GPU: tongue_eval.glsl against tongue_positions -------------------------------

class TongueModelVk : public im::test::VkTest {
 protected:
  std::vector<glm::vec3> gpu(const TongueParams& p, const uint8_t* rgba) {
    im::vk::Context& c = im::test::ctx();
    const size_t n = size_t(p.width) * p.height;
    im::vk::Kernel k(c, "tongue_eval.comp",
                     {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                      VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
                     0);
    im::vk::Buffer bp(c, sizeof(TongueParams), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    im::vk::Buffer bi(c, n * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    im::vk::Buffer bo(c, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    std::vector<float> out(n * 4, -7.0f);
    im::vk::Recorder rec(c);
    rec.upload(bp, &p, sizeof p);
    rec.upload(bi, rgba, n * 4);
    rec.dispatch(k, {im::vk::Binding::buffer_of(bp), im::vk::Binding::buffer_of(bi), im::vk::Binding::buffer_of(bo)},
                 nullptr, 0, uint32_t((p.width + 15) / 16), uint32_t((p.height + 7) / 8));
    rec.download(bo, out.data(), n * 16);
    rec.submit();
    std::vector<glm::vec3> v(n);
    for (size_t i = 0; i < n; ++i) {
      v[i] = {out[4 * i], out[4 * i + 1], out[4 * i + 2]};
      EXPECT_EQ(out[4 * i + 3], 1.0f);
    }
    return v;
  }
  static double max_diff(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    double m = 0;
    for (size_t i = 0; i < a.size(); ++i)
      for (int c = 0; c < 3; ++c) m = std::max(m, double(std::abs(a[i][c] - b[i][c])));
    return m;
  }
};

TEST_F(TongueModelVk, ShaderMatchesCpuOnADatabaseImage) {
  const im::TongueDb& d = db();
  const TongueShape& s = shape();
  for (bool curl : {false, true}) {
    const int i = curl ? extreme_image(true) : d.image_count() / 3;
    const TongueParams p = im::model::pose_tongue(s, d.image(i), d.width, d.height, d.darkest_set_mean(),
                                                  d.brightest_set_mean(), curl, glm::vec3(0.0f, 0.21f, -0.06f));
    const std::vector<glm::vec3> cpu = im::model::tongue_positions(p, d.image(i));
    const std::vector<glm::vec3> g = gpu(p, d.image(i));
    const double diff = max_diff(cpu, g);
    float zmin = 1e9f, zmax = -1e9f;
    for (const glm::vec3& v : cpu) zmin = std::min(zmin, v.z), zmax = std::max(zmax, v.z);
    std::printf("[ info ] image %d (%dx%d, curl %d): max |GPU - CPU| %.2e eye units, z %.3f .. %.3f\n", i, d.width,
                d.height, int(curl), diff, zmin, zmax);
    EXPECT_LT(diff, 1e-4);
    EXPECT_GT(zmax - zmin, 0.05f);  // a real surface, not a constant
  }
}

TEST_F(TongueModelVk, ShaderMatchesCpuOnRandomAwkwardImage) {
  const int W = 131, H = 77;
  const std::vector<uint8_t> rgba = im::test::random_rgba(size_t(W) * H, 4242);
  TongueParams p{};
  p.a_t = 0.331f, p.b_t = 0.587f, p.z_tip = -0.071f, p.mu = 0.137f;
  p.x_tip = -0.043f, p.sigma = im::model::kTongueSigma, p.k_disp = im::model::kTongueDisplacement;
  p.mean_luma = 97.25f, p.y_floor = -0.0364f, p.px_scale = 2 * p.a_t / W, p.k_curl = im::model::kTongueCurl;
  p.curl = 1, p.width = W, p.height = H;
  const std::vector<glm::vec3> cpu = im::model::tongue_positions(p, rgba.data());
  const std::vector<glm::vec3> g = gpu(p, rgba.data());
  const double diff = max_diff(cpu, g);
  std::printf("[ info ] random %dx%d, curl: max |GPU - CPU| %.2e eye units\n", W, H, diff);
  EXPECT_LT(diff, 1e-4);
  // The luma really enters: neighbouring texels of different colour differ in z
  // by the displacement, on both sides.
  const size_t k = size_t(40) * W + 60;
  const double dl = im::luma601(&rgba[4 * k]) - im::luma601(&rgba[4 * (k + 1)]);
  if (std::abs(dl) > 30) {
    EXPECT_GT(std::abs(g[k].z - g[k + 1].z), 0.004);
  }
}
