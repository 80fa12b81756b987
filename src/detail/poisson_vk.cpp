// Multigrid Poisson solve on Vulkan compute (see detail/poisson_vk.h).
#include "detail/poisson_vk.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <limits>
#include <stdexcept>
#include <string>

#include "poisson_config.h"
#include "vk/check.h"
#include "vk/compute.h"
#include "vk/context.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im {

namespace {

struct ivec4 {
  int32_t x, y, z, w;
};
struct FinePC {
  PV_FINE_PC_FIELDS
};
struct CoarsePC {
  PV_COARSE_PC_FIELDS
};
static_assert(sizeof(FinePC) == 48);
static_assert(sizeof(CoarsePC) == 32);

constexpr int kMaxBox = 512;  // level-0 grid (Omega's bounding box + ring) at most kMaxBox^2
// Loop iterations one coarse-kernel invocation may make (lavapipe cuts all
// of a shader's loops together at 65,535; keep a margin).
constexpr int64_t kLoopBudget = 49152;

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

void check_omega(int w, int h, const std::vector<uint8_t>& omega) {
  const size_t n = size_t(w) * size_t(h);
  if (omega.size() != n)
    throw std::invalid_argument("VkPoisson: omega has " + std::to_string(omega.size()) + " bytes, expected " +
                                std::to_string(n));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (omega[size_t(y) * w + x] && (x == 0 || y == 0 || x == w - 1 || y == h - 1))
        throw std::invalid_argument("VkPoisson: omega contains the border pixel (" + std::to_string(x) + "," +
                                    std::to_string(y) + ")");
}

void check_inputs(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega) {
  const int w = frame.width, h = frame.height;
  const size_t n = size_t(w) * size_t(h);
  if (w < 0 || h < 0 || frame.px.size() != n * 4 ||
      guide.px.size() != size_t(std::max(guide.width, 0)) * size_t(std::max(guide.height, 0)) * 4)
    throw std::invalid_argument("VkPoisson: image pixel buffer does not match its size");
  if (guide.width != w || guide.height != h)
    throw std::invalid_argument("VkPoisson: guide is " + std::to_string(guide.width) + "x" +
                                std::to_string(guide.height) + ", frame is " + std::to_string(w) + "x" +
                                std::to_string(h));
  check_omega(w, h, omega);
}

// One grid level on the host: the operator on its unknowns as a 9-point
// stencil per cell, st[p * 9 + (dy + 1) * 3 + (dx + 1)]; all zero for a fixed
// cell (centre != 0 <=> unknown). `std_row[p]` = 1 when row p is known to be
// the level's interior row S (bit for bit); the shader then reads S once per
// pass instead of the cell's row.
struct Level {
  int W = 0, H = 0, unknowns = 0;
  std::vector<uint8_t> unk;  // 1 = unknown
  std::vector<double> st;    // empty for level 0: its rows are the 5-point ones implied by `unk`
  std::vector<uint8_t> std_row;
  std::array<double, 9> S{};
  bool unknown(size_t p) const { return unk[p] != 0; }
  void row(size_t q, double* a) const {
    if (!st.empty()) {
      for (int k = 0; k < 9; ++k) a[k] = st[q * 9 + k];
      return;
    }
    const size_t nb[4] = {q - size_t(W), q - 1, q + 1, q + size_t(W)};
    const int kk[4] = {1, 3, 5, 7};
    for (int k = 0; k < 9; ++k) a[k] = 0.0;
    a[4] = 4.0;
    for (int i = 0; i < 4; ++i)
      if (unk[nb[i]]) a[kk[i]] = -1.0;
  }
};

inline double pw(int d) { return d == 0 ? 1.0 : 0.5; }


// Row KL of the Galerkin operator A_c = P^T A P (P bilinear, weights w(0) =
// 1, w(+-1) = 1/2 per axis, from coarse (I, J) to fine (2I + dx, 2J + dy),
// restricted to fine unknowns and to coarse unknowns `cunk`):
// A_c(KL, IJ) = sum_q P(q, KL) sum_p A(q, p) P(p, IJ).
void galerkin_row(const Level& F, int K, int L, int Wc, const std::vector<uint8_t>& cunk, double* row) {
  // t = sum_q P(q, KL) A(q, .) on the 5 x 5 fine cells around (2K, 2L).
  double t[5][5] = {};
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int qx = 2 * K + dx, qy = 2 * L + dy;
      if (qx >= F.W || qy >= F.H) continue;
      const size_t q = size_t(qy) * F.W + qx;
      if (!F.unknown(q)) continue;
      const double wq = pw(dx) * pw(dy);
      double a[9];
      F.row(q, a);
      for (int k = 0; k < 9; ++k) t[dy + k / 3 + 1][dx + k % 3 + 1] += wq * a[k];
    }
  // A_c(KL, IJ) = sum_p t_p P(p, IJ); t_p != 0 only at fine unknowns (rows
  // couple unknowns only).
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) {
      double s = 0.0;
      if (cunk[size_t(L + j) * Wc + size_t(K + i)])
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int ty = 2 * j + dy + 2, tx = 2 * i + dx + 2;
            if (ty >= 0 && ty < 5 && tx >= 0 && tx < 5) s += t[ty][tx] * (pw(dx) * pw(dy));
          }
      row[(j + 1) * 3 + (i + 1)] = s;
    }
}

// The interior row of the level below one whose interior row is S: the
// Galerkin row of the centre of a patch whose 3 x 3 fine cells around it all
// have row S (computed in the same order as galerkin_row on a real level, so
// equal to it bit for bit).
std::array<double, 9> coarse_interior(const std::array<double, 9>& S) {
  Level F;
  F.W = F.H = 9;
  F.st.assign(81 * 9, 0.0);
  F.unk.assign(81, 0);
  for (int y = 1; y < 8; ++y)
    for (int x = 1; x < 8; ++x) {
      F.unk[size_t(y * 9 + x)] = 1;
      for (int k = 0; k < 9; ++k) F.st[size_t(y * 9 + x) * 9 + k] = S[size_t(k)];
    }
  std::vector<uint8_t> cunk(25, 1);
  std::array<double, 9> out{};
  galerkin_row(F, 2, 2, 5, cunk, out.data());
  return out;
}

// Galerkin coarsening; coarse unknowns = interior coarse cells whose P
// column is not empty (a fine unknown among the 3 x 3 around (2I, 2J)).
// A coarse row whose 3 x 3 fine cells all have the interior row S_F is the
// coarse interior row S_C (no computation; for level 1 that is the 9-point
// [-1/4 -1/2 -1/4; -1/2 3 -1/2; -1/4 -1/2 -1/4]).
Level coarsen(const Level& F) {
  Level C;
  C.W = F.W / 2 + 1;
  C.H = F.H / 2 + 1;
  const size_t nc = size_t(C.W) * C.H;
  C.st.assign(nc * 9, 0.0);
  C.std_row.assign(nc, 0);
  C.unk.assign(nc, 0);
  C.S = coarse_interior(F.S);
  std::vector<uint8_t> unk(nc, 0);  // the coarse unknowns (P columns), known before the rows
  for (int J = 1; J < C.H - 1; ++J)
    for (int I = 1; I < C.W - 1; ++I) {
      bool any = false;
      for (int dy = -1; dy <= 1 && !any; ++dy)
        for (int dx = -1; dx <= 1 && !any; ++dx) {
          const int x = 2 * I + dx, y = 2 * J + dy;
          if (x < F.W && y < F.H && F.unknown(size_t(y) * F.W + x)) any = true;
        }
      unk[size_t(J) * C.W + I] = any;
    }
  for (int J = 1; J < C.H - 1; ++J)
    for (int I = 1; I < C.W - 1; ++I) {
      const size_t kl = size_t(J) * C.W + I;
      if (!unk[kl]) continue;
      bool interior = 2 * I + 1 < F.W && 2 * J + 1 < F.H;
      for (int dy = -1; dy <= 1 && interior; ++dy)
        for (int dx = -1; dx <= 1 && interior; ++dx)
          interior = F.std_row[size_t(2 * J + dy) * F.W + size_t(2 * I + dx)] != 0;
      if (interior) {
        std::copy(C.S.begin(), C.S.end(), C.st.begin() + std::ptrdiff_t(kl * 9));
        C.std_row[kl] = 1;
      } else {
        galerkin_row(F, I, J, C.W, unk, C.st.data() + kl * 9);
      }
      if (!(C.st[kl * 9 + 4] > 0.0)) throw std::logic_error("VkPoisson: Galerkin coarsening lost an unknown");
      C.unk[kl] = 1;
      ++C.unknowns;
    }
  return C;
}

// A device buffer that is kept and grown between calls, with a texel view.
struct DevBuf {
  vk::Buffer buf;
  vk::BufferView view;
  size_t cap = 0;
  void ensure(const vk::Context& ctx, size_t bytes, VkBufferUsageFlags usage, VkFormat fmt = VK_FORMAT_UNDEFINED) {
    bytes = std::max<size_t>(bytes, 256);
    if (buf && cap >= bytes) return;
    size_t c = std::max(bytes, cap + cap / 2);
    c = (c + 255) / 256 * 256;
    view.reset();
    buf = vk::Buffer(ctx, c, usage);
    cap = c;
    if (fmt != VK_FORMAT_UNDEFINED) view = vk::BufferView(ctx, buf, fmt, 0, c);
  }
};


// Everything a solve needs that depends on Omega alone (not on the pixels):
// the box, level 0's unknowns, the coarse hierarchy, the lists, stencils and
// the coarsest inverse.
struct Plan {
  int w = 0, hh = 0;                 // image size
  int bx = 0, by = 0, W0 = 0, H0 = 0;  // level 0: Omega's box grown by one pixel
  int count = 0;                     // |Omega|
  double B = 0;                      // kCertified's bound factor
  size_t ring = 0;                   // pairs (p in Omega, q in N_p not in Omega)
  Level L0;
  std::vector<Level> lev;            // levels 1..nlev
  int nlev = 0;
  std::vector<std::array<int32_t, PV_META>> meta;
  std::vector<int32_t> ints;         // tiles, per-level lists, meta (see poisson_config.h)
  int tiles_off = 0, tiles_n = 0, ntx = 0, nty = 0, meta_off = 0;
  size_t work_cells = 0;
  std::vector<float> stv, dv;        // stencils, coarsest inverse
  size_t n0() const { return size_t(W0) * H0; }
};

void check_options(const VkPoissonOptions& opt) {
  if (opt.max_cycles < 0) throw std::invalid_argument("VkPoisson: max_cycles < 0");
  if (opt.first_batch < 1) throw std::invalid_argument("VkPoisson: first_batch < 1");
  if (opt.max_cycles > 1000) throw std::invalid_argument("VkPoisson: max_cycles > 1000");
  if (opt.coarse_pre < 0 || opt.coarse_pre > 4 || opt.coarse_post < 0 || opt.coarse_post > 4)
    throw std::invalid_argument("VkPoisson: coarse sweeps out of range 0..4");
}


// Builds the plan; false for an empty Omega. Throws std::invalid_argument
// when Omega is too large (before anything is recorded).
bool make_plan(int w, int hh, const std::vector<uint8_t>& omega, const VkPoissonOptions& opt, VkPoissonStats& stats,
               Plan& pl) {
  pl = Plan{};
  pl.w = w;
  pl.hh = hh;
  int x0 = w, x1 = -1, y0 = hh, y1 = -1, count = 0;
  for (int y = 0; y < hh; ++y)
    for (int x = 0; x < w; ++x)
      if (omega[size_t(y) * w + x]) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
        ++count;
      }
  stats.unknowns = count;
  pl.count = count;
  if (count == 0) return false;
  pl.bx = x0 - 1;
  pl.by = y0 - 1;
  const int W0 = pl.W0 = x1 - x0 + 3;
  const int H0 = pl.H0 = y1 - y0 + 3;
  if (W0 > kMaxBox || H0 > kMaxBox)
    throw std::invalid_argument("VkPoisson: Omega's bounding box is larger than " + std::to_string(kMaxBox - 2) +
                                " x " + std::to_string(kMaxBox - 2) + " pixels");
  const int m = std::min(x1 - x0 + 1, y1 - y0 + 1);
  pl.B = double(m + 1) * double(m + 1) / 8.0;
  stats.bound_factor = pl.B;

  // Level 0: the unknowns (Omega; never on the box's edge) and which have
  // all 4 neighbours in Omega (the interior row).
  const size_t n0 = pl.n0();
  Level& L0 = pl.L0;
  L0.W = W0;
  L0.H = H0;
  L0.unknowns = count;
  L0.unk.assign(n0, 0);
  L0.std_row.assign(n0, 0);
  L0.S = {0, -1, 0, -1, 4, -1, 0, -1, 0};
  auto in_omega = [&](int x, int y) { return omega[size_t(y + pl.by) * w + size_t(x + pl.bx)] != 0; };
  for (int y = 1; y < H0 - 1; ++y)
    for (int x = 1; x < W0 - 1; ++x) {
      if (!in_omega(x, y)) continue;
      const size_t p = size_t(y) * W0 + x;
      L0.unk[p] = 1;
      const int inner = int(in_omega(x - 1, y)) + int(in_omega(x + 1, y)) + int(in_omega(x, y - 1)) +
                        int(in_omega(x, y + 1));
      pl.ring += size_t(4 - inner);
      L0.std_row[p] = inner == 4;
    }
  // The level-0 tiles holding an Omega cell (poisson_tile.comp).
  std::vector<int32_t>& ints = pl.ints;  // level-0 tiles, then per coarse level its lists (see poisson_config.h)
  ints.reserve(size_t(count) + 256);
  pl.ntx = (W0 + PV_TILE - 1) / PV_TILE;
  pl.nty = (H0 + PV_TILE - 1) / PV_TILE;
  pl.tiles_off = int(ints.size());
  {
    std::vector<uint8_t> used(size_t(pl.ntx) * pl.nty, 0);
    for (int y = 1; y < H0 - 1; ++y)
      for (int x = 1; x < W0 - 1; ++x)
        if (L0.unk[size_t(y) * W0 + x]) used[size_t(y / PV_TILE) * pl.ntx + size_t(x / PV_TILE)] = 1;
    for (size_t t = 0; t < used.size(); ++t)
      if (used[t]) ints.push_back(int32_t(t));
  }
  pl.tiles_n = int(ints.size()) - pl.tiles_off;

  // Coarse hierarchy, its lists and metadata.
  std::vector<Level>& lev = pl.lev;
  lev.push_back(coarsen(L0));
  while (lev.back().unknowns > PV_COARSEST_MAX && int(lev.size()) < PV_MAX_COARSE) lev.push_back(coarsen(lev.back()));
  const Level& CL = lev.back();
  if (CL.unknowns > PV_COARSEST_MAX) throw std::logic_error("VkPoisson: coarsest level too large");
  stats.levels = int(lev.size()) + 1;
  const int nlev = pl.nlev = int(lev.size());
  std::vector<std::array<int32_t, PV_META>>& meta = pl.meta;
  meta.resize(static_cast<size_t>(nlev));
  size_t work_cells = 0, st_texels = 0;
  for (int l = 0; l < nlev; ++l) {
    const Level& L = lev[size_t(l)];
    const size_t n = size_t(L.W) * L.H;
    auto& mt = meta[size_t(l)];
    mt.fill(0);
    mt[0] = L.W;
    mt[1] = L.H;
    mt[2] = int32_t(work_cells);
    mt[3] = int32_t(st_texels);
    work_cells += 3 * n;
    st_texels += 3 * n;
    // Unknowns by colour c = (y % 2) * 2 + x % 2, then all unknowns; each
    // list row-major, interior-row cells first (their count third).
    for (int c = 0; c < 5; ++c) {
      mt[size_t(4 + 3 * c)] = int32_t(ints.size());
      const int step = c == 4 ? 1 : 2;
      for (int pass = 0; pass < 2; ++pass) {
        for (int y = c == 4 ? 0 : c >> 1; y < L.H; y += step)
          for (int x = c == 4 ? 0 : c & 1; x < L.W; x += step) {
            const size_t p = size_t(y) * L.W + x;
            if (L.unknown(p) && (L.std_row[p] != 0) == (pass == 0)) ints.push_back(int32_t(p));
          }
        if (pass == 0) mt[size_t(6 + 3 * c)] = int32_t(ints.size()) - mt[size_t(4 + 3 * c)];
      }
      mt[size_t(5 + 3 * c)] = int32_t(ints.size()) - mt[size_t(4 + 3 * c)];
    }
    if (mt[17] != L.unknowns) throw std::logic_error("VkPoisson: list size mismatch");
  }
  pl.work_cells = work_cells;
  // lavapipe ends an invocation's loops after 65,535 iterations counted over
  // all loops of the shader together; the single coarse workgroup walks
  // every coarse list, so bound its total (the level loops, sweeps and
  // colour loops included) before recording anything.
  {
    auto it = [](int n) { return (int64_t(n) + PV_COARSE_WG - 1) / PV_COARSE_WG; };
    int64_t total = 2 * nlev;
    const int sweeps = opt.coarse_pre + opt.coarse_post;
    for (int l = 0; l + 1 < nlev; ++l) {
      const auto& mt = meta[size_t(l)];
      int64_t per_sweep = 4;  // the colour loop; two cell loops a colour
      for (int c = 0; c < 4; ++c)
        per_sweep += it(mt[size_t(6 + 3 * c)]) + it(mt[size_t(5 + 3 * c)] - mt[size_t(6 + 3 * c)]);
      total += sweeps * (per_sweep + 1) + it(mt[18]) + it(mt[17] - mt[18]) + it(mt[17]) +
               it(meta[size_t(l + 1)][17]);
    }
    total += it(CL.unknowns) * (int64_t(CL.unknowns) + 1);
    if (total > kLoopBudget)
      throw std::invalid_argument("VkPoisson: Omega too large for the single-workgroup coarse solve (" +
                                  std::to_string(total) + " loop iterations > " + std::to_string(kLoopBudget) + ")");
  }
  for (int l = 0; l < nlev; ++l) meta[size_t(l)][19] = int32_t(st_texels + 3 * size_t(l));  // S texels
  pl.meta_off = int(ints.size());
  for (const auto& mt : meta) ints.insert(ints.end(), mt.begin(), mt.end());

  std::vector<float>& stv = pl.stv;
  stv.assign((st_texels + 3 * size_t(nlev)) * 4, 0.0f);
  for (int l = 0; l < nlev; ++l) {
    const Level& L = lev[size_t(l)];
    const size_t n = size_t(L.W) * L.H;
    float* o = stv.data() + size_t(meta[size_t(l)][3]) * 4;
    for (size_t p = 0; p < n; ++p) {
      if (!L.unknown(p)) continue;
      for (int k = 0; k < 9; ++k) o[p * 12 + k] = float(L.st[p * 9 + k]);
      o[p * 12 + 9] = float(1.0 / L.st[p * 9 + 4]);
    }
    float* so = stv.data() + size_t(meta[size_t(l)][19]) * 4;  // the interior row S
    for (int k = 0; k < 9; ++k) so[k] = float(L.S[size_t(k)]);
    so[9] = float(1.0 / L.S[4]);
  }
  // Coarsest level: dense inverse (double, then float), row-major, in the
  // order of its unknown list.
  const int nc = CL.unknowns;
  std::vector<float>& dv = pl.dv;
  dv.assign(size_t(nc) * nc + 4, 0.0f);
  if (nc > 0) {
    const int32_t* idx = ints.data() + meta.back()[16];
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nc, nc);
    std::vector<int> pos(size_t(CL.W) * CL.H, -1);
    for (int i = 0; i < nc; ++i) pos[size_t(idx[i])] = i;
    for (int i = 0; i < nc; ++i) {
      const int p = idx[i], x = p % CL.W, y = p / CL.W;
      for (int k = 0; k < 9; ++k) {
        const double a = CL.st[size_t(p) * 9 + k];
        if (a == 0.0) continue;
        const int q = (y + k / 3 - 1) * CL.W + (x + k % 3 - 1);
        if (pos[size_t(q)] < 0) throw std::logic_error("VkPoisson: stencil reaches a fixed cell");
        A(i, pos[size_t(q)]) = a;
      }
    }
    // Omega made of isolated pixels (a nearly closed mouth cropped by nearest
    // neighbour: a dotted line) gives coarse cells whose prolongation
    // columns are dependent (four coarse cells sharing one fine unknown), so
    // the Galerkin operator is only semi-definite. Its system is consistent
    // (P^T r lies in the range of P^T A P), so the pseudo-inverse gives the
    // minimum-norm correction, which is all a coarse level is for.
    const Eigen::LLT<Eigen::MatrixXd> llt(A);
    Eigen::MatrixXd Ai;
    if (llt.info() == Eigen::Success) {
      Ai = llt.solve(Eigen::MatrixXd::Identity(nc, nc));
    } else {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
      if (es.info() != Eigen::Success) throw std::runtime_error("VkPoisson: coarsest operator: eigensolver failed");
      const Eigen::VectorXd ev = es.eigenvalues();
      const double cut = 1e-9 * std::max(1e-300, ev.cwiseAbs().maxCoeff());
      if (ev.minCoeff() < -cut) throw std::runtime_error("VkPoisson: coarsest operator is indefinite");
      Eigen::VectorXd inv(nc);
      for (int i = 0; i < nc; ++i) inv(i) = ev(i) > cut ? 1.0 / ev(i) : 0.0;
      Ai = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    }
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < nc; ++j) dv[size_t(i) * nc + j] = float(Ai(i, j));
  }
  return true;
}

struct InitPC {
  PV_INIT_PC_FIELDS
};
static_assert(sizeof(InitPC) == 64);

}  // namespace

struct VkPoisson::Impl {
  vk::Context& ctx;
  vk::Kernel resid_full_k, resid_red_k, tile_k, coarse_k;
  // The device start (poisson_init.comp, modes 0-4) and the final image
  // (poisson_compose.comp), for solve_device.
  std::unique_ptr<vk::Kernel> init_k[5], compose_k;
  vk::Recorder rec;
  DevBuf u0, u0b, work, st, dense, ints, slots;  // u0, u0b: level 0, ping-pong
  DevBuf omega_box;                              // solve_device: Omega on the box, one byte a cell
  DevBuf* result = nullptr;                      // the buffer holding the last solve's iterate
  int slot_words = 0;                            // words of `slots` in use

  explicit Impl(vk::Context& c)
      : ctx(c),
        resid_full_k(c, "poisson_resid.comp", resid_bindings(), sizeof(FinePC), {PV_FINE_LOCAL, 0}),
        resid_red_k(c, "poisson_resid.comp", resid_bindings(), sizeof(FinePC), {PV_FINE_LOCAL, 1}),
        tile_k(c, "poisson_tile.comp",
               {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
               sizeof(FinePC), {PV_TILE_LOCAL}),
        coarse_k(c, "poisson_coarse.comp",
                 {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                  VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
                 sizeof(CoarsePC), {PV_COARSE_WG}),
        rec(c, 8 * 64 + 8) {}

  static std::vector<VkDescriptorType> resid_bindings() {
    return {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
            VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER};
  }

  // The device-start kernels, made on first use (solve() never needs them).
  void make_device_kernels() {
    if (compose_k) return;
    const auto S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    for (uint32_t mode = 0; mode < 5; ++mode)
      init_k[mode] = std::make_unique<vk::Kernel>(
          ctx, "poisson_init.comp",
          std::vector<VkDescriptorType>{S, S, S, S, S, S, S, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
          uint32_t(sizeof(InitPC)), std::vector<uint32_t>{mode});
    compose_k = std::make_unique<vk::Kernel>(ctx, "poisson_compose.comp", std::vector<VkDescriptorType>{S, S, S, S, S},
                                             uint32_t(sizeof(InitPC)));
  }

  // Solves on Omega's box from the pixels on the host; returns false for an
  // empty Omega. On return `h` holds vec4 per level-0 cell (rgb = h, a = 1 in
  // Omega) and (bx, by, W0, H0) the box.
  bool run(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
           const VkPoissonOptions& opt, VkPoissonStats& stats, std::vector<float>& h, int& bx, int& by, int& W0,
           int& H0);

  // The device-resident solve (VkPoisson::solve_device).
  void run_device(vk::Recorder& r, const vk::Buffer& frame, const vk::Buffer& guide, int w, int hh,
                  const std::vector<uint8_t>& omega, const vk::Buffer& out, const VkPoissonOptions& opt,
                  VkPoissonStats& stats);

  // Sizes the device buffers for the plan and uploads what depends on Omega
  // only (stencils, coarsest inverse, lists). `slot_words`: the size of the
  // slots buffer.
  void prepare(vk::Recorder& r, const Plan& pl, int slot_words, std::vector<int32_t>& ints_v);

  // The V-cycle batches (stopping rule of poisson_vk.h) on the prepared
  // buffers, whose start (u0, u0b, work, slots) is recorded in `r` or
  // written. `h` non-null: each batch downloads the iterate into it (solve()).
  // Timestamps: `lb` marks a batch, `lp` + "resid"/"coarse"/"smooth" the
  // kernels with opt.profile; gpu_ms sums every stage of `r`'s submits whose
  // label starts with `lb`. `check` (optional) runs after the first submit
  // on the downloaded slots.
  void iterate(vk::Recorder& r, const Plan& pl, const VkPoissonOptions& opt, VkPoissonStats& stats, double r_start,
               std::vector<float>* h, const std::string& lb, const std::string& lp,
               const std::function<void(const std::vector<uint32_t>&)>& check);

  // Into `b` now when it is host-visible, else staged through `r`.
  static void upload(vk::Recorder& r, const DevBuf& b, const void* src, size_t bytes) {
    if (b.buf.mapped())
      std::memcpy(b.buf.mapped(), src, bytes);  // unified memory (lavapipe): no staging copy
    else
      r.upload(b.buf, src, bytes);
  }
};

void VkPoisson::Impl::prepare(vk::Recorder& r, const Plan& pl, int slot_words, std::vector<int32_t>& ints_v) {
  const size_t n0 = pl.n0();
  u0.ensure(ctx, n0 * 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
            VK_FORMAT_R32G32B32A32_SFLOAT);
  work.ensure(ctx, pl.work_cells * 16,
              VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT |
                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
              VK_FORMAT_R32G32B32A32_SFLOAT);
  st.ensure(ctx, pl.stv.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32G32B32A32_SFLOAT);
  dense.ensure(ctx, pl.dv.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32_SFLOAT);
  ints_v.resize((ints_v.size() + 3) / 4 * 4, 0);
  ints.ensure(ctx, ints_v.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32_SINT);
  this->slot_words = slot_words;
  slots.ensure(ctx, size_t(slot_words) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  u0b.ensure(ctx, n0 * 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
             VK_FORMAT_R32G32B32A32_SFLOAT);
  upload(r, st, pl.stv.data(), pl.stv.size() * 4);
  upload(r, dense, pl.dv.data(), pl.dv.size() * 4);
  upload(r, ints, ints_v.data(), ints_v.size() * 4);
}

bool VkPoisson::Impl::run(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
                          const VkPoissonOptions& opt, VkPoissonStats& stats, std::vector<float>& h, int& bx,
                          int& by, int& W0, int& H0) {
  check_options(opt);
  check_inputs(frame, guide, omega);
  const auto t_setup = Clock::now();
  const int w = frame.width;
  Plan pl;
  if (!make_plan(frame.width, frame.height, omega, opt, stats, pl)) return false;
  bx = pl.bx;
  by = pl.by;
  W0 = pl.W0;
  H0 = pl.H0;

  // Level 0: h = f* - g on the box, boundary-mean start inside Omega.
  const size_t n0 = pl.n0();
  h.assign(n0 * 4, 0.0f);
  for (int y = 0; y < H0; ++y)
    for (int x = 0; x < W0; ++x) {
      const size_t P = size_t(y + by) * w + size_t(x + bx), p = size_t(y) * W0 + x;
      for (int c = 0; c < 3; ++c) h[p * 4 + c] = float(int(frame.px[P * 4 + c]) - int(guide.px[P * 4 + c]));
      h[p * 4 + 3] = omega[P] ? 1.0f : 0.0f;
    }
  double sum[3] = {0, 0, 0};
  for (int y = 1; y < H0 - 1; ++y)
    for (int x = 1; x < W0 - 1; ++x) {
      const size_t p = size_t(y) * W0 + x;
      if (!pl.L0.unk[p]) continue;
      const size_t q[4] = {p - 1, p + 1, p - W0, p + W0};
      for (int i = 0; i < 4; ++i)
        if (!pl.L0.unk[q[i]])
          for (int c = 0; c < 3; ++c) sum[c] += h[q[i] * 4 + c];
    }
  float init[3];
  for (int c = 0; c < 3; ++c) init[c] = float(sum[c] / double(pl.ring));  // ring > 0: Omega has a boundary
  for (size_t p = 0; p < n0; ++p)
    if (pl.L0.unk[p])
      for (int c = 0; c < 3; ++c) h[p * 4 + c] = init[c];

  // Device buffers (kept between calls) and uploads.
  const int M = opt.max_cycles + 2;
  std::vector<int32_t> ints_v = pl.ints;
  prepare(rec, pl, 2 * M, ints_v);
  upload(rec, u0, h.data(), n0 * 16);
  upload(rec, u0b, h.data(), n0 * 16);  // the fixed cells, which the tile kernel never writes
  double r_start = 0;  // max|r| of the start
  // The work buffer starts at 0 except level 1's right side for the first
  // cycle: the restricted residual of the start (nonzero only next to
  // Omega's boundary), computed here, which saves a dispatch.
  {
    const Level& L0 = pl.L0;
    const std::vector<Level>& lev = pl.lev;
    std::vector<float> staging;
    float* wv = static_cast<float*>(work.buf.mapped());
    if (!wv) {
      staging.assign(pl.work_cells * 4, 0.0f);
      wv = staging.data();
    } else {
      std::memset(wv, 0, pl.work_cells * 16);
    }
    const int W1c = lev[0].W;
    float* f1 = wv + (size_t(pl.meta[0][2]) + size_t(W1c) * lev[0].H) * 4;
    // h is constant in Omega: r = 0 exactly at cells whose 4 neighbours are
    // in Omega; the others scatter w(dx) w(dy) r to their level-1 parents.
    for (int y = 1; y < H0 - 1; ++y)
      for (int x = 1; x < W0 - 1; ++x) {
        const size_t p = size_t(y) * W0 + x;
        if (!L0.unk[p] || L0.std_row[p]) continue;
        float r[3];
        for (int c = 0; c < 3; ++c) {
          r[c] = (h[(p - 1) * 4 + c] + h[(p + 1) * 4 + c]) + (h[(p - W0) * 4 + c] + h[(p + W0) * 4 + c]) -
                 4.0f * h[p * 4 + c];
          r_start = std::max(r_start, double(std::fabs(r[c])));
        }
        for (int J = y >> 1; J <= (y + 1) >> 1; ++J)
          for (int I = x >> 1; I <= (x + 1) >> 1; ++I) {
            const size_t q = size_t(J) * W1c + I;
            if (!lev[0].unknown(q)) continue;
            const float wgt = ((x & 1) ? 0.5f : 1.0f) * ((y & 1) ? 0.5f : 1.0f);
            for (int c = 0; c < 3; ++c) f1[q * 4 + c] += wgt * r[c];
          }
      }
    if (!staging.empty()) rec.upload(work.buf, staging.data(), staging.size() * 4);
  }
  rec.fill(slots.buf, 0u, 0, size_t(2 * M) * 4);
  stats.setup_ms = ms_since(t_setup);
  iterate(rec, pl, opt, stats, r_start, &h, "batch", "", nullptr);
  return true;
}

void VkPoisson::Impl::iterate(vk::Recorder& r, const Plan& pl, const VkPoissonOptions& opt, VkPoissonStats& stats,
                              double r_start, std::vector<float>* h, const std::string& lb, const std::string& lp,
                              const std::function<void(const std::vector<uint32_t>&)>& check) {
  const std::vector<std::array<int32_t, PV_META>>& meta = pl.meta;
  const std::vector<Level>& lev = pl.lev;
  const int max_cycles = opt.max_cycles;
  const bool certified = opt.rule == VkPoissonOptions::Rule::kCertified;
  const double B = pl.B;
  // slots: [k] = max update of cycle k, [M + k] = max|r| after k cycles,
  // [2M - 1] = scratch (residuals that only feed the restriction).
  const int M = max_cycles + 2, scratch = 2 * M - 1;
  const size_t slot_bytes = size_t(slot_words) * 4;  // solve_device keeps its start's values after word 2M
  FinePC fpc{};
  fpc.w0 = pl.W0;
  fpc.h0 = pl.H0;
  fpc.w1 = lev[0].W;
  fpc.u1_base = meta[0][2];
  fpc.f1_base = meta[0][2] + lev[0].W * lev[0].H;
  fpc.ntx = pl.ntx;
  CoarsePC cpc{};
  cpc.nlev = pl.nlev;
  cpc.meta_off = pl.meta_off;
  cpc.nu1 = opt.coarse_pre;
  cpc.nu2 = opt.coarse_post;
  DevBuf* cur = &u0;  // the buffer holding the current iterate
  DevBuf* other = &u0b;
  const std::vector<vk::Binding> bco = {vk::Binding::texel(work.view), vk::Binding::texel(st.view),
                                        vk::Binding::texel(dense.view), vk::Binding::texel(this->ints.view)};
  const std::string l_resid = lp + "resid", l_coarse = lp + "coarse", l_smooth = lp + "smooth";
  auto mark = [&](const std::string& what) {
    if (opt.profile) r.timestamp(what);
  };
  // Level-0 state: whether the iterate comes from a black half-sweep (then
  // black residuals are 0 up to rounding and the red-only residual kernel
  // suffices for the restriction) and whether f1 matches the iterate.
  bool after_black = false, f1_current = true;
  auto resid = [&](bool full, int slot) {
    mark(l_resid);
    fpc.slot = slot;
    fpc.list_off = meta[0][16];
    fpc.list_n = lev[0].unknowns;
    r.dispatch(full || !after_black ? resid_full_k : resid_red_k,
               {vk::Binding::texel(cur->view), vk::Binding::buffer_of(work.buf), vk::Binding::buffer_of(slots.buf),
                vk::Binding::texel(this->ints.view)},
               &fpc, sizeof fpc, PV_FINE_WGS);
    f1_current = true;
  };
  std::vector<uint32_t> rs(slot_bytes / 4, 0);
  auto slot_value = [&](int k) {
    float f;
    std::memcpy(&f, &rs[size_t(k)], 4);
    return double(f);
  };
  auto mine = [&](const std::string& label) { return label.compare(0, lb.size(), lb) == 0 || label.compare(0, lp.size(), lp) == 0; };
  int done = 0;
  int batch = opt.tol > 0 ? std::min(opt.first_batch, max_cycles) : max_cycles;
  double q_prev = certified ? B * r_start : -1;  // the rule's quantity at the end of the previous batch
  bool q_prev_pending = certified && check;      // r_start comes with the first batch's slots (solve_device)
  int prev_done = 0;
  for (;;) {
    if (opt.profile) batch = std::min(batch, 100);  // 4 timestamps a cycle
    if (!opt.profile) r.timestamp(lb);
    for (int k = 1; k <= batch; ++k) {
      if (!f1_current) resid(false, scratch);
      mark(l_coarse);
      r.dispatch(coarse_k, bco, &cpc, sizeof cpc, 1);
      mark(l_smooth);
      fpc.slot = done + k;
      fpc.list_off = pl.tiles_off;
      fpc.list_n = pl.tiles_n;
      r.dispatch(tile_k,
                 {vk::Binding::texel(cur->view), vk::Binding::buffer_of(other->buf), vk::Binding::texel(work.view),
                  vk::Binding::texel(this->ints.view), vk::Binding::buffer_of(slots.buf)},
                 &fpc, sizeof fpc, PV_TILE_WGS);
      std::swap(cur, other);
      after_black = true;
      f1_current = false;
    }
    if (certified) resid(true, M + done + batch);
    if (h) {
      r.download(slots.buf, rs.data(), size_t(2 * M) * 4);
      r.download(cur->buf, h->data(), pl.n0() * 16);
    } else {
      r.read_back(slots.buf, rs.data(), slot_bytes);
    }
    r.submit();
    for (const auto& sg : r.stages()) {
      if (mine(sg.label)) stats.gpu_ms += sg.ms;
      if (sg.label == l_resid) stats.gpu_ms_resid += sg.ms;
      if (sg.label == l_coarse) stats.gpu_ms_coarse += sg.ms;
      if (sg.label == l_smooth) stats.gpu_ms_smooth += sg.ms;
    }
    ++stats.submits;
    if (check && done == 0) check(rs);
    if (q_prev_pending) {
      float f;
      std::memcpy(&f, &rs[size_t(2 * M)], 4);
      q_prev = B * double(f);
      q_prev_pending = false;
    }
    done += batch;
    stats.cycles = done;
    if (done > 0) stats.last_update = slot_value(done);
    const double delta = stats.last_update;
    // kEstimate: rho_k = delta_k / delta_{k-1}, E_k = rho_k / (1 - rho_k) delta_k.
    double rho = 0.5;
    if (done >= 2) {
      const double prev = slot_value(done - 1);
      rho = prev > 0 ? delta / prev : 0.0;
      stats.error_estimate = rho < 1 ? rho / (1 - rho) * delta : std::numeric_limits<double>::infinity();
    }
    bool met = false;
    if (certified) {
      stats.residual_max = slot_value(M + done);
      stats.error_bound = B * stats.residual_max;
      met = done > 0 && stats.error_bound <= opt.tol;
    } else {
      met = done >= std::min(3, max_cycles) && done > 0 &&
            (delta == 0.0 || (done >= 2 && stats.error_estimate < opt.tol));
    }
    if (opt.tol > 0 && met) {
      stats.converged = true;
      break;
    }
    if (done >= max_cycles || opt.tol <= 0) break;
    // Stop when there is no progress any more (float rounding floor: not
    // converged); else record as many cycles as the contraction predicts.
    double need = 1;
    if (certified) {
      const double q = stats.error_bound;
      double rc = q_prev > 0 ? std::pow(q / q_prev, 1.0 / double(done - prev_done)) : 0.5;
      if (done >= 3 && rc > 0.8) break;
      rc = std::clamp(rc, 0.02, 0.8);
      q_prev = q;
      prev_done = done;
      need = q > 0 ? std::ceil(std::log(opt.tol / q) / std::log(rc)) : 1.0;
    } else {
      if (done >= 3 && rho > 0.8) break;
      const double rc = std::clamp(rho, 0.02, 0.8);
      const double e = rc / (1 - rc) * delta;
      need = std::max(3 - done, 1);
      if (e > 0) need = std::max(need, std::ceil(std::log(opt.tol / e) / std::log(rc)));
    }
    batch = int(std::clamp(need, 1.0, double(max_cycles - done)));
  }
  result = cur;
}

void VkPoisson::Impl::run_device(vk::Recorder& r, const vk::Buffer& frame, const vk::Buffer& guide, int w, int hh,
                                 const std::vector<uint8_t>& omega, const vk::Buffer& out,
                                 const VkPoissonOptions& opt, VkPoissonStats& stats) {
  check_options(opt);
  if (w <= 0 || hh <= 0) throw std::invalid_argument("VkPoisson::solve_device: image size must be positive");
  const size_t img = size_t(w) * size_t(hh) * 4;
  for (const vk::Buffer* b : {&frame, &guide, &out})
    if (!*b || b->size() < img)
      throw std::invalid_argument("VkPoisson::solve_device: a buffer has " + std::to_string(*b ? b->size() : 0) +
                                  " bytes, needs " + std::to_string(img));
  if (out.handle() == frame.handle() || out.handle() == guide.handle())
    throw std::invalid_argument("VkPoisson::solve_device: out is also an input");
  check_omega(w, hh, omega);
  make_device_kernels();
  const auto t_setup = Clock::now();
  Plan pl;
  const bool any = make_plan(w, hh, omega, opt, stats, pl);
  InitPC pc{};
  pc.w = w;
  pc.h_img = hh;
  pc.luma = opt.luma ? 1 : 0;
  const auto S = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  auto compose = [&] {
    r.timestamp("poisson");
    const DevBuf& hb = result ? *result : u0;
    r.dispatch(*compose_k,
               {vk::Binding::buffer_of(frame), vk::Binding::buffer_of(guide), vk::Binding::buffer_of(omega_box.buf),
                vk::Binding::buffer_of(hb.buf), vk::Binding::buffer_of(out)},
               &pc, sizeof pc, uint32_t((w + 7) / 8), uint32_t((hh + 7) / 8));
  };
  if (!any) {  // the frame (an empty box: the kernel reads neither Omega nor h)
    omega_box.ensure(ctx, 4, S);
    u0.ensure(ctx, 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | S, VK_FORMAT_R32G32B32A32_SFLOAT);
    result = nullptr;
    stats.converged = true;
    stats.setup_ms = ms_since(t_setup);
    compose();
    return;
  }
  // slots: the batches' 2M words, then the start's: [2M] max|r| of the
  // start (float bits), [2M + 1 .. 3] the ring sums of f* - g (int), [2M + 4
  // .. 6] the boundary-mean start (float bits).
  const int M = opt.max_cycles + 2;
  const size_t n0 = pl.n0();
  std::vector<int32_t> ints_v = pl.ints;
  // The ring: every fixed cell next to Omega with how many Omega cells it
  // is next to (its weight in the boundary mean).
  pc.ring_off = int(ints_v.size());
  for (int y = 0; y < pl.H0; ++y)
    for (int x = 0; x < pl.W0; ++x) {
      const size_t q = size_t(y) * pl.W0 + x;
      if (pl.L0.unk[q]) continue;
      const int n = (x > 0 && pl.L0.unk[q - 1]) + (x + 1 < pl.W0 && pl.L0.unk[q + 1]) +
                    (y > 0 && pl.L0.unk[q - size_t(pl.W0)]) + (y + 1 < pl.H0 && pl.L0.unk[q + size_t(pl.W0)]);
      if (n == 0) continue;
      ints_v.push_back(int32_t(q));
      ints_v.push_back(n);
      ++pc.ring_n;
    }
  prepare(r, pl, 2 * M + 8, ints_v);
  std::vector<uint8_t> ob((n0 + 3) / 4 * 4, 0);
  std::copy(pl.L0.unk.begin(), pl.L0.unk.end(), ob.begin());
  omega_box.ensure(ctx, ob.size(), S);
  upload(r, omega_box, ob.data(), ob.size());
  // Zeros: written now when host-visible (nothing recorded before uses these
  // buffers; no fill command, which llvmpipe runs by mapping the buffer).
  for (auto [b, bytes] : {std::pair<DevBuf*, size_t>{&work, pl.work_cells * 16}, {&slots, size_t(slot_words) * 4}}) {
    if (b->buf.mapped())
      std::memset(b->buf.mapped(), 0, bytes);
    else
      r.fill(b->buf, 0u, 0, bytes);
  }
  stats.setup_ms = ms_since(t_setup);

  pc.bx = pl.bx;
  pc.by = pl.by;
  pc.w0 = pl.W0;
  pc.h0 = pl.H0;
  pc.w1 = pl.lev[0].W;
  pc.f1_base = pl.meta[0][2] + pl.lev[0].W * pl.lev[0].H;
  pc.list_off = pl.meta[0][16];
  pc.list_n = pl.lev[0].unknowns;
  pc.ring = int(pl.ring);
  pc.slot = 2 * M;
  const std::vector<vk::Binding> b = {vk::Binding::buffer_of(frame),    vk::Binding::buffer_of(guide),
                                      vk::Binding::buffer_of(omega_box.buf), vk::Binding::buffer_of(u0.buf),
                                      vk::Binding::buffer_of(u0b.buf),  vk::Binding::buffer_of(work.buf),
                                      vk::Binding::buffer_of(slots.buf), vk::Binding::texel(ints.view)};
  auto groups = [](size_t n) { return uint32_t((n + 63) / 64); };
  r.timestamp("poisson");
  r.dispatch(*init_k[0], b, &pc, sizeof pc, groups(size_t(pc.ring_n)));  // ring sums
  r.dispatch(*init_k[1], b, &pc, sizeof pc, 1);                          // the boundary mean
  r.dispatch(*init_k[2], b, &pc, sizeof pc, groups(n0));                 // h's start
  r.dispatch(*init_k[3], b, &pc, sizeof pc, groups(size_t(pc.list_n)));  // level 1's right side
  if (opt.rule == VkPoissonOptions::Rule::kCertified) r.dispatch(*init_k[4], b, &pc, sizeof pc, groups(n0));
  // The start's boundary mean is computed on the device in integers (the
  // host's double quotient, then float); check it against the host's
  // arithmetic on the sums that come back with the first batch's slots.
  const size_t ring = pl.ring;
  auto check = [ring, M](const std::vector<uint32_t>& rs) {
    for (int c = 0; c < 3; ++c) {
      const int32_t sum = int32_t(rs[size_t(2 * M + 1 + c)]);
      const float want = float(double(sum) / double(ring));
      float got;
      std::memcpy(&got, &rs[size_t(2 * M + 4 + c)], 4);
      if (std::memcmp(&want, &got, 4) != 0)
        throw std::logic_error("VkPoisson::solve_device: the device's boundary mean differs from the host's (" +
                               std::to_string(got) + " vs " + std::to_string(want) + ")");
    }
  };
  iterate(r, pl, opt, stats, 0.0, nullptr, "poisson", "poisson.", check);
  compose();
}

VkPoisson::VkPoisson(vk::Context& ctx) : impl_(std::make_unique<Impl>(ctx)) {}
VkPoisson::~VkPoisson() = default;

Rgba8Image VkPoisson::solve(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
                            const VkPoissonOptions& opt, VkPoissonStats* stats) {
  const auto t0 = Clock::now();
  VkPoissonStats st;
  std::vector<float> h;
  int bx = 0, by = 0, W0 = 0, H0 = 0;
  Rgba8Image out = frame;
  if (impl_->run(frame, guide, omega, opt, st, h, bx, by, W0, H0)) {
    for (int y = 1; y < H0 - 1; ++y)
      for (int x = 1; x < W0 - 1; ++x) {
        const size_t p = size_t(y) * W0 + x;
        if (h[p * 4 + 3] == 0.0f) continue;
        const size_t P = size_t(y + by) * frame.width + size_t(x + bx);
        // opt.luma: the shader's float dot (poisson_compose.comp), written out.
        const float hy = h[p * 4] * 0.299f + h[p * 4 + 1] * 0.587f + h[p * 4 + 2] * 0.114f;
        for (int c = 0; c < 3; ++c) {
          const double hc = opt.luma ? double(hy) : double(h[p * 4 + c]);
          const double v = std::clamp(double(guide.px[P * 4 + c]) + hc, 0.0, 255.0);
          out.px[P * 4 + c] = uint8_t(std::lround(v));
        }
      }
  } else {
    st.converged = true;
  }
  st.wall_ms = ms_since(t0);
  if (stats) *stats = st;
  return out;
}

PoissonSolution VkPoisson::solve_float(const Rgba8Image& frame, const Rgba8Image& guide,
                                       const std::vector<uint8_t>& omega, const VkPoissonOptions& opt,
                                       VkPoissonStats* stats) {
  const auto t0 = Clock::now();
  VkPoissonStats st;
  std::vector<float> h;
  int bx = 0, by = 0, W0 = 0, H0 = 0;
  const bool any = impl_->run(frame, guide, omega, opt, st, h, bx, by, W0, H0);
  PoissonSolution sol = poisson_frame_solution(frame);
  if (any) {
    for (int y = 1; y < H0 - 1; ++y)
      for (int x = 1; x < W0 - 1; ++x) {
        const size_t p = size_t(y) * W0 + x;
        if (h[p * 4 + 3] == 0.0f) continue;
        const size_t P = size_t(y + by) * frame.width + size_t(x + bx);
        for (int c = 0; c < 3; ++c) sol.rgb[P * 3 + c] = double(guide.px[P * 4 + c]) + double(h[p * 4 + c]);
      }
  } else {
    st.converged = true;
  }
  st.wall_ms = ms_since(t0);
  if (stats) *stats = st;
  return sol;
}

void VkPoisson::solve_device(vk::Recorder& rec, const vk::Buffer& frame, const vk::Buffer& guide, int width,
                             int height, const std::vector<uint8_t>& omega, const vk::Buffer& out,
                             const VkPoissonOptions& opt, VkPoissonStats* stats) {
  const auto t0 = Clock::now();
  VkPoissonStats st;
  impl_->run_device(rec, frame, guide, width, height, omega, out, opt, st);
  st.wall_ms = ms_since(t0);
  if (stats) *stats = st;
}

}  // namespace im
