// Shared by C++ (src/detail/poisson_vk.cpp) and GLSL (shaders/poisson_*.comp):
// the multigrid Poisson solve of the seamless transition. See
// src/detail/poisson_vk.h for the method and the stopping rule.
//
// Data (all float RGBA = vec4, one per grid cell):
// - Level 0 ("U0"): the bounding box of Omega grown by one pixel, row-major,
//   w0 x h0 cells; rgb = h = f - g (levels), a = 1 inside Omega (unknown),
//   0 outside (fixed Dirichlet value f* - g).
// - Coarse levels l = 1..nlev, l-th of size W x H = (W_{l-1} / 2 + 1) x
//   (H_{l-1} / 2 + 1); coarse cell (I, J) sits on fine cell (2I, 2J). In the
//   "work" buffer each level has three arrays of W*H vec4 starting at `base`:
//   u (correction) at base, f (right side) at base + W*H, r (residual) at
//   base + 2*W*H. Stencils (Galerkin, 9-point) in a texel buffer, 3 texels a
//   cell from `st`: (a00 a01 a02 a10) (a11 a12 a20 a21) (a22 1/a11 0 0) with
//   a_{dy+1, dx+1} the coefficient of the neighbour (x+dx, y+dy); a11 = 0 for a
//   fixed cell (outside the coarse domain, value 0).
#ifndef INNERMOUTH_POISSON_CONFIG_H
#define INNERMOUTH_POISSON_CONFIG_H

// Invocations per workgroup of poisson_resid.comp (one per level-1 cell).
#define PV_LOCAL 64
// poisson_smooth.comp: x = pairs of fine cells of one row, y = rows.
#define PV_SMOOTH_X 16
#define PV_SMOOTH_Y 4
// poisson_coarse.comp runs as ONE workgroup of this many invocations (the
// whole coarse part of a V-cycle in one dispatch).
#define PV_COARSE_WG 256
// Coarse levels at most (level 1 .. PV_MAX_COARSE).
#define PV_MAX_COARSE 7
// The coarsest level is solved exactly (dense inverse) when it has at most
// this many unknowns.
#define PV_COARSEST_MAX 64
// 4-colour Gauss-Seidel sweeps before / after the coarse correction on the
// coarse levels (inside poisson_coarse.comp).
#define PV_NU1 1
#define PV_NU2 1

// Push constants of poisson_resid.comp and poisson_smooth.comp (48 bytes).
#define PV_FINE_PC_FIELDS \
  int w0; int h0; int w1; int h1; \
  int color; int prolong; int slot; int u1_base; \
  int f1_base; int pad0; int pad1; int pad2;

// Push constants of poisson_coarse.comp (128 bytes). lev[i] = (W, H, base,
// st) of coarse level i + 1.
#define PV_COARSE_PC_FIELDS \
  int nlev; int n_coarsest; int idx_off; int pad0; \
  ivec4 lev[PV_MAX_COARSE];

#endif
