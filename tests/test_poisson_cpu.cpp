// Tests of the CPU Poisson solvers of the seamless transition
// (src/detail/poisson.h): the reference direct solve, the float Jacobi
// baseline, the region rule, and rounding to an image.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/image.h"
#include "detail/poisson.h"
#include "test_support.h"

using namespace im;

namespace {

// A smooth random texture (a few random sinusoids) plus pixel noise, each
// channel in [lo, hi].
Rgba8Image textured_image(int w, int h, std::mt19937& rng, int lo = 0, int hi = 255, double noise = 12.0) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, noise);
  struct Wave { double ax, ay, ph, amp; };
  Rgba8Image img(w, h);
  for (int c = 0; c < 3; ++c) {
    std::vector<Wave> waves;
    for (int k = 0; k < 4; ++k) waves.push_back({u(rng) * 0.15, u(rng) * 0.15, u(rng) * 6.28, 10 + 30 * u(rng)});
    const double base = lo + (hi - lo) * (0.3 + 0.4 * u(rng));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double v = base + n(rng);
        for (const Wave& wv : waves) v += wv.amp * std::sin(wv.ax * x + wv.ay * y + wv.ph);
        img.at(x, y)[c] = uint8_t(std::clamp(std::lround(v), long(lo), long(hi)));
      }
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y)[3] = uint8_t((x * 7 + y * 3) & 255);
  return img;
}

// Omega as 0/1 bytes.
std::vector<uint8_t> ellipse(int w, int h, double cx, double cy, double rx, double ry) {
  return test::ellipse_mask(w, h, cx, cy, rx, ry, 1);
}

size_t count(const std::vector<uint8_t>& m) {
  size_t n = 0;
  for (uint8_t v : m) n += v != 0;
  return n;
}

}  // namespace

TEST(PoissonCpu, SeamlessRegionRule) {
  const int w = 8, h = 6;
  std::vector<uint8_t> mask(size_t(w) * h, 255), covered(size_t(w) * h, 1);
  mask[size_t(2) * w + 3] = 127;  // not > 127
  mask[size_t(2) * w + 4] = 128;  // > 127
  covered[size_t(3) * w + 5] = 0;
  const std::vector<uint8_t> om = seamless_region(w, h, mask, covered);
  ASSERT_EQ(om.size(), size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
      const bool expect = !border && !(x == 3 && y == 2) && !(x == 5 && y == 3);
      EXPECT_EQ(om[size_t(y) * w + x], expect ? 1 : 0) << x << "," << y;
    }
  EXPECT_THROW(seamless_region(w, h, std::vector<uint8_t>(3), covered), std::invalid_argument);
}

TEST(PoissonCpu, ReferenceSatisfiesDiscreteEquation) {
  const int w = 241, h = 201;
  std::mt19937 rng(1);
  const Rgba8Image frame = textured_image(w, h, rng);
  const Rgba8Image guide = textured_image(w, h, rng);
  // A mouth ellipse, a second component touching the inner border ring
  // (x = 1 and y = 1), and an isolated pixel.
  std::vector<uint8_t> om = ellipse(w, h, 120, 100, 75, 35);
  for (int y = 1; y < 20; ++y)
    for (int x = 1; x < 30; ++x) om[size_t(y) * w + x] = 1;
  om[size_t(190) * w + 200] = 1;
  const PoissonSolution s = poisson_solve_reference(frame, guide, om);
  ASSERT_EQ(s.width, w);
  ASSERT_EQ(s.height, h);
  ASSERT_EQ(s.rgb.size(), size_t(w) * h * 3);
  EXPECT_LT(poisson_residual_max(frame, guide, om, s), 1e-6);
  // Check the equation again here, independently of poisson_residual_max.
  double worst = 0;
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const size_t p = size_t(y) * w + x;
      if (!om[p]) continue;
      const int nx[4] = {x - 1, x + 1, x, x};
      const int ny[4] = {y, y, y - 1, y + 1};
      for (int c = 0; c < 3; ++c) {
        double r = 4 * s.rgb[p * 3 + c];
        for (int k = 0; k < 4; ++k) {
          const size_t q = size_t(ny[k]) * w + nx[k];
          const double fq = om[q] ? s.rgb[q * 3 + c] : double(frame.px[q * 4 + c]);
          r -= fq;
          r -= double(guide.px[p * 4 + c]) - double(guide.px[q * 4 + c]);
        }
        worst = std::max(worst, std::fabs(r));
      }
    }
  EXPECT_LT(worst, 1e-6);
  // Outside Omega the solution is the frame, exactly.
  for (size_t p = 0; p < size_t(w) * h; ++p)
    if (!om[p]) {
      for (int c = 0; c < 3; ++c) ASSERT_EQ(s.rgb[p * 3 + c], double(frame.px[p * 4 + c]));
    }
  // Isolated pixel: f_p = (sum_q f*_q + 4 g_p - sum_q g_q) / 4.
  {
    const int x = 200, y = 190;
    for (int c = 0; c < 3; ++c) {
      double v = 4.0 * guide.at(x, y)[c];
      const int nx[4] = {x - 1, x + 1, x, x};
      const int ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) v += double(frame.at(nx[k], ny[k])[c]) - double(guide.at(nx[k], ny[k])[c]);
      EXPECT_NEAR(s.rgb[(size_t(y) * w + x) * 3 + c], v / 4.0, 1e-9);
    }
  }
}

TEST(PoissonCpu, GuideEqualsFrameGivesFrame) {
  const int w = 90, h = 70;
  std::mt19937 rng(2);
  const Rgba8Image frame = textured_image(w, h, rng);
  const std::vector<uint8_t> om = ellipse(w, h, 45, 35, 40, 30);
  const PoissonSolution s = poisson_solve_reference(frame, frame, om);
  for (size_t p = 0; p < size_t(w) * h; ++p)
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.rgb[p * 3 + c], frame.px[p * 4 + c], 1e-9);
  EXPECT_EQ(poisson_to_image(s, frame).px, frame.px);
  int iters = -1;
  const PoissonSolution j = poisson_solve_jacobi_cpu(frame, frame, om, 100, 1e-6, &iters);
  EXPECT_EQ(iters, 1);  // starts at f = g = f*: the first update changes nothing
  EXPECT_EQ(poisson_to_image(j, frame).px, frame.px);
}

TEST(PoissonCpu, ConstantOffsetGuideGivesFrame) {
  // Only the guide's gradients matter and the boundary values are the frame's:
  // g = f* + 40 on Omega and its neighbours gives f = f*.
  const int w = 120, h = 90;
  std::mt19937 rng(3);
  const Rgba8Image frame = textured_image(w, h, rng, 0, 215);
  const std::vector<uint8_t> om = ellipse(w, h, 60, 45, 50, 30);
  // Offset on the whole image, and offset only on Omega dilated by one pixel.
  for (int variant = 0; variant < 2; ++variant) {
    Rgba8Image guide = frame;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        bool near = variant == 0;
        for (int dy = -1; dy <= 1 && !near; ++dy)
          for (int dx = -1; dx <= 1 && !near; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (std::abs(dx) + std::abs(dy) <= 1 && xx >= 0 && yy >= 0 && xx < w && yy < h &&
                om[size_t(yy) * w + xx])
              near = true;
          }
        if (near)
          for (int c = 0; c < 3; ++c) guide.at(x, y)[c] = uint8_t(frame.at(x, y)[c] + 40);
      }
    const PoissonSolution s = poisson_solve_reference(frame, guide, om);
    for (size_t p = 0; p < size_t(w) * h; ++p)
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.rgb[p * 3 + c], frame.px[p * 4 + c], 1e-8) << variant;
    EXPECT_EQ(poisson_to_image(s, frame).px, frame.px);
  }
}

TEST(PoissonCpu, JacobiReachesReference) {
  // The size of the mouth database frame and a mouth-shaped Omega.
  const int w = 241, h = 201;
  std::mt19937 rng(4);
  const Rgba8Image frame = textured_image(w, h, rng);
  const Rgba8Image guide = textured_image(w, h, rng);
  const std::vector<uint8_t> om = ellipse(w, h, 120, 100, 75, 35);
  const PoissonSolution ref = poisson_solve_reference(frame, guide, om);
  // Stopping rule: max |update| < 2e-4 levels (docs/seamless.md).
  for (JacobiStart st : {JacobiStart::kGuide, JacobiStart::kFrame, JacobiStart::kBoundaryMean}) {
    int iters = 0;
    const PoissonSolution jac = poisson_solve_jacobi_cpu(frame, guide, om, 30000, 2e-4, &iters, st);
    const PoissonDiff d = poisson_compare(jac, ref, om);
    EXPECT_LT(iters, 30000) << int(st);
    EXPECT_LE(d.mean_abs, 0.5) << int(st) << " iters " << iters;
    EXPECT_LE(d.max_abs, 2.0) << int(st) << " iters " << iters;
    for (size_t p = 0; p < size_t(w) * h; ++p)
      if (!om[p]) {
        for (int c = 0; c < 3; ++c) ASSERT_EQ(jac.rgb[p * 3 + c], double(frame.px[p * 4 + c]));
      }
  }
  // A fixed number of iterations, tol <= 0: exactly that many.
  int iters = 0;
  poisson_solve_jacobi_cpu(frame, guide, om, 7, 0.0, &iters);
  EXPECT_EQ(iters, 7);
}

TEST(PoissonCpu, MultipleComponentsAreIndependent) {
  const int w = 100, h = 60;
  std::mt19937 rng(5);
  const Rgba8Image frame = textured_image(w, h, rng);
  const Rgba8Image guide = textured_image(w, h, rng);
  const std::vector<uint8_t> a = ellipse(w, h, 25, 30, 20, 20);
  // a spans x 5..45; b spans x 50..94 plus a bar at x 47..49: the two
  // components are separated by the single frame column x = 46.
  std::vector<uint8_t> b = ellipse(w, h, 72, 30, 22, 15);
  for (int y = 15; y < 45; ++y)
    for (int x = 47; x < 50; ++x) b[size_t(y) * w + x] = 1;
  std::vector<uint8_t> ab(size_t(w) * h);
  for (size_t p = 0; p < ab.size(); ++p) ab[p] = (a[p] || b[p]) ? 1 : 0;
  ASSERT_EQ(count(ab), count(a) + count(b));
  const PoissonSolution sab = poisson_solve_reference(frame, guide, ab);
  const PoissonSolution sa = poisson_solve_reference(frame, guide, a);
  const PoissonSolution sb = poisson_solve_reference(frame, guide, b);
  EXPECT_LT(poisson_residual_max(frame, guide, ab, sab), 1e-6);
  for (size_t p = 0; p < ab.size(); ++p)
    for (int c = 0; c < 3; ++c) {
      if (a[p]) {
        ASSERT_NEAR(sab.rgb[p * 3 + c], sa.rgb[p * 3 + c], 1e-9);
      }
      if (b[p]) {
        ASSERT_NEAR(sab.rgb[p * 3 + c], sb.rgb[p * 3 + c], 1e-9);
      }
    }
  const PoissonSolution j = poisson_solve_jacobi_cpu(frame, guide, ab, 20000, 1e-4);
  const PoissonDiff d = poisson_compare(j, sab, ab);
  EXPECT_LE(d.mean_abs, 0.5);
  EXPECT_LE(d.max_abs, 2.0);
}

TEST(PoissonCpu, EmptyOmegaGivesFrame) {
  const int w = 30, h = 20;
  std::mt19937 rng(6);
  const Rgba8Image frame = textured_image(w, h, rng);
  const Rgba8Image guide = textured_image(w, h, rng);
  const std::vector<uint8_t> om(size_t(w) * h, 0);
  const PoissonSolution s = poisson_solve_reference(frame, guide, om);
  EXPECT_EQ(poisson_to_image(s, frame).px, frame.px);
  int iters = -1;
  const PoissonSolution j = poisson_solve_jacobi_cpu(frame, guide, om, 100, 1e-3, &iters);
  EXPECT_EQ(iters, 0);
  EXPECT_EQ(poisson_to_image(j, frame).px, frame.px);
  EXPECT_EQ(poisson_residual_max(frame, guide, om, s), 0.0);
  const PoissonDiff d = poisson_compare(s, j, om);
  EXPECT_EQ(d.mean_abs, 0.0);
  EXPECT_EQ(d.max_abs, 0.0);
  // A 1 x 1 or 2 x 2 image has no interior: only an empty Omega is valid.
  const Rgba8Image tiny(2, 2);
  EXPECT_EQ(poisson_solve_reference(tiny, tiny, std::vector<uint8_t>(4, 0)).rgb.size(), size_t(12));
}

TEST(PoissonCpu, RejectsBadArguments) {
  const int w = 10, h = 8;
  const Rgba8Image frame(w, h), guide(w, h), other(w + 1, h);
  std::vector<uint8_t> om(size_t(w) * h, 0);
  EXPECT_THROW(poisson_solve_reference(frame, other, om), std::invalid_argument);
  EXPECT_THROW(poisson_solve_reference(frame, guide, std::vector<uint8_t>(5, 0)), std::invalid_argument);
  om[0 * w + 4] = 1;  // on the outer border
  EXPECT_THROW(poisson_solve_reference(frame, guide, om), std::invalid_argument);
  EXPECT_THROW(poisson_solve_jacobi_cpu(frame, guide, om, 10, 0.1), std::invalid_argument);
}

TEST(PoissonCpu, ToImageRoundsAndClamps) {
  const int w = 3, h = 3;
  Rgba8Image frame(w, h);
  for (size_t i = 0; i < frame.px.size(); ++i) frame.px[i] = uint8_t(i * 11);
  PoissonSolution s;
  s.width = w;
  s.height = h;
  s.rgb.assign(size_t(w) * h * 3, 0.0);
  const double vals[9] = {-3.0, 255.7, 12.5, 12.49, 0.5, 254.5, 1e9, -0.4, 100.0};
  for (int i = 0; i < 9; ++i) s.rgb[i] = vals[i];
  const Rgba8Image out = poisson_to_image(s, frame);
  const int expect[9] = {0, 255, 13, 12, 1, 255, 255, 0, 100};
  for (int i = 0; i < 9; ++i) EXPECT_EQ(out.px[size_t(i / 3) * 4 + i % 3], expect[i]) << i;
  for (int p = 0; p < w * h; ++p) EXPECT_EQ(out.px[size_t(p) * 4 + 3], frame.px[size_t(p) * 4 + 3]);
}

// The agreement band (issue 14, seamless_region_agree): Omega grows from the
// mask through covered pixels where frame and guide differ by more than the
// tolerance, and stops where they agree, at the coverage's edge or at the
// border. Awkward size, fixed seeds.
TEST(PoissonRegion, AgreementBandStopsWhereFrameAndGuideAgree) {
  const int w = 67, h = 43;
  Rgba8Image frame(w, h), guide(w, h);
  frame.px = im::test::random_rgba(size_t(w) * h, 71);
  guide.px = frame.px;
  const std::vector<uint8_t> mask = im::test::ellipse_mask(w, h, 30.5, 20.5, 12, 8, 255);
  std::vector<uint8_t> covered(size_t(w) * h, 0);
  for (int y = 4; y < 38; ++y)
    for (int x = 6; x < 60; ++x) covered[size_t(y) * w + x] = 1;
  // The guide differs from the frame by 40 levels on a ring 3 pixels wide
  // round the ellipse and on a strip reaching the coverage's right edge; by
  // 10 levels elsewhere.
  const std::vector<uint8_t> ring = im::test::ellipse_mask(w, h, 30.5, 20.5, 15, 11, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t p = size_t(y) * w + x;
      const bool strip = y >= 19 && y <= 21 && x >= 30;
      const int d = (ring[p] || strip) ? 40 : 10;
      for (int c = 0; c < 3; ++c) {
        const int v = frame.px[p * 4 + c];
        guide.px[p * 4 + c] = uint8_t(v + d <= 255 ? v + d : v - d);
      }
    }
  const std::vector<uint8_t> omega = seamless_region(w, h, mask, covered);
  for (int tol : {0, 9, 10, 39, 40, 255}) {
    SCOPED_TRACE("tol " + std::to_string(tol));
    const std::vector<uint8_t> grown = seamless_region_agree(frame, guide, omega, covered, tol);
    auto mismatch = [&](size_t p) {
      int m = 0;
      for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(int(frame.px[p * 4 + c]) - int(guide.px[p * 4 + c])));
      return m;
    };
    size_t added = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t p = size_t(y) * w + x;
        if (omega[p]) {
          ASSERT_TRUE(grown[p]);  // Omega only grows
          continue;
        }
        if (grown[p]) {
          ++added;
          ASSERT_TRUE(covered[p]);
          ASSERT_GT(mismatch(p), tol);
          ASSERT_FALSE(x == 0 || y == 0 || x == w - 1 || y == h - 1);
          continue;
        }
        // Just outside the grown region: agrees, uncovered or on the border.
        bool next_to = false;
        for (auto [dx, dy] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
          const int u = x + dx, v = y + dy;
          if (u >= 0 && v >= 0 && u < w && v < h && grown[size_t(v) * w + u]) next_to = true;
        }
        if (next_to) {
          ASSERT_TRUE(mismatch(p) <= tol || !covered[p] || x == 0 || y == 0 || x == w - 1 || y == h - 1)
              << "(" << x << "," << y << ")";
        }
      }
    if (tol >= 40) {
      EXPECT_EQ(added, 0u);
    }
    if (tol >= 10 && tol < 40) {
      // The ring and the strip joined (to the coverage's edge), nothing else.
      EXPECT_GT(added, 100u);
      EXPECT_TRUE(grown[size_t(20) * w + 58]);  // the strip's end, inside the coverage
      EXPECT_FALSE(grown[size_t(5) * w + 8]);   // the 10-level corner stays out
    }
    if (tol < 10) {
      // Everything covered and reachable joins.
      size_t cov = 0;
      for (int y = 1; y < h - 1; ++y)
        for (int x = 1; x < w - 1; ++x) cov += covered[size_t(y) * w + x] != 0;
      size_t in = 0;
      for (uint8_t v : grown) in += v != 0;
      EXPECT_EQ(in, cov);
    }
  }
}
