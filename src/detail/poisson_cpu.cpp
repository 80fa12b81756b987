// CPU solvers of the seamless transition (see detail/poisson.h).
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/grid.h"
#include "detail/poisson.h"

namespace im {

namespace {

constexpr int kDx[4] = {-1, 1, 0, 0};
constexpr int kDy[4] = {0, 0, -1, 1};

void check_inputs(const char* fn, const Rgba8Image& frame, const Rgba8Image& guide,
                  const std::vector<uint8_t>& omega) {
  const int w = frame.width, h = frame.height;
  const size_t n = size_t(w) * size_t(h);
  if (frame.px.size() != n * 4 || guide.px.size() != size_t(guide.width) * size_t(guide.height) * 4)
    throw std::invalid_argument(std::string(fn) + ": image pixel buffer does not match its size");
  if (guide.width != w || guide.height != h)
    throw std::invalid_argument(std::string(fn) + ": guide is " + std::to_string(guide.width) + "x" +
                                std::to_string(guide.height) + ", frame is " + std::to_string(w) + "x" +
                                std::to_string(h));
  if (omega.size() != n)
    throw std::invalid_argument(std::string(fn) + ": omega has " + std::to_string(omega.size()) +
                                " bytes, expected " + std::to_string(n));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (omega[size_t(y) * w + x] && (x == 0 || y == 0 || x == w - 1 || y == h - 1))
        throw std::invalid_argument(std::string(fn) + ": omega contains the border pixel (" +
                                    std::to_string(x) + "," + std::to_string(y) + ")");
}


}  // namespace

PoissonSolution poisson_frame_solution(const Rgba8Image& frame) {
  PoissonSolution s;
  s.width = frame.width;
  s.height = frame.height;
  const size_t n = size_t(frame.width) * size_t(frame.height);
  s.rgb.resize(n * 3);
  for (size_t p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c) s.rgb[p * 3 + c] = frame.px[p * 4 + c];
  return s;
}

std::vector<uint8_t> seamless_region(int w, int h, const std::vector<uint8_t>& mask,
                                     const std::vector<uint8_t>& covered) {
  if (w < 0 || h < 0) throw std::invalid_argument("seamless_region: negative size");
  const size_t n = size_t(w) * size_t(h);
  if (mask.size() != n || covered.size() != n)
    throw std::invalid_argument("seamless_region: mask has " + std::to_string(mask.size()) +
                                " bytes and covered " + std::to_string(covered.size()) + ", expected " +
                                std::to_string(n));
  std::vector<uint8_t> omega(n, 0);
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const size_t p = size_t(y) * w + x;
      omega[p] = (mask[p] > kMaskThreshold && covered[p] != 0) ? 1 : 0;
    }
  return omega;
}

std::vector<uint8_t> seamless_region_band(int w, int h, const std::vector<uint8_t>& mask,
                                          const std::vector<uint8_t>& covered, int band) {
  if (band == 0 || mask.size() != size_t(w) * size_t(h) || w <= 0 || h <= 0)
    return seamless_region(w, h, mask, covered);
  std::vector<uint8_t> m(mask.size());
  for (size_t i = 0; i < m.size(); ++i) m[i] = mask[i] > kMaskThreshold ? 1 : 0;
  const uint8_t grow = band > 0 ? 1 : 0;  // a step sets a pixel to `grow` when a neighbour has it
  for (int it = 0; it < std::abs(band); ++it) {
    std::vector<uint8_t> next = m;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t p = size_t(y) * w + x;
        if (m[p] == grow) continue;
        for (int dy = -1; dy <= 1 && next[p] != grow; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int u = x + dx, v = y + dy;
            if (u >= 0 && v >= 0 && u < w && v < h && m[size_t(v) * w + u] == grow) {
              next[p] = grow;
              break;
            }
          }
      }
    m = std::move(next);
  }
  for (uint8_t& v : m) v = v ? 255 : 0;
  return seamless_region(w, h, m, covered);
}

std::vector<uint8_t> seamless_region_agree(const Rgba8Image& frame, const Rgba8Image& guide,
                                           const std::vector<uint8_t>& omega, const std::vector<uint8_t>& covered,
                                           int tol) {
  check_inputs("seamless_region_agree", frame, guide, omega);
  const int w = frame.width, h = frame.height;
  if (covered.size() != omega.size()) throw std::invalid_argument("seamless_region_agree: covered is not the frame's size");
  std::vector<uint8_t> out = omega;
  auto disagrees = [&](size_t p) {
    for (int c = 0; c < 3; ++c)
      if (std::abs(int(frame.px[p * 4 + c]) - int(guide.px[p * 4 + c])) > tol) return true;
    return false;
  };
  // Breadth first from Omega's pixels; a pixel joins once.
  std::vector<size_t> todo;
  for (size_t p = 0; p < out.size(); ++p)
    if (out[p]) todo.push_back(p);
  while (!todo.empty()) {
    std::vector<size_t> next;
    for (const size_t p : todo) {
      const int x = int(p % size_t(w)), y = int(p / size_t(w));
      for (int k = 0; k < 4; ++k) {
        const int u = x + kDx[k], v = y + kDy[k];
        if (u < 1 || v < 1 || u > w - 2 || v > h - 2) continue;
        const size_t q = size_t(v) * w + u;
        if (out[q] || !covered[q] || !disagrees(q)) continue;
        out[q] = 1;
        next.push_back(q);
      }
    }
    todo = std::move(next);
  }
  return out;
}

PoissonSolution poisson_solve_reference(const Rgba8Image& frame, const Rgba8Image& guide,
                                        const std::vector<uint8_t>& omega) {
  check_inputs("poisson_solve_reference", frame, guide, omega);
  const int w = frame.width, h = frame.height;
  const size_t n = size_t(w) * size_t(h);
  PoissonSolution sol = poisson_frame_solution(frame);

  // Unknown numbering: Omega pixels in row-major order.
  std::vector<int> idx(n, -1);
  int m = 0;
  for (size_t p = 0; p < n; ++p)
    if (omega[p]) idx[p] = m++;
  if (m == 0) return sol;

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(m) * 5);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(m, 3);
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const size_t p = size_t(y) * w + x;
      const int i = idx[p];
      if (i < 0) continue;
      trip.emplace_back(i, i, 4.0);
      const uint8_t* gp = guide.px.data() + p * 4;
      for (int k = 0; k < 4; ++k) {
        const size_t q = size_t(y + kDy[k]) * w + size_t(x + kDx[k]);
        const uint8_t* gq = guide.px.data() + q * 4;
        for (int c = 0; c < 3; ++c) b(i, c) += double(gp[c]) - double(gq[c]);
        if (idx[q] >= 0) {
          trip.emplace_back(i, idx[q], -1.0);
        } else {
          for (int c = 0; c < 3; ++c) b(i, c) += double(frame.px[q * 4 + c]);
        }
      }
    }
  Eigen::SparseMatrix<double> A(m, m);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
  if (ldlt.info() != Eigen::Success)
    throw std::runtime_error("poisson_solve_reference: factorisation failed");
  const Eigen::MatrixXd f = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success) throw std::runtime_error("poisson_solve_reference: solve failed");
  for (size_t p = 0; p < n; ++p)
    if (idx[p] >= 0)
      for (int c = 0; c < 3; ++c) sol.rgb[p * 3 + c] = f(idx[p], c);
  return sol;
}

Rgba8Image poisson_to_image(const PoissonSolution& sol, const Rgba8Image& frame) {
  if (sol.width != frame.width || sol.height != frame.height ||
      sol.rgb.size() != size_t(sol.width) * size_t(sol.height) * 3 ||
      frame.px.size() != size_t(frame.width) * size_t(frame.height) * 4)
    throw std::invalid_argument("poisson_to_image: solution and frame sizes differ");
  Rgba8Image out(frame.width, frame.height);
  const size_t n = size_t(frame.width) * size_t(frame.height);
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c) {
      const double v = std::clamp(sol.rgb[p * 3 + c], 0.0, 255.0);
      out.px[p * 4 + c] = uint8_t(std::lround(v));
    }
    out.px[p * 4 + 3] = frame.px[p * 4 + 3];
  }
  return out;
}

Rgba8Image poisson_luma_to_image(const PoissonSolution& sol, const Rgba8Image& frame, const Rgba8Image& guide,
                                 const std::vector<uint8_t>& omega) {
  Rgba8Image out = poisson_to_image(sol, frame);
  const size_t n = size_t(frame.width) * size_t(frame.height);
  if (guide.px.size() != n * 4 || omega.size() != n)
    throw std::invalid_argument("poisson_luma_to_image: guide, omega and frame sizes differ");
  for (size_t p = 0; p < n; ++p) {
    if (!omega[p]) continue;
    double hy = 0;
    const double w[3] = {0.299, 0.587, 0.114};
    for (int c = 0; c < 3; ++c) hy += w[c] * (sol.rgb[p * 3 + c] - double(guide.px[p * 4 + c]));
    for (int c = 0; c < 3; ++c)
      out.px[p * 4 + c] = uint8_t(std::lround(std::clamp(double(guide.px[p * 4 + c]) + hy, 0.0, 255.0)));
  }
  return out;
}

PoissonSolution poisson_solve_jacobi_cpu(const Rgba8Image& frame, const Rgba8Image& guide,
                                         const std::vector<uint8_t>& omega, int max_iters, double tol,
                                         int* iters_done, JacobiStart start) {
  check_inputs("poisson_solve_jacobi_cpu", frame, guide, omega);
  if (iters_done) *iters_done = 0;
  const int w = frame.width, h = frame.height;
  const size_t n = size_t(w) * size_t(h);

  std::vector<uint32_t> cells;  // Omega pixels, row-major
  for (size_t p = 0; p < n; ++p)
    if (omega[p]) cells.push_back(uint32_t(p));
  PoissonSolution sol = poisson_frame_solution(frame);
  if (cells.empty()) return sol;

  // h = f - g on the whole image, 3 floats a pixel; outside Omega fixed at f* - g.
  std::vector<float> cur(n * 3), nxt;
  for (size_t p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c)
      cur[p * 3 + c] = float(int(frame.px[p * 4 + c]) - int(guide.px[p * 4 + c]));

  float init[3] = {0, 0, 0};
  if (start == JacobiStart::kBoundaryMean) {
    double sum[3] = {0, 0, 0};
    size_t cnt = 0;
    for (uint32_t p : cells) {
      const int x = int(p % size_t(w)), y = int(p / size_t(w));
      for (int k = 0; k < 4; ++k) {
        const size_t q = size_t(y + kDy[k]) * w + size_t(x + kDx[k]);
        if (omega[q]) continue;
        for (int c = 0; c < 3; ++c) sum[c] += cur[q * 3 + c];
        ++cnt;
      }
    }
    for (int c = 0; c < 3; ++c) init[c] = float(sum[c] / double(cnt));  // cnt > 0: Omega has a boundary
  }
  if (start != JacobiStart::kFrame)
    for (uint32_t p : cells)
      for (int c = 0; c < 3; ++c) cur[size_t(p) * 3 + c] = init[c];
  nxt = cur;

  const size_t row = size_t(w) * 3;
  int k = 0;
  for (; k < max_iters;) {
    float delta = 0;
    for (uint32_t p : cells) {
      const size_t o = size_t(p) * 3;
      for (int c = 0; c < 3; ++c) {
        const float v =
            ((cur[o - 3 + c] + cur[o + 3 + c]) + (cur[o - row + c] + cur[o + row + c])) * 0.25f;
        delta = std::max(delta, std::fabs(v - cur[o + c]));
        nxt[o + c] = v;
      }
    }
    cur.swap(nxt);
    ++k;
    if (double(delta) < tol) break;
  }
  if (iters_done) *iters_done = k;

  for (uint32_t p : cells)
    for (int c = 0; c < 3; ++c)
      sol.rgb[size_t(p) * 3 + c] = double(guide.px[size_t(p) * 4 + c]) + double(cur[size_t(p) * 3 + c]);
  return sol;
}

double poisson_residual_max(const Rgba8Image& frame, const Rgba8Image& guide,
                            const std::vector<uint8_t>& omega, const PoissonSolution& sol) {
  check_inputs("poisson_residual_max", frame, guide, omega);
  const int w = frame.width, h = frame.height;
  if (sol.width != w || sol.height != h || sol.rgb.size() != size_t(w) * size_t(h) * 3)
    throw std::invalid_argument("poisson_residual_max: solution size differs from the frame");
  double worst = 0;
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const size_t p = size_t(y) * w + x;
      if (!omega[p]) continue;
      for (int c = 0; c < 3; ++c) {
        double lhs = 4.0 * sol.rgb[p * 3 + c], rhs = 0;
        for (int k = 0; k < 4; ++k) {
          const size_t q = size_t(y + kDy[k]) * w + size_t(x + kDx[k]);
          if (omega[q]) lhs -= sol.rgb[q * 3 + c];
          else rhs += frame.px[q * 4 + c];
          rhs += double(guide.px[p * 4 + c]) - double(guide.px[q * 4 + c]);
        }
        worst = std::max(worst, std::fabs(lhs - rhs));
      }
    }
  return worst;
}

PoissonDiff poisson_compare(const PoissonSolution& a, const PoissonSolution& b,
                            const std::vector<uint8_t>& omega) {
  const size_t n = size_t(a.width) * size_t(a.height);
  if (a.width != b.width || a.height != b.height || a.rgb.size() != n * 3 || b.rgb.size() != n * 3 ||
      omega.size() != n)
    throw std::invalid_argument("poisson_compare: sizes differ");
  PoissonDiff d;
  double sum = 0;
  size_t cnt = 0;
  for (size_t p = 0; p < n; ++p) {
    if (!omega[p]) continue;
    for (int c = 0; c < 3; ++c) {
      const double e = std::fabs(a.rgb[p * 3 + c] - b.rgb[p * 3 + c]);
      sum += e;
      d.max_abs = std::max(d.max_abs, e);
      ++cnt;
    }
  }
  d.mean_abs = cnt ? sum / double(cnt) : 0.0;
  return d;
}

}  // namespace im
