// Seamless transition (method.md, paper 6.2): Poisson image editing (Perez,
// Gangnet, Blake 2003), 4-neighbour discretisation, per colour channel R, G, B.
//
// Notation. f* = the original input frame (RGBA8), g = the guide (the blended,
// synthesised image, RGBA8, same size), Omega = a set of pixels none of which
// lies on the image's outer border (so each has its 4 neighbours N_p inside the
// image). The unknown f is defined on Omega; outside Omega f = f*.
//
// The discrete problem (Perez eq. 7 with v_pq = g_p - g_q), for p in Omega:
//
//   4 f_p - sum_{q in N_p, q in Omega} f_q
//       = sum_{q in N_p, q not in Omega} f*_q + sum_{q in N_p} (g_p - g_q).     (P)
//
// The matrix (4 on the diagonal, -1 between 4-neighbours in Omega) is
// symmetric, strictly or irreducibly diagonally dominant on every connected
// component of Omega (each component touches a pixel outside it), hence SPD:
// the solution exists and is unique, for any number of components.
//
// Equivalent form used by the fast solvers. Put f = g + h. Since
// 4 g_p - sum_{q in N_p} g_q = sum_{q in N_p} (g_p - g_q), (P) becomes
//
//   4 h_p - sum_{q in N_p, q in Omega} h_q = sum_{q in N_p, q not in Omega} (f*_q - g_q),
//
// i.e. h is the discrete-harmonic function on Omega whose values just outside
// Omega are h_q = f*_q - g_q (a membrane interpolation of the seam mismatch).
// Only gradients of g matter: g and g + c (c constant on a neighbourhood of
// Omega's closure) give the same f.
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"

namespace im {

// Omega for the pipeline: pixels with mask > 127 (kMaskThreshold) AND covered
// by a searched patch (covered != 0, the mask blend_patches_cpu returns) AND not
// on the image's outer border (x in [1, w-2], y in [1, h-2]). `mask` and
// `covered` are w*h bytes, row-major. Output: w*h bytes, 1 inside, 0 outside.
// Throws std::invalid_argument when a size does not match.
std::vector<uint8_t> seamless_region(int w, int h, const std::vector<uint8_t>& mask,
                                     const std::vector<uint8_t>& covered);

// A solution of (P): f values in double, row-major, 3 per pixel (R, G, B).
// Outside Omega rgb is the frame's value (exactly, as a double).
struct PoissonSolution {
  int width = 0, height = 0;
  std::vector<double> rgb;  // width * height * 3
};

// Double-precision direct solve of (P): one sparse Cholesky (Eigen
// SimplicialLDLT) on the Omega unknowns, three right-hand sides. `omega` is
// w*h bytes, nonzero = inside; an empty Omega gives back the frame. Throws
// std::invalid_argument when sizes differ or Omega touches the outer border.
// The same with Omega's boundary moved: the mask grown (band > 0) or shrunk
// (band < 0) by |band| pixels (3x3 steps, a square) before it meets the
// patches' coverage (DetailOptions::poisson_band). band 0: seamless_region.
std::vector<uint8_t> seamless_region_band(int w, int h, const std::vector<uint8_t>& mask,
                                          const std::vector<uint8_t>& covered, int band);

// Omega grown to where the frame and the patches agree (DetailOptions::
// poisson_agree = tol >= 0): from `omega`, every pixel q not in it, covered,
// not on the image's border, with a 4-neighbour in it and max over R, G, B of
// |frame_q - guide_q| > tol joins it; repeated until every pixel just outside
// agrees within tol, is uncovered (where the guide is the frame: mismatch 0)
// or lies on the border. So the seam mismatch the Poisson step spreads is at
// most tol, except on the border. Sizes as seamless_region.
std::vector<uint8_t> seamless_region_agree(const Rgba8Image& frame, const Rgba8Image& guide,
                                           const std::vector<uint8_t>& omega, const std::vector<uint8_t>& covered,
                                           int tol);

PoissonSolution poisson_solve_reference(const Rgba8Image& frame, const Rgba8Image& guide,
                                        const std::vector<uint8_t>& omega);

// The frame as a PoissonSolution (f = f* everywhere): where solvers start
// from and what they return outside Omega.
PoissonSolution poisson_frame_solution(const Rgba8Image& frame);

// Rounds each value to nearest (halves away from zero), clamps to 0..255;
// alpha is taken from `frame`. Outside Omega this is the frame, bit for bit.
Rgba8Image poisson_to_image(const PoissonSolution& sol, const Rgba8Image& frame);
// The same with the correction on luminance only (DetailOptions::
// luma_poisson): in Omega, round(clamp(g_c + hY, 0, 255)) with hY = 0.299 h_r
// + 0.587 h_g + 0.114 h_b, h = sol - guide; the frame elsewhere.
Rgba8Image poisson_luma_to_image(const PoissonSolution& sol, const Rgba8Image& frame, const Rgba8Image& guide,
                                 const std::vector<uint8_t>& omega);

// Where the Jacobi iteration starts, inside Omega (outside it f = f* always).
enum class JacobiStart {
  kGuide,          // f = g            (h = 0)
  kFrame,          // f = f*           (h = f* - g)
  kBoundaryMean,   // f = g + c, c per channel = mean of (f*_q - g_q) over the
                   // pairs (p in Omega, q in N_p not in Omega), in double: the
                   // seam mismatch's mean. It removes much of the slow,
                   // low-frequency error for one reduction; the default
                   // (fewest iterations in docs/seamless.md)
};

// The baseline iterative solver that a GPU solver mirrors. Plain Jacobi on the
// h form above, in float (32-bit) arithmetic:
//   h_p^{k+1} = (sum_{q in N_p} h_q^k) / 4   for p in Omega,
//   h_q = f*_q - g_q (fixed)                  for q not in Omega,
// evaluated as ((h_left + h_right) + (h_up + h_down)) * 0.25f, all pixels of
// iteration k+1 from those of k (two buffers), h stored per pixel as 3 floats,
// and f = g + h at the end (the same iterates as Jacobi on (P) in exact
// arithmetic; the h form keeps float rounding small because |h| << |f|).
// Stopping rule, checked after every iteration k = 1, 2, ...:
//   delta_k = max over p in Omega and channels R, G, B of |h_p^k - h_p^{k-1}|
//   (in levels of 0..255); stop when delta_k < tol, or when k == max_iters.
// tol <= 0 runs exactly max_iters iterations. *iters_done (optional) receives
// the number of iterations performed (0 for an empty Omega or max_iters <= 0).
// Note: delta_k is far smaller than the remaining error (about 1 / (1 - rho)
// times, rho the iteration's spectral radius): on a 150 x 70 ellipse, tol = 1e-3
// stopped with a max error of 1.1 to 1.5 levels. docs/seamless.md gives the tol
// and iteration counts that reach the reference within 0.5 mean / 2 max levels.
// Same argument checks as poisson_solve_reference.
PoissonSolution poisson_solve_jacobi_cpu(const Rgba8Image& frame, const Rgba8Image& guide,
                                         const std::vector<uint8_t>& omega, int max_iters, double tol,
                                         int* iters_done = nullptr,
                                         JacobiStart start = JacobiStart::kBoundaryMean);

// Max over p in Omega and channels of |left side - right side| of (P) for the
// solution `sol` (double). About 1e-12 for the reference solve on 241 x 201.
double poisson_residual_max(const Rgba8Image& frame, const Rgba8Image& guide,
                            const std::vector<uint8_t>& omega, const PoissonSolution& sol);

// Mean and max of |a - b| over p in Omega and channels R, G, B (levels).
// Both 0 for an empty Omega.
struct PoissonDiff {
  double mean_abs = 0, max_abs = 0;
};
PoissonDiff poisson_compare(const PoissonSolution& a, const PoissonSolution& b,
                            const std::vector<uint8_t>& omega);

}  // namespace im
