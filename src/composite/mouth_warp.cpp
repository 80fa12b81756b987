// CPU references of the mouth crop and paste (composite/mouth_warp.h). This
// file is compiled with -ffp-contract=off (CMakeLists.txt): the coordinate
// arithmetic must be separate IEEE multiplies and adds, as in the shaders.
#include "composite/mouth_warp.h"

#include <algorithm>
#include <cmath>

#include "composite/mouth_warp_check.h"

namespace im::composite {

namespace {

struct Point {
  float x, y;
};

// M * (x + 0.5, y + 0.5, 1), in the documented operation order.
Point map_centre(const glm::mat3& m, int x, int y) {
  const float cx = float(x) + 0.5f, cy = float(y) + 0.5f;
  const float ax = m[0][0] * cx;
  const float bx = m[1][0] * cy;
  const float ay = m[0][1] * cx;
  const float by = m[1][1] * cy;
  return {(ax + bx) + m[2][0], (ay + by) + m[2][1]};
}

// One coordinate of the filter: the first tap's index and the weight of the
// second tap in 1/256 (0..256).
struct Axis {
  int i0, f;
};
Axis axis(float s, int size) {
  s = std::min(std::max(s, -2.0f), float(size) + 1.0f);
  const float fl = std::floor(s);
  const float v = (s - fl) * 256.0f;
  int f = int(v);
  if (v - float(f) >= 0.5f) ++f;
  return {int(fl), std::clamp(f, 0, 256)};
}

struct Taps {
  Axis ax, ay;
  uint32_t w00, w10, w01, w11;
};
Taps taps(Point p, int w, int h) {
  Taps t;
  t.ax = axis(p.x - 0.5f, w);
  t.ay = axis(p.y - 0.5f, h);
  const uint32_t fx = uint32_t(t.ax.f), fy = uint32_t(t.ay.f);
  t.w00 = (256 - fx) * (256 - fy);
  t.w10 = fx * (256 - fy);
  t.w01 = (256 - fx) * fy;
  t.w11 = fx * fy;
  return t;
}

// Bilinear of an RGBA8 image at the taps, border replicated, all 4 channels.
void bilinear_rgba(const Rgba8Image& img, const Taps& t, uint8_t out[4]) {
  const int xa = std::clamp(t.ax.i0, 0, img.width - 1), xb = std::clamp(t.ax.i0 + 1, 0, img.width - 1);
  const int ya = std::clamp(t.ay.i0, 0, img.height - 1), yb = std::clamp(t.ay.i0 + 1, 0, img.height - 1);
  const uint8_t *c00 = img.at(xa, ya), *c10 = img.at(xb, ya), *c01 = img.at(xa, yb), *c11 = img.at(xb, yb);
  for (int c = 0; c < 4; ++c)
    out[c] = uint8_t((t.w00 * c00[c] + t.w10 * c10[c] + t.w01 * c01[c] + t.w11 * c11[c] + 32768u) >> 16);
}

}  // namespace

Rgba8Image crop_ref(const Rgba8Image& frame, const MouthAlign& a) {
  detail::check_crop(frame, a, "crop_ref");
  Rgba8Image out(a.db_width, a.db_height);
  for (int y = 0; y < a.db_height; ++y)
    for (int x = 0; x < a.db_width; ++x)
      bilinear_rgba(frame, taps(map_centre(a.to_frame, x, y), frame.width, frame.height), out.at(x, y));
  return out;
}

std::vector<uint8_t> crop_mask_ref(const std::vector<uint8_t>& mask, int w, int h, const MouthAlign& a) {
  detail::check_crop_mask(mask, w, h, a, "crop_mask_ref");
  std::vector<uint8_t> out(size_t(a.db_width) * size_t(a.db_height), 0);
  for (int y = 0; y < a.db_height; ++y)
    for (int x = 0; x < a.db_width; ++x) {
      const Point p = map_centre(a.to_frame, x, y);
      if (!(p.x >= 0.0f && p.x < float(w) && p.y >= 0.0f && p.y < float(h))) continue;
      const int fx = int(std::floor(p.x)), fy = int(std::floor(p.y));
      if (mask[size_t(fy) * size_t(w) + size_t(fx)] > 127) out[size_t(y) * size_t(a.db_width) + size_t(x)] = 255;
    }
  return out;
}

PasteResult paste_ref(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                      const MouthAlign& a) {
  detail::check_paste(raster, db_image, db_mask, a, "paste_ref");
  const int dw = a.db_width, dh = a.db_height;
  const int W = raster.width, H = raster.height;
  PasteResult r{raster, std::vector<uint8_t>(size_t(W) * size_t(H), 0)};
  auto m = [&](int x, int y) -> uint32_t {
    if (x < 0 || y < 0 || x >= dw || y >= dh) return 0;
    return db_mask[size_t(y) * size_t(dw) + size_t(x)] > 127 ? 255u : 0u;
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Taps t = taps(map_centre(a.to_db, x, y), dw, dh);
      const int i0 = t.ax.i0, j0 = t.ay.i0;
      const uint32_t alpha =
          (t.w00 * m(i0, j0) + t.w10 * m(i0 + 1, j0) + t.w01 * m(i0, j0 + 1) + t.w11 * m(i0 + 1, j0 + 1) + 32768u) >>
          16;
      if (alpha == 0) continue;
      r.alpha[size_t(y) * size_t(W) + size_t(x)] = uint8_t(alpha);
      uint8_t colour[4];
      bilinear_rgba(db_image, t, colour);
      uint8_t* o = r.frame.at(x, y);
      for (int c = 0; c < 3; ++c) o[c] = uint8_t((o[c] * (255u - alpha) + colour[c] * alpha + 127u) / 255u);
    }
  return r;
}

PixelBox paste_footprint(const std::vector<uint8_t>& db_mask, const MouthAlign& a, int width, int height) {
  detail::check_db_size(a, "paste_footprint");
  const int dw = a.db_width, dh = a.db_height;
  if (db_mask.size() != size_t(dw) * size_t(dh))
    throw InputError("paste_footprint: the database mask has " + std::to_string(db_mask.size()) +
                     " bytes, expected the mouth database's size " + detail::size_text(dw, dh));
  int mx0 = dw, mx1 = -1, my0 = dh, my1 = -1;
  for (int y = 0; y < dh; ++y)
    for (int x = 0; x < dw; ++x)
      if (db_mask[size_t(y) * size_t(dw) + size_t(x)] > 127) {
        mx0 = std::min(mx0, x);
        mx1 = std::max(mx1, x);
        my0 = std::min(my0, y);
        my1 = std::max(my1, y);
      }
  if (mx1 < 0 || width <= 0 || height <= 0) return {};
  // alpha > 0 needs a tap i0 or i0 + 1 (i0 = floor(q.x)) on [mx0, mx1] with a
  // nonzero weight: q.x in [mx0 - 1, mx1 + 1), so the pixel centre maps (to_db)
  // into [mx0 - 0.5, mx1 + 1.5) (and the same in y).
  const double cx[2] = {mx0 - 0.5, mx1 + 1.5}, cy[2] = {my0 - 0.5, my1 + 1.5};
  double fx0 = 1e300, fx1 = -1e300, fy0 = 1e300, fy1 = -1e300;
  for (double u : cx)
    for (double v : cy) {
      const glm::mat3& m = a.to_frame;
      const double px = double(m[0][0]) * u + double(m[1][0]) * v + double(m[2][0]);
      const double py = double(m[0][1]) * u + double(m[1][1]) * v + double(m[2][1]);
      fx0 = std::min(fx0, px);
      fx1 = std::max(fx1, px);
      fy0 = std::min(fy0, py);
      fy1 = std::max(fy1, py);
    }
  if (!(std::isfinite(fx0) && std::isfinite(fx1) && std::isfinite(fy0) && std::isfinite(fy1)))
    return {0, 0, width, height};  // no useful bound: the whole frame
  // Pixel x has its centre at x + 0.5.
  constexpr double kMargin = 2;
  const double x0 = std::max(0.0, std::floor(fx0 - 0.5 - kMargin)), x1 = std::min(double(width - 1), std::ceil(fx1 - 0.5 + kMargin));
  const double y0 = std::max(0.0, std::floor(fy0 - 0.5 - kMargin)), y1 = std::min(double(height - 1), std::ceil(fy1 - 0.5 + kMargin));
  if (x1 < x0 || y1 < y0) return {};
  return {int(x0), int(y0), int(x1 - x0) + 1, int(y1 - y0) + 1};
}

}  // namespace im::composite
