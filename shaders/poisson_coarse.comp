#version 450
// The coarse part of one V-cycle, levels 1..nlev, in ONE workgroup (the
// levels are small; one dispatch instead of a dozen). Level 1's right side
// f1 comes from poisson_resid.comp (u1 = 0); on return u1 holds the coarse
// correction that poisson_smooth.comp (prolong) interpolates to level 0.
// Per level l < nlev: PV_NU1 4-colour Gauss-Seidel sweeps on the Galerkin
// 9-point stencil, residual, full-weighting restriction to l + 1 (which also
// resets u_{l+1} to 0); the coarsest level is solved exactly with its dense
// inverse; going up: bilinear prolongation and PV_NU2 sweeps.
// Loop trip counts: each cell loop makes ceil(cells / PV_COARSE_WG) <= 64
// iterations for the largest allowed level 1 (129 x 129 cells... see
// poisson_vk.cpp), far below lavapipe's 65,535 cut.
#include "poisson_config.h"
layout(local_size_x = PV_COARSE_WG) in;
layout(std430, binding = 0) coherent buffer Work { vec4 work[]; };
layout(binding = 1) uniform samplerBuffer St;      // RGBA32F stencils, 3 texels a cell
layout(binding = 2) uniform samplerBuffer Dense;   // R32F: coarsest inverse, row-major n x n
layout(binding = 3) uniform isamplerBuffer DIdx;   // R32I: cell of unknown i at idx_off + i
layout(push_constant) uniform PC { PV_COARSE_PC_FIELDS } pc;

void sync() {
  memoryBarrierBuffer();
  barrier();
}

vec3 apply(int ub, int st, int p, int W, out vec4 s2) {
  vec4 s0 = texelFetch(St, st + 3 * p), s1 = texelFetch(St, st + 3 * p + 1);
  s2 = texelFetch(St, st + 3 * p + 2);
  int q = ub + p;
  return ((s0.x * work[q - W - 1].rgb + s0.y * work[q - W].rgb) + (s0.z * work[q - W + 1].rgb + s0.w * work[q - 1].rgb)) +
         ((s1.x * work[q].rgb + s1.y * work[q + 1].rgb) + (s1.z * work[q + W - 1].rgb + s1.w * work[q + W].rgb)) +
         s2.x * work[q + W + 1].rgb;
}

bool unknown(int st, int p) { return texelFetch(St, st + 3 * p + 1).x != 0.0; }

// Gauss-Seidel on the cells (x, y) with x % 2 == cx, y % 2 == cy of level l.
void gs_colour(int l, int cx, int cy) {
  int W = pc.lev[l].x, H = pc.lev[l].y, ub = pc.lev[l].z, st = pc.lev[l].w;
  int nx = (W - cx + 1) / 2, ny = (H - cy + 1) / 2;
  for (int t = int(gl_LocalInvocationID.x); t < nx * ny; t += PV_COARSE_WG) {
    int x = 2 * (t % nx) + cx, y = 2 * (t / nx) + cy, p = y * W + x;
    if (!unknown(st, p)) continue;  // fixed cells (the grid's edge included) keep u = 0
    vec4 s2;
    vec3 au = apply(ub, st, p, W, s2);
    vec3 f = work[ub + W * H + p].rgb;
    work[ub + p] = vec4(work[ub + p].rgb + (f - au) * s2.y, 0.0);
  }
}

void sweep(int l, bool reverse) {
  for (int c = 0; c < 4; ++c) {
    int k = reverse ? 3 - c : c;
    gs_colour(l, k & 1, k >> 1);
    sync();
  }
}

void residual(int l) {
  int W = pc.lev[l].x, H = pc.lev[l].y, ub = pc.lev[l].z, st = pc.lev[l].w, n = W * H;
  for (int p = int(gl_LocalInvocationID.x); p < n; p += PV_COARSE_WG) {
    vec3 r = vec3(0.0);
    if (unknown(st, p)) {
      vec4 s2;
      r = work[ub + n + p].rgb - apply(ub, st, p, W, s2);
    }
    work[ub + 2 * n + p] = vec4(r, 0.0);
  }
}

// f_{l+1} = P^T r_l (weights 1, 1/2, 1/4 around (2I, 2J)), u_{l+1} = 0.
void restrict_to(int l) {
  int W = pc.lev[l].x, H = pc.lev[l].y, rb = pc.lev[l].z + 2 * W * H;
  int Wc = pc.lev[l + 1].x, Hc = pc.lev[l + 1].y, ubc = pc.lev[l + 1].z, stc = pc.lev[l + 1].w, nc = Wc * Hc;
  for (int q = int(gl_LocalInvocationID.x); q < nc; q += PV_COARSE_WG) {
    vec3 acc = vec3(0.0);
    if (unknown(stc, q)) {  // interior coarse cell: 2I +- 1 and 2J +- 1 lie inside level l
      int I = q % Wc, J = q / Wc, c = rb + (2 * J) * W + 2 * I;
      acc = work[c].rgb + 0.5 * ((work[c - 1].rgb + work[c + 1].rgb) + (work[c - W].rgb + work[c + W].rgb)) +
            0.25 * ((work[c - W - 1].rgb + work[c - W + 1].rgb) + (work[c + W - 1].rgb + work[c + W + 1].rgb));
    }
    work[ubc + nc + q] = vec4(acc, 0.0);
    work[ubc + q] = vec4(0.0);
  }
}

// u_l += P u_{l+1} on the unknown cells of level l.
void prolong_to(int l) {
  int W = pc.lev[l].x, H = pc.lev[l].y, ub = pc.lev[l].z, st = pc.lev[l].w;
  int Wc = pc.lev[l + 1].x, ubc = pc.lev[l + 1].z;
  for (int p = int(gl_LocalInvocationID.x); p < W * H; p += PV_COARSE_WG) {
    if (!unknown(st, p)) continue;
    int x = p % W, y = p / W;
    int i0 = x >> 1, i1 = (x + 1) >> 1, j0 = y >> 1, j1 = (y + 1) >> 1;
    vec3 e = 0.25 * ((work[ubc + j0 * Wc + i0].rgb + work[ubc + j0 * Wc + i1].rgb) +
                     (work[ubc + j1 * Wc + i0].rgb + work[ubc + j1 * Wc + i1].rgb));
    work[ub + p] = vec4(work[ub + p].rgb + e, 0.0);
  }
}

// u = A^-1 f on the coarsest level (n <= PV_COARSEST_MAX unknowns).
void coarsest(int l) {
  int W = pc.lev[l].x, H = pc.lev[l].y, ub = pc.lev[l].z, n = pc.n_coarsest;
  int i = int(gl_LocalInvocationID.x);
  if (i < n) {
    vec3 acc = vec3(0.0);
    for (int j = 0; j < n; ++j) acc += texelFetch(Dense, i * n + j).x * work[ub + W * H + texelFetch(DIdx, pc.idx_off + j).x].rgb;
    work[ub + texelFetch(DIdx, pc.idx_off + i).x] = vec4(acc, 0.0);
  }
}

void main() {
  int nl = min(pc.nlev, PV_MAX_COARSE);
  if (nl < 1) return;
  for (int l = 0; l < nl - 1; ++l) {
    for (int s = 0; s < PV_NU1; ++s) sweep(l, false);
    residual(l);
    sync();
    restrict_to(l);
    sync();
  }
  coarsest(nl - 1);
  sync();
  for (int l = nl - 2; l >= 0; --l) {
    prolong_to(l);
    sync();
    for (int s = 0; s < PV_NU2; ++s) sweep(l, true);
  }
}
