// The mouth crop and paste (composite/mouth_warp.h): properties of the CPU
// references, and the Vulkan kernels (composite/mouth_warp_vk.h) against
// them, byte for byte, on awkward sizes and alignments (scale below and
// above 1, roll 0 and +-0.3 rad, the mouth near or beyond the frame's edge).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "composite/mouth_align.h"
#include "composite/mouth_warp.h"
#include "composite/mouth_warp_vk.h"
#include "test_support.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace {

using im::Rgba8Image;
using im::composite::MouthAlign;
using im::composite::PasteResult;

struct Case {
  const char* name;
  int fw, fh;        // frame
  int dw, dh;        // mouth database
  float cx, cy;      // mouth centre in the frame
  float scale;       // database pixels per frame pixel
  float roll;        // rad
  uint64_t seed;
};

// The database frame's mouth centre and half width for a database size (the
// 241 x 201 defaults; scaled for other sizes).
im::MouthFrame db_frame(int dw, int dh) {
  if (dw == 241 && dh == 201) return {};
  return {dw * 0.5f, dh * 0.5f, dw * 0.25f, ""};  // exact in float for these sizes
}

MouthAlign align_for(const Case& c) {
  const im::MouthFrame fr = db_frame(c.dw, c.dh);
  return im::composite::align_mouth({c.cx, c.cy}, fr.half_width / c.scale, c.roll, fr, c.dw, c.dh);
}

const Case kCases[] = {
    {"hd_scale0.6_roll0", 1280, 720, 241, 201, 640.3f, 410.7f, 0.6f, 0.0f, 11},
    {"hd_corner_scale1.7_roll-0.3", 1280, 720, 241, 201, 30.2f, 700.1f, 1.7f, -0.3f, 12},
    {"333x197_edge_scale0.45_roll0.3", 333, 197, 97, 83, 300.4f, 20.6f, 0.45f, 0.3f, 13},
    {"61x47_scale3.3_roll0.3", 61, 47, 241, 201, 30.5f, 23.5f, 3.3f, 0.3f, 14},
    {"333x197_scale1_roll0_subpixel", 333, 197, 241, 201, 166.25f, 98.75f, 1.0f, 0.0f, 15},
    {"61x47_scale0.9_roll-0.3", 61, 47, 97, 83, 12.0f, 40.0f, 0.9f, -0.3f, 16},
    {"hd_scale1.3_roll0.3", 1280, 720, 97, 83, 911.7f, 233.1f, 1.3f, 0.3f, 17},
};

Rgba8Image noise_image(int w, int h, uint64_t seed) {
  Rgba8Image im(w, h);
  im.px = im::test::random_rgba(size_t(w) * h, seed);
  return im;
}

// A mask around the threshold: inside the ellipse mostly > 127 with holes
// of exactly 127, outside mostly <= 127 with specks of exactly 128.
std::vector<uint8_t> threshold_mask(int w, int h, double cx, double cy, double rx, double ry, uint64_t seed) {
  const std::vector<uint8_t> e = im::test::ellipse_mask(w, h, cx, cy, rx, ry);
  const std::vector<uint8_t> n = im::test::noise(size_t(w) * h, seed);
  std::vector<uint8_t> m(e.size());
  for (size_t i = 0; i < m.size(); ++i) {
    const bool flip = n[i] < 8;
    if (e[i]) m[i] = flip ? 127 : uint8_t(128 + (n[i] & 127));
    else m[i] = flip ? 128 : uint8_t(n[i] & 127);
  }
  return m;
}

// The database mask of a case: an ellipse around the database's mouth.
std::vector<uint8_t> db_mask_for(const Case& c) {
  const im::MouthFrame fr = db_frame(c.dw, c.dh);
  return threshold_mask(c.dw, c.dh, fr.centre_x, fr.centre_y, fr.half_width * 1.1, fr.half_width * 0.7, c.seed + 100);
}

// Where two byte arrays differ: count, first index, largest difference.
::testing::AssertionResult same_bytes(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  size_t n = 0, first = 0;
  int worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) {
      if (n++ == 0) first = i;
      worst = std::max(worst, std::abs(int(a[i]) - int(b[i])));
    }
  if (n == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << n << " of " << a.size() << " bytes differ, first at " << first << " ("
                                       << int(a[first]) << " vs " << int(b[first]) << "), largest difference "
                                       << worst;
}

glm::vec2 map_centre(const glm::mat3& m, double x, double y) {
  const glm::vec3 p = m * glm::vec3(float(x + 0.5), float(y + 0.5), 1.0f);
  return {p.x, p.y};
}

// A case whose to_frame is an exact integer translation (scale 1, roll 0):
// database pixel (x, y) samples frame pixel (x + ox, y + oy).
MouthAlign integer_shift(int dw, int dh, int ox, int oy) {
  const im::MouthFrame fr = db_frame(dw, dh);
  // centre - db centre = (ox, oy), with the database centre's fraction kept.
  MouthAlign a = im::composite::align_mouth({fr.centre_x + float(ox), fr.centre_y + float(oy)}, fr.half_width, 0.0f,
                                            fr, dw, dh);
  return a;
}

}  // namespace

// --- The references --------------------------------------------------------

TEST(MouthWarpRef, CropOfAnIntegerShiftIsTheFrame) {
  struct S {
    int fw, fh, dw, dh, ox, oy;
  };
  for (const S& s : {S{333, 197, 241, 201, 40, -7}, S{61, 47, 97, 83, -20, -30}, S{333, 197, 97, 83, 300, 150}}) {
    SCOPED_TRACE(std::to_string(s.fw) + "x" + std::to_string(s.fh) + " shift " + std::to_string(s.ox) + "," +
                 std::to_string(s.oy));
    const MouthAlign a = integer_shift(s.dw, s.dh, s.ox, s.oy);
    // The alignment really is the integer translation.
    ASSERT_EQ(a.to_frame[0][0], 1.0f);
    ASSERT_EQ(a.to_frame[1][1], 1.0f);
    ASSERT_EQ(a.to_frame[1][0], 0.0f);
    ASSERT_EQ(a.to_frame[0][1], 0.0f);
    ASSERT_EQ(a.to_frame[2][0], float(s.ox));
    ASSERT_EQ(a.to_frame[2][1], float(s.oy));
    const Rgba8Image frame = noise_image(s.fw, s.fh, 1);
    const Rgba8Image crop = im::composite::crop_ref(frame, a);
    ASSERT_EQ(crop.width, s.dw);
    ASSERT_EQ(crop.height, s.dh);
    // Every output pixel is a frame pixel (the edge one where the shift
    // leaves the frame: border replicate).
    Rgba8Image expect(s.dw, s.dh);
    for (int y = 0; y < s.dh; ++y)
      for (int x = 0; x < s.dw; ++x)
        std::copy_n(frame.at(std::clamp(x + s.ox, 0, s.fw - 1), std::clamp(y + s.oy, 0, s.fh - 1)), 4, expect.at(x, y));
    EXPECT_TRUE(same_bytes(crop.px, expect.px));
    // The mask: nearest, 0 outside the frame, 255 / 0 by the threshold.
    const std::vector<uint8_t> mask = threshold_mask(s.fw, s.fh, s.fw / 2.0, s.fh / 2.0, s.fw / 3.0, s.fh / 3.0, 2);
    const std::vector<uint8_t> cm = im::composite::crop_mask_ref(mask, s.fw, s.fh, a);
    std::vector<uint8_t> em(size_t(s.dw) * s.dh, 0);
    for (int y = 0; y < s.dh; ++y)
      for (int x = 0; x < s.dw; ++x) {
        const int fx = x + s.ox, fy = y + s.oy;
        if (fx >= 0 && fy >= 0 && fx < s.fw && fy < s.fh && mask[size_t(fy) * s.fw + fx] > 127)
          em[size_t(y) * s.dw + x] = 255;
      }
    EXPECT_TRUE(same_bytes(cm, em));
  }
}

TEST(MouthWarpRef, PasteChangesOnlyPixelsWithAlpha) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const Rgba8Image raster = noise_image(c.fw, c.fh, c.seed);
    const Rgba8Image db = noise_image(c.dw, c.dh, c.seed + 1);
    const PasteResult r = im::composite::paste_ref(raster, db, db_mask_for(c), a);
    ASSERT_EQ(r.frame.width, c.fw);
    ASSERT_EQ(r.frame.height, c.fh);
    ASSERT_EQ(r.alpha.size(), size_t(c.fw) * c.fh);
    size_t changed = 0, soft = 0, full = 0;
    for (size_t i = 0; i < r.alpha.size(); ++i) {
      const uint8_t* o = r.frame.px.data() + i * 4;
      const uint8_t* s = raster.px.data() + i * 4;
      ASSERT_EQ(o[3], s[3]) << "alpha channel at " << i;
      if (r.alpha[i] == 0) {
        ASSERT_TRUE(std::equal(o, o + 4, s)) << "pixel " << i << " has alpha 0 but changed";
      } else {
        changed += !std::equal(o, o + 4, s);
        soft += r.alpha[i] < 255;
        full += r.alpha[i] == 255;
      }
    }
    // Something was pasted, with a soft edge.
    EXPECT_GT(changed, 0u);
    EXPECT_GT(soft, 0u);
    EXPECT_GT(full, 0u);
  }
}

TEST(MouthWarpRef, PasteFootprintIsWithinOneDatabasePixelOfTheMask) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const Rgba8Image raster = noise_image(c.fw, c.fh, c.seed);
    const Rgba8Image db = noise_image(c.dw, c.dh, c.seed + 1);
    const std::vector<uint8_t> mask = db_mask_for(c);
    const PasteResult r = im::composite::paste_ref(raster, db, mask, a);
    auto masked = [&](int i, int j) { return i >= 0 && j >= 0 && i < c.dw && j < c.dh && mask[size_t(j) * c.dw + i] > 127; };
    // The bound in frame pixels the brief states; the exact footprint is
    // sqrt(2) / scale (Chebyshev < 1 database pixel), within it for these scales.
    const double bound = 1.0 / a.scale + 1.0;
    ASSERT_LE(std::sqrt(2.0) / a.scale, bound);
    const int reach = int(std::ceil(bound * a.scale)) + 1;  // database pixels to look around q
    size_t nonzero = 0;
    for (int y = 0; y < c.fh; ++y)
      for (int x = 0; x < c.fw; ++x) {
        if (r.alpha[size_t(y) * c.fw + x] == 0) continue;
        ++nonzero;
        const glm::vec2 q = map_centre(a.to_db, x, y) - glm::vec2(0.5f);
        const int qi = int(std::floor(q.x)), qj = int(std::floor(q.y));
        bool near_db = false, near_frame = false;
        for (int j = qj - reach; j <= qj + reach; ++j)
          for (int i = qi - reach; i <= qi + reach; ++i) {
            if (!masked(i, j)) continue;
            // In the database: Chebyshev distance < 1 from q.
            if (std::abs(i - q.x) < 1.0f && std::abs(j - q.y) < 1.0f) near_db = true;
            // In the frame: the masked pixel's centre mapped into the frame.
            const glm::vec2 f = map_centre(a.to_frame, i, j);
            if (std::hypot(double(f.x) - (x + 0.5), double(f.y) - (y + 0.5)) <= bound) near_frame = true;
          }
        ASSERT_TRUE(near_db) << "frame pixel (" << x << "," << y << ") alpha " << int(r.alpha[size_t(y) * c.fw + x]);
        ASSERT_TRUE(near_frame) << "frame pixel (" << x << "," << y << ") is farther than " << bound
                                << " frame pixels from the mask";
      }
    EXPECT_GT(nonzero, 0u);
  }
}

TEST(MouthWarpRef, PasteOfACropRestoresTheRaster) {
  // An integer shift: exact, on noise, wherever alpha is 255.
  {
    const int fw = 333, fh = 197, dw = 97, dh = 83;
    const MouthAlign a = integer_shift(dw, dh, 100, 60);
    const Rgba8Image raster = noise_image(fw, fh, 5);
    const Rgba8Image crop = im::composite::crop_ref(raster, a);
    const PasteResult r = im::composite::paste_ref(raster, crop, std::vector<uint8_t>(size_t(dw) * dh, 255), a);
    size_t full = 0;
    for (size_t i = 0; i < r.alpha.size(); ++i) {
      if (r.alpha[i] == 255) ++full;
      ASSERT_TRUE(std::equal(r.frame.px.begin() + i * 4, r.frame.px.begin() + i * 4 + 4, raster.px.begin() + i * 4))
          << "pixel " << i;
    }
    EXPECT_EQ(full, size_t(dw) * dh);
  }
  // Any alignment, on a smooth raster (at most 0.12 levels a pixel): within
  // 1 level everywhere away from the frame's edge (border replicate there).
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    Rgba8Image raster(c.fw, c.fh);
    for (int y = 0; y < c.fh; ++y)
      for (int x = 0; x < c.fw; ++x) {
        uint8_t* p = raster.at(x, y);
        p[0] = uint8_t(std::lround(20 + 0.1 * x + 0.05 * y));
        p[1] = uint8_t(std::lround(30 + 0.08 * y));
        p[2] = uint8_t(std::lround(150 + 0.05 * x - 0.1 * y));
        p[3] = 255;
      }
    const Rgba8Image crop = im::composite::crop_ref(raster, a);
    const PasteResult r = im::composite::paste_ref(raster, crop, std::vector<uint8_t>(size_t(c.dw) * c.dh, 255), a);
    const int margin = int(std::ceil(2.5 / a.scale + 2.0));
    int worst = 0;
    size_t tested = 0;
    for (int y = margin; y < c.fh - margin; ++y)
      for (int x = margin; x < c.fw - margin; ++x) {
        if (r.alpha[size_t(y) * c.fw + x] == 0) continue;
        ++tested;
        for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(int(r.frame.at(x, y)[k]) - int(raster.at(x, y)[k])));
      }
    EXPECT_LE(worst, 1);
    if (c.fw > 2 * margin && c.fh > 2 * margin) {
      EXPECT_GT(tested, 0u);
    }
  }
}

TEST(MouthWarpRef, SizeErrorsThrowInputError) {
  using im::test::expect_input_error;
  const MouthAlign a = align_for(kCases[2]);  // 97 x 83
  const Rgba8Image frame = noise_image(61, 47, 1), db = noise_image(97, 83, 2);
  const std::vector<uint8_t> mask(97 * 83, 255);
  expect_input_error([&] { im::composite::paste_ref(frame, noise_image(96, 83, 2), mask, a); },
                     {"paste_ref", "database image", "96x83", "97x83"});
  expect_input_error([&] { im::composite::paste_ref(frame, db, std::vector<uint8_t>(97 * 82), a); },
                     {"paste_ref", "database mask", "97x83"});
  expect_input_error([&] { im::composite::paste_ref(Rgba8Image(), db, mask, a); }, {"paste_ref", "raster", "empty"});
  expect_input_error([&] { im::composite::crop_ref(Rgba8Image(), a); }, {"crop_ref", "frame"});
  expect_input_error([&] { im::composite::crop_mask_ref(std::vector<uint8_t>(10), 61, 47, a); },
                     {"crop_mask_ref", "10 bytes", "61x47"});
  MouthAlign bad = a;
  bad.db_width = 0;
  expect_input_error([&] { im::composite::crop_ref(frame, bad); }, {"crop_ref", "database size"});
  // An empty frame mask is allowed: nothing is inside it.
  EXPECT_EQ(im::composite::crop_mask_ref({}, 0, 0, a), std::vector<uint8_t>(97 * 83, 0));
}

// --- The Vulkan kernels against the references -----------------------------

namespace {

class MouthWarpVk : public im::test::VkTest {
 protected:
  static im::composite::VkMouthWarp& warp() {
    static std::unique_ptr<im::composite::VkMouthWarp> w =
        std::make_unique<im::composite::VkMouthWarp>(im::test::ctx());
    return *w;
  }
};

}  // namespace

TEST_F(MouthWarpVk, CropMatchesTheReference) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const Rgba8Image frame = noise_image(c.fw, c.fh, c.seed);
    const Rgba8Image gpu = warp().crop(frame, a);
    ASSERT_EQ(gpu.width, c.dw);
    ASSERT_EQ(gpu.height, c.dh);
    EXPECT_TRUE(same_bytes(gpu.px, im::composite::crop_ref(frame, a).px));
  }
}

TEST_F(MouthWarpVk, CropMaskMatchesTheReference) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const float r = c.fw / 5.0f;
    // An ellipse, and noise (every pixel its own: a point p landing in
    // another frame pixel than the reference's shows).
    for (const std::vector<uint8_t>& mask : {threshold_mask(c.fw, c.fh, c.cx, c.cy, r, r * 0.6, c.seed + 7),
                                             im::test::noise(size_t(c.fw) * c.fh, c.seed + 8)}) {
      const std::vector<uint8_t> ref = im::composite::crop_mask_ref(mask, c.fw, c.fh, a);
      EXPECT_TRUE(same_bytes(warp().crop_mask(mask, c.fw, c.fh, a), ref));
      EXPECT_NE(std::count(ref.begin(), ref.end(), 255), 0);
    }
  }
}

TEST_F(MouthWarpVk, PasteMatchesTheReference) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const Rgba8Image raster = noise_image(c.fw, c.fh, c.seed);
    const Rgba8Image db = noise_image(c.dw, c.dh, c.seed + 1);
    const std::vector<uint8_t> mask = db_mask_for(c);
    const PasteResult gpu = warp().paste(raster, db, mask, a);
    const PasteResult ref = im::composite::paste_ref(raster, db, mask, a);
    ASSERT_EQ(gpu.frame.width, c.fw);
    ASSERT_EQ(gpu.frame.height, c.fh);
    EXPECT_TRUE(same_bytes(gpu.frame.px, ref.frame.px));
    EXPECT_TRUE(same_bytes(gpu.alpha, ref.alpha));
  }
}

// raster -> crop (colour and mask) -> paste, recorded into one Recorder and
// submitted once, with no host copy between the kernels.
TEST_F(MouthWarpVk, RecordedChainMatchesTheReferences) {
  using im::composite::VkMouthWarp;
  for (const Case& c : {kCases[1], kCases[3]}) {
    SCOPED_TRACE(c.name);
    const MouthAlign a = align_for(c);
    const Rgba8Image raster = noise_image(c.fw, c.fh, c.seed);
    const float rad = c.fw / 5.0f;
    const std::vector<uint8_t> mask = threshold_mask(c.fw, c.fh, c.cx, c.cy, rad, rad * 0.6, c.seed + 7);
    const VkBufferUsageFlags u = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    auto& ctx = im::test::ctx();
    im::vk::Buffer frame_b(ctx, VkMouthWarp::image_bytes(c.fw, c.fh), u),
        mask_b(ctx, VkMouthWarp::mask_bytes(c.fw, c.fh), u), db_b(ctx, VkMouthWarp::image_bytes(c.dw, c.dh), u),
        db_mask_b(ctx, VkMouthWarp::mask_bytes(c.dw, c.dh), u), out_b(ctx, VkMouthWarp::image_bytes(c.fw, c.fh), u),
        alpha_b(ctx, VkMouthWarp::mask_bytes(c.fw, c.fh), u);
    im::vk::Recorder rec(ctx, 8);
    rec.upload(frame_b, raster.px.data(), raster.px.size());
    rec.upload(mask_b, mask.data(), mask.size());
    rec.timestamp("crop");
    warp().record_crop(rec, frame_b, c.fw, c.fh, db_b, a);
    rec.timestamp("crop_mask");
    warp().record_crop_mask(rec, mask_b, c.fw, c.fh, db_mask_b, a);
    rec.timestamp("paste");
    warp().record_paste(rec, frame_b, c.fw, c.fh, db_b, db_mask_b, out_b, alpha_b, a);
    rec.timestamp("download");
    Rgba8Image db(c.dw, c.dh), out(c.fw, c.fh);
    std::vector<uint8_t> db_mask(size_t(c.dw) * c.dh), alpha(size_t(c.fw) * c.fh);
    rec.download(db_b, db.px.data(), db.px.size());
    rec.download(db_mask_b, db_mask.data(), db_mask.size());
    rec.download(out_b, out.px.data(), out.px.size());
    rec.download(alpha_b, alpha.data(), alpha.size());
    rec.submit();
    for (const auto& s : rec.stages()) std::printf("  [%s] %s: %.2f ms\n", c.name, s.label.c_str(), s.ms);

    const Rgba8Image ref_db = im::composite::crop_ref(raster, a);
    const std::vector<uint8_t> ref_mask = im::composite::crop_mask_ref(mask, c.fw, c.fh, a);
    const PasteResult ref = im::composite::paste_ref(raster, ref_db, ref_mask, a);
    EXPECT_TRUE(same_bytes(db.px, ref_db.px));
    EXPECT_TRUE(same_bytes(db_mask, ref_mask));
    EXPECT_TRUE(same_bytes(out.px, ref.frame.px));
    EXPECT_TRUE(same_bytes(alpha, ref.alpha));
    EXPECT_NE(std::count(alpha.begin(), alpha.end(), 255), 0);
  }
}

TEST_F(MouthWarpVk, SizeErrors) {
  using im::composite::VkMouthWarp;
  using im::test::expect_input_error;
  const MouthAlign a = align_for(kCases[2]);  // 97 x 83
  const Rgba8Image frame = noise_image(61, 47, 1), db = noise_image(97, 83, 2);
  const std::vector<uint8_t> mask(97 * 83, 255);
  expect_input_error([&] { warp().paste(frame, noise_image(97, 84, 2), mask, a); },
                     {"VkMouthWarp::paste", "database image", "97x84", "97x83"});
  expect_input_error([&] { warp().paste(frame, db, std::vector<uint8_t>(5), a); },
                     {"VkMouthWarp::paste", "database mask"});
  expect_input_error([&] { warp().paste(Rgba8Image(), db, mask, a); }, {"VkMouthWarp::paste", "raster"});
  expect_input_error([&] { warp().crop(Rgba8Image(), a); }, {"VkMouthWarp::crop", "frame"});
  expect_input_error([&] { warp().crop_mask(std::vector<uint8_t>(3), 61, 47, a); }, {"VkMouthWarp::crop_mask"});
  EXPECT_EQ(warp().crop_mask({}, 0, 0, a), std::vector<uint8_t>(97 * 83, 0));
  // The record functions check their buffers.
  auto& ctx = im::test::ctx();
  const VkBufferUsageFlags u = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  im::vk::Buffer small(ctx, 64, u), img(ctx, VkMouthWarp::image_bytes(97, 83), u);
  im::vk::Recorder rec(ctx, 0);
  EXPECT_THROW(warp().record_crop(rec, small, 61, 47, img, a), std::invalid_argument);
  EXPECT_THROW(warp().record_crop(rec, img, 61, 47, small, a), std::invalid_argument);
  EXPECT_THROW(warp().record_paste(rec, img, 61, 47, img, img, img, small, a), std::invalid_argument);
  rec.submit();  // nothing recorded: an empty submit
}
