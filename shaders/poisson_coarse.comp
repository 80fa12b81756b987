#version 450
// The coarse part of one V-cycle, levels 1..nlev, in ONE workgroup (the
// levels are small: one dispatch instead of dozens). Level 1's right side
// f1 comes from poisson_resid.comp or the host (and u1 = 0); on return u1
// holds the coarse correction that poisson_tile.comp interpolates to
// level 0. Per level l < nlev: nu1 4-colour Gauss-Seidel sweeps on the
// Galerkin 9-point stencil, residual, restriction P^T to level l + 1 (which
// also resets u_{l+1} to 0); the coarsest level is solved exactly with its
// dense inverse; going up: bilinear prolongation and nu2 sweeps (colours in
// reverse order).
// (Tried and dropped: block Gauss-Seidel on register tiles, which reads less
// but converged worse per cycle and took lavapipe's LLVM 6 to 40 s to
// compile; and 5-point interior rows, barely cheaper because a divergent
// branch runs both sides on lavapipe.)
// Loop trip counts: every loop walks a cell list with stride PV_COARSE_WG.
// lavapipe cuts an invocation's loops after 65,535 iterations IN TOTAL (one
// counter for all loops of the shader); poisson_vk.cpp checks the total for
// each solve before recording (coarse_loop_iterations()).
#include "poisson_config.h"
layout(local_size_x_id = 0) in;  // PV_COARSE_WG (specialization constant 0)
#define WG int(gl_WorkGroupSize.x)
layout(binding = 0, rgba32f) uniform coherent imageBuffer Work;  // storage texel buffer
layout(binding = 1) uniform samplerBuffer St;     // RGBA32F stencils, 3 texels a cell
layout(binding = 2) uniform samplerBuffer Dense;  // R32F: coarsest inverse, row-major n x n
layout(binding = 3) uniform isamplerBuffer Ints;  // lists and per-level metadata
layout(push_constant) uniform PC { PV_COARSE_PC_FIELDS } pc;

void sync() {
  memoryBarrierImage();
  barrier();
}
vec3 ld(int i) { return imageLoad(Work, i).rgb; }
void st4(int i, vec3 v) { imageStore(Work, i, vec4(v, 0.0)); }
int meta(int l, int k) { return texelFetch(Ints, pc.meta_off + PV_META * l + k).x; }

struct Row {
  vec4 a0, a1, a2;  // (a00 a01 a02 a10) (a11 a12 a20 a21) (a22 1/a11 0 0)
};
Row interior_row(int l) {  // the level's interior row S (3 texels at meta entry 19)
  int s = meta(l, 19);
  return Row(texelFetch(St, s), texelFetch(St, s + 1), texelFetch(St, s + 2));
}
Row row_at(int st, int p) {
  return Row(texelFetch(St, st + 3 * p), texelFetch(St, st + 3 * p + 1), texelFetch(St, st + 3 * p + 2));
}

// sum over the 8 neighbours k != p of a_k u_k (p is never on the grid's edge).
vec3 off_centre(int q, int W, Row a) {
  return ((a.a0.x * ld(q - W - 1) + a.a0.y * ld(q - W)) + (a.a0.z * ld(q - W + 1) + a.a0.w * ld(q - 1))) +
         ((a.a1.y * ld(q + 1) + a.a1.z * ld(q + W - 1)) + (a.a1.w * ld(q + W) + a.a2.x * ld(q + W + 1)));
}

// One Gauss-Seidel pass over the unknowns of colour c = (y % 2) * 2 + x % 2
// of level l (a colour's 8 neighbours all have other colours):
// u_p = (f_p - sum_{k != p} a_k u_k) / a_pp. The list holds first the cells
// whose row is the level's interior row S (read once, not per cell: a
// separate loop, because a divergent branch would run both sides), then the
// others.
void gs_colour(int l, int c) {
  int W = meta(l, 0), H = meta(l, 1), ub = meta(l, 2), st = meta(l, 3);
  int off = meta(l, 4 + 3 * c), n = meta(l, 5 + 3 * c), ns = meta(l, 6 + 3 * c);
  Row S = interior_row(l);
  for (int t = int(gl_LocalInvocationID.x); t < ns; t += WG) {
    int p = texelFetch(Ints, off + t).x;
    st4(ub + p, (ld(ub + W * H + p) - off_centre(ub + p, W, S)) * S.a2.y);
  }
  for (int t = ns + int(gl_LocalInvocationID.x); t < n; t += WG) {
    int p = texelFetch(Ints, off + t).x;
    Row a = row_at(st, p);
    st4(ub + p, (ld(ub + W * H + p) - off_centre(ub + p, W, a)) * a.a2.y);
  }
}

void sweep(int l, bool reverse) {
  for (int k = 0; k < 4; ++k) {
    gs_colour(l, reverse ? 3 - k : k);
    sync();
  }
}

void residual(int l) {
  int W = meta(l, 0), H = meta(l, 1), ub = meta(l, 2), st = meta(l, 3);
  int off = meta(l, 16), n = meta(l, 17), ns = meta(l, 18);
  Row S = interior_row(l);
  for (int t = int(gl_LocalInvocationID.x); t < ns; t += WG) {
    int p = texelFetch(Ints, off + t).x;
    st4(ub + 2 * W * H + p, ld(ub + W * H + p) - off_centre(ub + p, W, S) - S.a1.x * ld(ub + p));
  }
  for (int t = ns + int(gl_LocalInvocationID.x); t < n; t += WG) {
    int p = texelFetch(Ints, off + t).x;
    Row a = row_at(st, p);
    st4(ub + 2 * W * H + p, ld(ub + W * H + p) - off_centre(ub + p, W, a) - a.a1.x * ld(ub + p));
  }
}

// f_{l+1} = P^T r_l (weights 1, 1/2, 1/4 around (2I, 2J)) and u_{l+1} = 0 on
// the unknowns of level l + 1 (interior cells: 2I +- 1, 2J +- 1 lie inside
// level l; fixed level-l cells have r = 0).
void restrict_to(int l) {
  int W = meta(l, 0), rb = meta(l, 2) + 2 * W * meta(l, 1);
  int Wc = meta(l + 1, 0), ubc = meta(l + 1, 2), nc = Wc * meta(l + 1, 1);
  int off = meta(l + 1, 16), n = meta(l + 1, 17);
  for (int t = int(gl_LocalInvocationID.x); t < n; t += WG) {
    int q = texelFetch(Ints, off + t).x;
    int c = rb + (2 * (q / Wc)) * W + 2 * (q % Wc);
    vec3 acc = ld(c) + 0.5 * ((ld(c - 1) + ld(c + 1)) + (ld(c - W) + ld(c + W))) +
               0.25 * ((ld(c - W - 1) + ld(c - W + 1)) + (ld(c + W - 1) + ld(c + W + 1)));
    st4(ubc + nc + q, acc);
    st4(ubc + q, vec3(0.0));
  }
}

// u_l += P u_{l+1} on the unknowns of level l.
void prolong_to(int l) {
  int W = meta(l, 0), ub = meta(l, 2), off = meta(l, 16), n = meta(l, 17);
  int Wc = meta(l + 1, 0), ubc = meta(l + 1, 2);
  for (int t = int(gl_LocalInvocationID.x); t < n; t += WG) {
    int p = texelFetch(Ints, off + t).x;
    int x = p % W, y = p / W;
    int i0 = x >> 1, i1 = (x + 1) >> 1, j0 = y >> 1, j1 = (y + 1) >> 1;
    vec3 e = 0.25 * ((ld(ubc + j0 * Wc + i0) + ld(ubc + j0 * Wc + i1)) +
                     (ld(ubc + j1 * Wc + i0) + ld(ubc + j1 * Wc + i1)));
    st4(ub + p, ld(ub + p) + e);
  }
}

// u = A^-1 f on the coarsest level (n <= PV_COARSEST_MAX unknowns; unknown
// i is entry i of its list).
void coarsest(int l) {
  int W = meta(l, 0), H = meta(l, 1), ub = meta(l, 2), off = meta(l, 16), n = meta(l, 17);
  for (int i = int(gl_LocalInvocationID.x); i < n; i += WG) {
    vec3 acc = vec3(0.0);
    for (int j = 0; j < n; ++j) acc += texelFetch(Dense, i * n + j).x * ld(ub + W * H + texelFetch(Ints, off + j).x);
    st4(ub + texelFetch(Ints, off + i).x, acc);
  }
}

void main() {
  int nl = min(pc.nlev, PV_MAX_COARSE);
  if (nl < 1) return;
  for (int l = 0; l < nl - 1; ++l) {
    for (int s = 0; s < pc.nu1; ++s) sweep(l, false);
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
    for (int s = 0; s < pc.nu2; ++s) sweep(l, true);
  }
}
