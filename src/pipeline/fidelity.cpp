// Fidelity of the synthesis to the speaker's teeth (see fidelity.h).
#include "pipeline/fidelity.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "detail/blend.h"
#include "detail/poisson.h"

namespace im::pipeline {

LabMean mean_lab(const Rgba8Image& img, const std::vector<uint8_t>* select) {
  const size_t n = size_t(img.width) * img.height;
  if (select && select->size() != n) throw InputError("fidelity: the selection is not the image's size");
  std::vector<uint8_t> rgb;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = &img.px[i * 4];
    if (select ? (*select)[i] > 127 : p[3] >= 128) rgb.insert(rgb.end(), p, p + 3);
  }
  LabMean m;
  m.pixels = int64_t(rgb.size() / 3);
  if (m.pixels == 0) return m;
  cv::Mat src(int(m.pixels), 1, CV_8UC3, rgb.data()), lab;
  cv::cvtColor(src, lab, cv::COLOR_RGB2Lab);
  double L = 0, a = 0, b = 0;
  for (int i = 0; i < lab.rows; ++i) {
    const cv::Vec3b v = lab.at<cv::Vec3b>(i, 0);
    L += v[0] * (100.0 / 255.0);
    a += double(v[1]) - 128.0;
    b += double(v[2]) - 128.0;
  }
  m.L = L / double(m.pixels);
  m.a = a / double(m.pixels);
  m.b = b / double(m.pixels);
  return m;
}

double delta_e76(const LabMean& x, const LabMean& y) {
  return std::sqrt((x.L - y.L) * (x.L - y.L) + (x.a - y.a) * (x.a - y.a) + (x.b - y.b) * (x.b - y.b));
}

namespace {

// The mask's boundary band (fidelity.h): width * height bytes, 1 inside it.
std::vector<uint8_t> boundary_band(int W, int H, const std::vector<uint8_t>& mask) {
  if (mask.size() != size_t(W) * H) throw InputError("fidelity: the mask is not the image's size");
  auto in = [&](int x, int y) { return mask[size_t(y) * W + x] > 127; };
  std::vector<uint8_t> band(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool c = in(x, y);
      const bool edge = (x > 0 && in(x - 1, y) != c) || (x + 1 < W && in(x + 1, y) != c) ||
                        (y > 0 && in(x, y - 1) != c) || (y + 1 < H && in(x, y + 1) != c);
      if (!edge) continue;
      for (int v = std::max(0, y - 1); v <= std::min(H - 1, y + 1); ++v)
        for (int u = std::max(0, x - 1); u <= std::min(W - 1, x + 1); ++u) band[size_t(v) * W + u] = 1;
    }
  return band;
}

Seam gradient_over(const Rgba8Image& img, const std::vector<uint8_t>& band) {
  const int W = img.width, H = img.height;
  auto Y = [&](int x, int y) { return luma601(img.at(x, y)); };
  Seam s;
  double sum = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!band[size_t(y) * W + x]) continue;
      ++s.pixels;
      if (x == 0 || y == 0 || x + 1 == W || y + 1 == H) continue;
      const double gx = 0.5 * (Y(x + 1, y) - Y(x - 1, y)), gy = 0.5 * (Y(x, y + 1) - Y(x, y - 1));
      sum += std::sqrt(gx * gx + gy * gy);
    }
  s.gradient = s.pixels ? sum / double(s.pixels) : 0.0;
  return s;
}

}  // namespace

Seam seam_gradient(const Rgba8Image& img, const std::vector<uint8_t>& mask) {
  return gradient_over(img, boundary_band(img.width, img.height, mask));
}

Fidelity fidelity(const Rgba8Image& raster, const Rgba8Image& output, const std::vector<uint32_t>& ids,
                  const std::vector<uint8_t>& mask, const LabMean& photo) {
  const size_t n = size_t(raster.width) * raster.height;
  if (output.width != raster.width || output.height != raster.height || ids.size() != n || mask.size() != n)
    throw InputError("fidelity: the raster, the output, the ids and the mask differ in size");
  return fidelity_over(raster, output, tooth_pixels(ids, mask), mask, photo);
}

Fidelity fidelity_over(const Rgba8Image& raster, const Rgba8Image& output, const std::vector<uint8_t>& teeth,
                       const std::vector<uint8_t>& mask, const LabMean& photo) {
  const size_t n = size_t(raster.width) * raster.height;
  if (output.width != raster.width || output.height != raster.height || teeth.size() != n || mask.size() != n)
    throw InputError("fidelity: the raster, the output, the teeth and the mask differ in size");
  Fidelity f;
  f.output = mean_lab(output, &teeth);
  f.raster = mean_lab(raster, &teeth);
  f.de_raster = delta_e76(f.output, f.raster);
  f.dl_raster = f.output.L - f.raster.L;
  f.da_raster = f.output.a - f.raster.a;
  f.db_raster = f.output.b - f.raster.b;
  if (photo.pixels > 0) {
    f.de_photo = delta_e76(f.output, photo);
    f.da_photo = f.output.a - photo.a;
  }
  const std::vector<uint8_t> band = boundary_band(raster.width, raster.height, mask);  // once for both
  f.seam_output = gradient_over(output, band);
  f.seam_raster = gradient_over(raster, band);
  f.seam_ratio = f.seam_raster.gradient > 0 ? f.seam_output.gradient / f.seam_raster.gradient : 0.0;
  return f;
}

std::vector<uint8_t> bright_teeth(const Rgba8Image& img, const std::vector<uint8_t>& mask) {
  const size_t n = size_t(img.width) * img.height;
  if (mask.size() != n) throw InputError("fidelity: the mask is not the image's size");
  cv::Mat rgb(img.height, img.width, CV_8UC3), lab;
  for (size_t i = 0; i < n; ++i) std::copy_n(&img.px[i * 4], 3, rgb.data + i * 3);
  cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);
  std::vector<uint8_t> out(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (mask[i] <= 127) continue;
    const uint8_t* v = lab.data + i * 3;
    const double L = v[0] * (100.0 / 255.0), a = double(v[1]) - 128.0, b = double(v[2]) - 128.0;
    if (L >= 55 && std::sqrt(a * a + b * b) <= 25) out[i] = 255;
  }
  return out;
}

LabMean teeth_photo_lab(const teeth::TeethExtraction& ex) {
  LabMean sum;
  for (const teeth::TeethRow* r : {&ex.upper, &ex.lower}) {
    if (!r->found) continue;
    const LabMean m = mean_lab(r->texture, nullptr);
    const double n0 = double(sum.pixels), n1 = double(m.pixels);
    if (n1 == 0) continue;
    sum.L = (sum.L * n0 + m.L * n1) / (n0 + n1);
    sum.a = (sum.a * n0 + m.a * n1) / (n0 + n1);
    sum.b = (sum.b * n0 + m.b * n1) / (n0 + n1);
    sum.pixels += m.pixels;
  }
  return sum;
}

namespace {

// Each pixel from one selected patch, the one whose centre is nearest
// (ColourBreakdown::choice).
Rgba8Image patch_choice(const Rgba8Image& query, const MouthDbView& db, const std::vector<NnfEntry>& nnf, bool shift) {
  const int W = query.width;
  Rgba8Image out = query;
  std::vector<int> best(size_t(W) * query.height, 1 << 30);
  for (const NnfEntry& e : nnf) {
    const uint8_t* src = db.image(e.image);
    int64_t dq[3] = {0, 0, 0};
    if (shift)
      for (int j = 0; j < kPatch; ++j)
        for (int i = 0; i < kPatch; ++i)
          for (int c = 0; c < 3; ++c)
            dq[c] += int64_t(query.at(kStride * e.col + i, kStride * e.row + j)[c]) -
                     int64_t(src[(size_t(kStride * e.src_row + j) * W + kStride * e.src_col + i) * 4 + c]);
    for (int j = 0; j < kPatch; ++j)
      for (int i = 0; i < kPatch; ++i) {
        const int x = kStride * e.col + i, y = kStride * e.row + j;
        const int d = (2 * i - 5) * (2 * i - 5) + (2 * j - 5) * (2 * j - 5);  // 4 x squared distance to the centre
        const size_t p = size_t(y) * W + x;
        if (d >= best[p]) continue;
        best[p] = d;
        const uint8_t* s = src + (size_t(kStride * e.src_row + j) * W + kStride * e.src_col + i) * 4;
        for (int c = 0; c < 3; ++c) {
          const double v = double(s[c]) + double(dq[c]) / 36.0;
          out.px[p * 4 + c] = uint8_t(std::clamp(std::lround(v), 0L, 255L));
        }
      }
  }
  return out;
}

}  // namespace

ColourBreakdown colour_breakdown(const Rgba8Image& query, const std::vector<uint8_t>& mask,
                                 const std::vector<uint8_t>& ids, const MouthDbView& db,
                                 const std::vector<NnfEntry>& nnf, const Rgba8Image& output, const DetailOptions& opt) {
  const int W = query.width, H = query.height;
  const size_t n = size_t(W) * H;
  if (mask.size() != n || ids.size() != n || output.width != W || output.height != H || db.width != W ||
      db.height != H)
    throw InputError("colour_breakdown: the query, mask, ids, output and database differ in size");
  const std::vector<uint8_t> teeth = tooth_pixels(ids, mask);
  ColourBreakdown b;
  std::vector<uint8_t> covered;
  const Rgba8Image blend = blend_patches_cpu(query, db, nnf, &covered, opt.shift_patches);
  b.raster = mean_lab(query, &teeth);
  b.choice = mean_lab(patch_choice(query, db, nnf, opt.shift_patches), &teeth);
  b.blend = mean_lab(blend, &teeth);
  b.output = mean_lab(output, &teeth);
  if (!opt.seamless || b.raster.pixels == 0) return b;

  const std::vector<uint8_t> omega = detail_region(query, blend, mask, covered, opt);
  // The boundary pixels and their classes (0 tooth, 1 tongue, 2 wall, 3 other).
  std::vector<int8_t> cls(n, -1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t q = size_t(y) * W + x;
      if (omega[q]) continue;
      int best = -1;
      const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4; ++k) {
        const int u = x + dx[k], v = y + dy[k];
        if (u < 0 || v < 0 || u >= W || v >= H || !omega[size_t(v) * W + u]) continue;
        const uint8_t id = ids[size_t(v) * W + u];
        const int c = (id == 2 || id == 3) ? 0 : id == 4 ? 1 : id == 5 ? 2 : 3;
        if (best < 0 || c < best) best = c;
      }
      cls[q] = int8_t(best);
    }
  auto compose = [&](const Rgba8Image& frame) {
    const PoissonSolution sol = poisson_solve_reference(frame, blend, omega);
    return opt.luma_poisson ? poisson_luma_to_image(sol, frame, blend, omega) : poisson_to_image(sol, frame);
  };
  const LabMean all = mean_lab(compose(query), &teeth);
  b.poisson_dl = all.L - b.blend.L;
  b.poisson_da = all.a - b.blend.a;
  b.poisson_db = all.b - b.blend.b;
  for (int c = 0; c < 4; ++c) {
    BoundaryPart& part = b.boundary[c];
    std::vector<uint8_t> sel(n, 0);
    Rgba8Image frame = query;
    for (size_t q = 0; q < n; ++q) {
      if (cls[q] == c) sel[q] = 255;
      else if (cls[q] >= 0) std::copy_n(&blend.px[q * 4], 3, &frame.px[q * 4]);  // no mismatch there
    }
    part.frame = mean_lab(query, &sel);
    part.guide = mean_lab(blend, &sel);
    part.pixels = part.frame.pixels;
    if (part.pixels == 0) continue;
    const LabMean m = mean_lab(compose(frame), &teeth);
    part.teeth_dl = m.L - b.blend.L;
    part.teeth_da = m.a - b.blend.a;
    part.teeth_db = m.b - b.blend.b;
  }
  return b;
}

}  // namespace im::pipeline
