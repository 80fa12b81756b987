// The seamless-transition Poisson solve (detail/poisson.h, problem (P)) on
// Vulkan compute: geometric multigrid on the h form f = g + h (h harmonic in
// Omega, h_q = f*_q - g_q outside), float arithmetic.
//
// Method.
// - Level 0 is the bounding box of Omega grown by one pixel (the rest of the
//   image is never touched). h starts at the boundary mean (JacobiStart::
//   kBoundaryMean of poisson.h).
// - Coarse levels: cell (I, J) of level l+1 sits on cell (2I, 2J) of level l;
//   it is an unknown when one of the 3 x 3 level-l cells around (2I, 2J) is,
//   and it is not on the grid's edge. Prolongation P = bilinear (onto the
//   level-l unknowns only), restriction R = P^T (full weighting x 4), coarse
//   operators Galerkin A_{l+1} = P^T A_l P (9-point, computed on the host per
//   call; rows away from the boundary are the known interior row), so the
//   coarse problems see Omega's shape exactly; levels are added until one has
//   at most PV_COARSEST_MAX (64) unknowns, solved exactly with its dense
//   inverse (computed on the host).
// - One V-cycle, V(0,1) on level 0, is 3 dispatches:
//   1. poisson_coarse.comp, ONE workgroup: the whole coarse part (4-colour
//      Gauss-Seidel, coarse_pre sweeps before and coarse_post after the
//      correction on every coarse level, residuals, restrictions,
//      prolongations, the dense coarsest solve);
//   2. poisson_tile.comp: level 0, the bilinear coarse correction + one
//      red-black Gauss-Seidel sweep, fused tile by tile in registers
//      (8 x 8 tiles with a 2-cell halo; ping-pong between two buffers);
//   3. poisson_resid.comp: the level-0 residual (red cells only: black ones
//      are 0 after a black half-sweep) restricted to level 1 for the next
//      cycle. The first cycle's restricted residual is computed on the host.
//   With coarse (1, 1) a cycle cuts the error about 5x on the mouth region;
//   3 cycles (8 dispatches, one submit) solve the 241 x 201 photo cases to
//   0.1 levels mean, 0.45 max (coarse (2, 2): 0.02 / 0.1, about 30 % slower).
//
// Stopping rules (Rule):
// - kEstimate (default): let delta_k = max over Omega and R, G, B of
//   |h^k - h^{k-1}|, the change made by cycle k (in a V(0,1) cycle every cell
//   is written exactly once, so the tile kernel measures it exactly), and
//   rho_k = delta_k / delta_{k-1} the observed contraction. For an iteration
//   that contracts the error by rho per cycle the remaining error is
//   E_k = rho_k / (1 - rho_k) * delta_k. Stop after the first batch whose
//   last cycle k >= 3 has E_k < tol levels (tol = 0.5), or delta_k = 0.
//   This is an estimate, not a proof: from cycle 3 on the true max error was
//   0.9 to 1.4 times E_k on the photo and noise test cases (it runs slightly
//   low because rho creeps up); cycle 2's rho is not yet representative (it
//   under-estimated 3x), so the rule never stops before cycle 3.
// - kCertified: stop when B * max|r| <= tol, a proven bound on max |f -
//   f_exact|. r is the level-0 residual of the iterate (r_p = sum_{q in N_p}
//   h_q - 4 h_p over Omega, max over pixels and R, G, B), m the smaller side
//   of Omega's bounding box and B = (m + 1)^2 / 8: A_Omega^{-1} <= A_box^{-1}
//   entrywise (M-matrices), and u = x (m + 1 - x) / 2 along the short side
//   has A_box u >= 1, u >= 0, so ||A_Omega^{-1}||_inf <= max u <= B (exact
//   arithmetic; float rounding adds about 1e-4 levels). B is pessimistic
//   (~600 for the mouth ellipse): this rule needs about 3 more cycles.
// Either way the solver also stops after max_cycles cycles, or when the
// measured quantity stops falling (float rounding floor); converged = false
// then. Checking needs no readback per cycle: each cycle's max update (and,
// for kCertified, each batch's max|r|) goes to a slot of a small buffer (one
// atomicMax per subgroup); cycles are recorded in batches (first_batch, then
// as many as the observed contraction predicts), one submit per batch.
//
// Limits: Omega's bounding box (with the 1-pixel ring) at most 512 x 512
// cells, and the coarse levels small enough for one workgroup within
// lavapipe's 65,535 loop iterations per invocation (roughly 200,000 Omega
// pixels with coarse (1, 1); the whole 241 x 201 frame is far below):
// std::invalid_argument beyond. Not thread-safe: one VkPoisson per thread.
// Kernels are created once in the constructor (the first solve JIT-compiles
// them: 1.2 s on lavapipe with an empty Mesa shader cache, 0.1 s from it);
// device buffers are kept and grown.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/image.h"
#include "detail/poisson.h"

namespace im {
namespace vk {
class Buffer;
class Context;
class Recorder;
}  // namespace vk

struct VkPoissonOptions {
  enum class Rule { kEstimate, kCertified };
  Rule rule = Rule::kEstimate;
  // kEstimate: the error estimate E_k (levels) must be < tol; kCertified: the
  // bound B * max|r| on max |f - f_exact| (levels) must be <= tol. With
  // tol = 0.5 both target the 0.5 mean / 2 max criteria (kCertified proves
  // them). tol <= 0 runs exactly max_cycles cycles (one submit).
  double tol = 0.5;
  int max_cycles = 30;   // V-cycles at most (0..1000)
  int first_batch = 3;   // V-cycles recorded into the first submit (>= 1); kEstimate checks from cycle 3
  int coarse_pre = 1, coarse_post = 1;  // 4-colour Gauss-Seidel sweeps on coarse levels (0..4)
  bool profile = false;  // a timestamp before every dispatch: per-kernel GPU times in the stats
  // The correction on luminance only (DetailOptions::luma_poisson): the
  // solve is the same, the composed image takes hY in every channel.
  bool luma = false;
};

struct VkPoissonStats {
  int cycles = 0;              // V-cycles run
  int submits = 0;             // batches (queue submits)
  bool converged = false;      // the stopping rule was met (true for an empty Omega)
  double last_update = 0;      // delta_k: max |h^k - h^{k-1}| of the last cycle (levels)
  double error_estimate = -1;  // E_k (levels; -1 before cycle 2)
  double residual_max = -1;    // max |r| of the returned iterate (levels); -1: not computed (kEstimate)
  double error_bound = -1;     // B * residual_max: proven bound on max |f - f_exact|; -1: not computed
  double bound_factor = 0;     // B
  int unknowns = 0;            // |Omega|
  int levels = 0;              // grid levels incl. level 0 (0 for an empty Omega)
  double gpu_ms = 0;           // GPU time of all batches (timestamps)
  double setup_ms = 0;         // host: hierarchy, stencils, coarsest inverse, first residual, upload
  double wall_ms = 0;          // host wall time of the whole call
  // With VkPoissonOptions::profile: GPU ms of the level-0 residual/restriction
  // (poisson_resid), the coarse part (poisson_coarse) and the level-0
  // correction + smoothing (poisson_tile).
  double gpu_ms_resid = 0, gpu_ms_coarse = 0, gpu_ms_smooth = 0;
};

class VkPoisson {
 public:
  explicit VkPoisson(vk::Context& ctx);
  ~VkPoisson();
  VkPoisson(const VkPoisson&) = delete;
  VkPoisson& operator=(const VkPoisson&) = delete;

  // The seamless transition: f rounded to nearest (halves away from zero) and
  // clamped to 0..255 inside Omega, the frame elsewhere, alpha from the frame
  // (as poisson_to_image). `omega`: w*h bytes, nonzero = inside, not on the
  // image's border. Same argument checks as poisson_solve_reference
  // (std::invalid_argument).
  Rgba8Image solve(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
                   const VkPoissonOptions& opt = {}, VkPoissonStats* stats = nullptr);

  // solve() for a frame kept on the device (pipeline/frame_chain.h): the
  // same bytes, with `frame` and `guide` in device buffers in
  // composite/mouth_warp_vk.h's image layout (packed RGBA8, one uint a pixel,
  // row-major, width x height, STORAGE_BUFFER usage) and Omega on the host
  // (the plan, hierarchy and stencils depend on Omega only). What solve()
  // computes from the pixels on the host (h's start f* - g and its
  // boundary mean, level 1's first right side) is computed on the device
  // (shaders/poisson_init.comp; the boundary mean in integer arithmetic
  // that reproduces the host's double quotient, checked against it on the
  // sums read back with the first batch: std::logic_error if they differ).
  // `rec` may hold earlier work (what writes `guide`, say): the call adds
  // the start and the first batch to it and submits it, then one submit per
  // further batch; each submit reads back only the small convergence slots
  // (a few hundred bytes), never an image. On return the composition into
  // `out` (image layout, a storage buffer other than the inputs) is
  // recorded in `rec` but NOT submitted: the caller records what uses `out`
  // and submits (before the next solve or solve_device of this VkPoisson).
  // Timestamps (when `rec` has them): the stages labelled "poisson" (and
  // "poisson.resid" etc. with opt.profile, which needs many slots); stats'
  // gpu_ms sums those of the submits made here (the composition's stage is
  // in the caller's submit; Recorder::keep_history collects all).
  // An empty Omega records a copy of the frame into `out` and submits nothing.
  void solve_device(vk::Recorder& rec, const vk::Buffer& frame, const vk::Buffer& guide, int width, int height,
                    const std::vector<uint8_t>& omega, const vk::Buffer& out, const VkPoissonOptions& opt = {},
                    VkPoissonStats* stats = nullptr);

  // The unrounded result: g + h (float h) inside Omega, the frame outside.
  PoissonSolution solve_float(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
                              const VkPoissonOptions& opt = {}, VkPoissonStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace im
