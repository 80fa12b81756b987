// Multigrid Poisson solve on Vulkan compute (see detail/poisson_vk.h).
#include "detail/poisson_vk.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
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
  if (omega.size() != n)
    throw std::invalid_argument("VkPoisson: omega has " + std::to_string(omega.size()) + " bytes, expected " +
                                std::to_string(n));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (omega[size_t(y) * w + x] && (x == 0 || y == 0 || x == w - 1 || y == h - 1))
        throw std::invalid_argument("VkPoisson: omega contains the border pixel (" + std::to_string(x) + "," +
                                    std::to_string(y) + ")");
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

}  // namespace

struct VkPoisson::Impl {
  vk::Context& ctx;
  vk::Kernel resid_full_k, resid_red_k, tile_k, coarse_k;
  vk::Recorder rec;
  DevBuf u0, u0b, work, st, dense, ints, slots;  // u0, u0b: level 0, ping-pong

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

  // Solves on Omega's box; returns false for an empty Omega. On return `h`
  // holds vec4 per level-0 cell (rgb = h, a = 1 in Omega) and (bx, by, W0,
  // H0) the box.
  bool run(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
           const VkPoissonOptions& opt, VkPoissonStats& stats, std::vector<float>& h, int& bx, int& by, int& W0,
           int& H0);

  void upload(const DevBuf& b, const void* src, size_t bytes) {
    if (b.buf.mapped())
      std::memcpy(b.buf.mapped(), src, bytes);  // unified memory (lavapipe): no staging copy
    else
      rec.upload(b.buf, src, bytes);
  }
};

bool VkPoisson::Impl::run(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& omega,
                          const VkPoissonOptions& opt, VkPoissonStats& stats, std::vector<float>& h, int& bx,
                          int& by, int& W0, int& H0) {
  if (opt.max_cycles < 0) throw std::invalid_argument("VkPoisson: max_cycles < 0");
  if (opt.first_batch < 1) throw std::invalid_argument("VkPoisson: first_batch < 1");
  if (opt.max_cycles > 1000) throw std::invalid_argument("VkPoisson: max_cycles > 1000");
  if (opt.coarse_pre < 0 || opt.coarse_pre > 4 || opt.coarse_post < 0 || opt.coarse_post > 4)
    throw std::invalid_argument("VkPoisson: coarse sweeps out of range 0..4");
  check_inputs(frame, guide, omega);
  const auto t_setup = Clock::now();
  const int w = frame.width, hh = frame.height;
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
  if (count == 0) return false;
  bx = x0 - 1;
  by = y0 - 1;
  W0 = x1 - x0 + 3;
  H0 = y1 - y0 + 3;
  if (W0 > kMaxBox || H0 > kMaxBox)
    throw std::invalid_argument("VkPoisson: Omega's bounding box is larger than " + std::to_string(kMaxBox - 2) +
                                " x " + std::to_string(kMaxBox - 2) + " pixels");
  const int m = std::min(x1 - x0 + 1, y1 - y0 + 1);
  const double B = double(m + 1) * double(m + 1) / 8.0;
  stats.bound_factor = B;

  // Level 0: h = f* - g on the box, boundary-mean start inside Omega.
  const size_t n0 = size_t(W0) * H0;
  h.assign(n0 * 4, 0.0f);
  Level L0;
  L0.W = W0;
  L0.H = H0;
  L0.unknowns = count;
  L0.unk.assign(n0, 0);
  L0.std_row.assign(n0, 0);
  L0.S = {0, -1, 0, -1, 4, -1, 0, -1, 0};
  for (int y = 0; y < H0; ++y)
    for (int x = 0; x < W0; ++x) {
      const size_t P = size_t(y + by) * w + size_t(x + bx), p = size_t(y) * W0 + x;
      for (int c = 0; c < 3; ++c) h[p * 4 + c] = float(int(frame.px[P * 4 + c]) - int(guide.px[P * 4 + c]));
      h[p * 4 + 3] = omega[P] ? 1.0f : 0.0f;
    }
  std::vector<int32_t> ints;  // level-0 tiles, then per coarse level its lists (see poisson_config.h)
  ints.reserve(size_t(count) + 256);
  double sum[3] = {0, 0, 0};
  size_t ring = 0;
  for (int y = 1; y < H0 - 1; ++y)
    for (int x = 1; x < W0 - 1; ++x) {
      const size_t p = size_t(y) * W0 + x;
      if (h[p * 4 + 3] == 0.0f) continue;
      L0.unk[p] = 1;
      const size_t q[4] = {p - 1, p + 1, p - W0, p + W0};
      int inner = 0;
      for (int i = 0; i < 4; ++i) {
        if (h[q[i] * 4 + 3] != 0.0f) {
          ++inner;
        } else {
          for (int c = 0; c < 3; ++c) sum[c] += h[q[i] * 4 + c];
          ++ring;
        }
      }
      L0.std_row[p] = inner == 4;
    }
  float init[3];
  for (int c = 0; c < 3; ++c) init[c] = float(sum[c] / double(ring));  // ring > 0: Omega has a boundary
  // h = init in Omega, and the level-0 tiles holding an Omega cell
  // (poisson_tile.comp).
  const int ntx = (W0 + PV_TILE - 1) / PV_TILE, nty = (H0 + PV_TILE - 1) / PV_TILE;
  const int tiles_off = int(ints.size());
  {
    std::vector<uint8_t> used(size_t(ntx) * nty, 0);
    for (int y = 1; y < H0 - 1; ++y)
      for (int x = 1; x < W0 - 1; ++x) {
        float* v = h.data() + (size_t(y) * W0 + x) * 4;
        if (v[3] == 0.0f) continue;
        for (int c = 0; c < 3; ++c) v[c] = init[c];
        used[size_t(y / PV_TILE) * ntx + size_t(x / PV_TILE)] = 1;
      }
    for (size_t t = 0; t < used.size(); ++t)
      if (used[t]) ints.push_back(int32_t(t));
  }
  const int tiles_n = int(ints.size()) - tiles_off;

  // Coarse hierarchy, its lists and metadata.
  std::vector<Level> lev;
  lev.push_back(coarsen(L0));
  while (lev.back().unknowns > PV_COARSEST_MAX && int(lev.size()) < PV_MAX_COARSE) lev.push_back(coarsen(lev.back()));
  const Level& CL = lev.back();
  if (CL.unknowns > PV_COARSEST_MAX) throw std::logic_error("VkPoisson: coarsest level too large");
  stats.levels = int(lev.size()) + 1;
  const int nlev = int(lev.size());
  std::vector<std::array<int32_t, PV_META>> meta(static_cast<size_t>(nlev));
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
  const int meta_off = int(ints.size());
  for (const auto& mt : meta) ints.insert(ints.end(), mt.begin(), mt.end());

  std::vector<float> stv((st_texels + 3 * size_t(nlev)) * 4, 0.0f);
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
  std::vector<float> dv(size_t(nc) * nc + 4, 0.0f);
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

  // Device buffers (kept between calls) and uploads.
  const int W1 = lev[0].W;
  const int max_cycles = opt.max_cycles;
  const bool certified = opt.rule == VkPoissonOptions::Rule::kCertified;
  // slots: [k] = max update of cycle k, [M + k] = max|r| after k cycles,
  // [2M - 1] = scratch (residuals that only feed the restriction).
  const int M = max_cycles + 2, scratch = 2 * M - 1;
  u0.ensure(ctx, n0 * 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
            VK_FORMAT_R32G32B32A32_SFLOAT);
  work.ensure(ctx, work_cells * 16,
              VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT |
                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
              VK_FORMAT_R32G32B32A32_SFLOAT);
  st.ensure(ctx, stv.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32G32B32A32_SFLOAT);
  dense.ensure(ctx, dv.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32_SFLOAT);
  ints.resize((ints.size() + 3) / 4 * 4, 0);
  this->ints.ensure(ctx, ints.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, VK_FORMAT_R32_SINT);
  slots.ensure(ctx, size_t(2 * M) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  u0b.ensure(ctx, n0 * 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
             VK_FORMAT_R32G32B32A32_SFLOAT);
  upload(u0, h.data(), n0 * 16);
  upload(u0b, h.data(), n0 * 16);  // the fixed cells, which the tile kernel never writes
  upload(st, stv.data(), stv.size() * 4);
  upload(dense, dv.data(), dv.size() * 4);
  upload(this->ints, ints.data(), ints.size() * 4);
  double r_start = 0;  // max|r| of the start
  // The work buffer starts at 0 except level 1's right side for the first
  // cycle: the restricted residual of the start (nonzero only next to
  // Omega's boundary), computed here, which saves a dispatch.
  {
    std::vector<float> staging;
    float* wv = static_cast<float*>(work.buf.mapped());
    if (!wv) {
      staging.assign(work_cells * 4, 0.0f);
      wv = staging.data();
    } else {
      std::memset(wv, 0, work_cells * 16);
    }
    const int W1c = lev[0].W, H1c = lev[0].H;
    float* f1 = wv + (size_t(meta[0][2]) + size_t(W1c) * H1c) * 4;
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

  FinePC fpc{};
  fpc.w0 = W0;
  fpc.h0 = H0;
  fpc.w1 = W1;
  fpc.u1_base = meta[0][2];
  fpc.f1_base = meta[0][2] + lev[0].W * lev[0].H;
  fpc.ntx = ntx;
  CoarsePC cpc{};
  cpc.nlev = nlev;
  cpc.meta_off = meta_off;
  cpc.nu1 = opt.coarse_pre;
  cpc.nu2 = opt.coarse_post;
  DevBuf* cur = &u0;  // the buffer holding the current iterate
  DevBuf* other = &u0b;
  const std::vector<vk::Binding> bco = {vk::Binding::texel(work.view), vk::Binding::texel(st.view),
                                        vk::Binding::texel(dense.view), vk::Binding::texel(this->ints.view)};
  auto mark = [&](const char* what) {
    if (opt.profile) rec.timestamp(what);
  };
  // Level-0 state: whether the iterate comes from a black half-sweep (then
  // black residuals are 0 up to rounding and the red-only residual kernel
  // suffices for the restriction) and whether f1 matches the iterate.
  bool after_black = false, f1_current = true;
  auto resid = [&](bool full, int slot) {
    mark("resid");
    fpc.slot = slot;
    fpc.list_off = meta[0][16];
    fpc.list_n = lev[0].unknowns;
    rec.dispatch(full || !after_black ? resid_full_k : resid_red_k,
                 {vk::Binding::texel(cur->view), vk::Binding::buffer_of(work.buf), vk::Binding::buffer_of(slots.buf),
                  vk::Binding::texel(this->ints.view)},
                 &fpc, sizeof fpc, PV_FINE_WGS);
    f1_current = true;
  };
  std::vector<uint32_t> rs(size_t(2 * M), 0);
  auto slot_value = [&](int k) {
    float f;
    std::memcpy(&f, &rs[size_t(k)], 4);
    return double(f);
  };
  int done = 0;
  int batch = opt.tol > 0 ? std::min(opt.first_batch, max_cycles) : max_cycles;
  double q_prev = certified ? B * r_start : -1;  // the rule's quantity at the end of the previous batch
  int prev_done = 0;
  for (;;) {
    if (opt.profile) batch = std::min(batch, 100);  // 4 timestamps a cycle
    if (!opt.profile) rec.timestamp("batch");
    for (int k = 1; k <= batch; ++k) {
      if (!f1_current) resid(false, scratch);
      mark("coarse");
      rec.dispatch(coarse_k, bco, &cpc, sizeof cpc, 1);
      mark("smooth");
      fpc.slot = done + k;
      fpc.list_off = tiles_off;
      fpc.list_n = tiles_n;
      rec.dispatch(tile_k,
                   {vk::Binding::texel(cur->view), vk::Binding::buffer_of(other->buf), vk::Binding::texel(work.view),
                    vk::Binding::texel(this->ints.view), vk::Binding::buffer_of(slots.buf)},
                   &fpc, sizeof fpc, PV_TILE_WGS);
      std::swap(cur, other);
      after_black = true;
      f1_current = false;
    }
    if (certified) resid(true, M + done + batch);
    rec.download(slots.buf, rs.data(), size_t(2 * M) * 4);
    rec.download(cur->buf, h.data(), n0 * 16);
    rec.submit();
    stats.gpu_ms += rec.gpu_ms_total();
    for (const auto& sg : rec.stages()) {
      if (sg.label == std::string("resid")) stats.gpu_ms_resid += sg.ms;
      if (sg.label == std::string("coarse")) stats.gpu_ms_coarse += sg.ms;
      if (sg.label == std::string("smooth")) stats.gpu_ms_smooth += sg.ms;
    }
    ++stats.submits;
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
  return true;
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
        for (int c = 0; c < 3; ++c) {
          const double v = std::clamp(double(guide.px[P * 4 + c]) + double(h[p * 4 + c]), 0.0, 255.0);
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

}  // namespace im
