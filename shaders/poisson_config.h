// Shared by C++ (src/detail/poisson_vk.cpp) and GLSL (shaders/poisson_*.comp):
// the multigrid Poisson solve of the seamless transition. See
// src/detail/poisson_vk.h for the method and the stopping rule.
//
// Data (float RGBA = vec4 per grid cell):
// - Level 0: the bounding box of Omega grown by one pixel, row-major, w0 x h0
//   cells, in two buffers (ping-pong); rgb = h = f - g (levels), a = 1 inside
//   Omega (unknown), 0 outside (fixed Dirichlet value f* - g).
// - Coarse levels l = 1..nlev of W x H = (W_{l-1} / 2 + 1) x (H_{l-1} / 2 + 1)
//   cells; coarse cell (I, J) sits on fine cell (2I, 2J). In the "work"
//   buffer each has three arrays of W*H vec4 from `base`: u (correction) at
//   base, f (right side) at base + W*H, r (residual) at base + 2*W*H; the
//   host writes it before a solve (zeros, and level 1's f for the first
//   cycle) and fixed cells are never written on the device.
//   Galerkin 9-point stencils in a texel buffer, 3 texels a cell from `st`:
//   (a00 a01 a02 a10) (a11 a12 a20 a21) (a22 1/a11 0 0), a_{dy+1, dx+1} the
//   coefficient of neighbour (x + dx, y + dy).
// - "ints" (R32I texel buffer): the level-0 tiles holding an Omega cell
//   (tile index ty * ntx + tx), cell lists (row-major order) and, per coarse
//   level l, PV_META ints at meta_off + PV_META * (l - 1):
//   W, H, base, st, then (offset, count, count with the interior row) of
//   the unknown cells of colour c = (y % 2) * 2 + (x % 2) for c = 0..3, the
//   same for all its unknown cells, then the texel offset of its interior
//   row S. Each list holds the interior-row cells first.
#ifndef INNERMOUTH_POISSON_CONFIG_H
#define INNERMOUTH_POISSON_CONFIG_H

// poisson_resid.comp: PV_FINE_WGS workgroups of PV_FINE_LOCAL invocations,
// each walking the level-1 unknowns with a grid stride. (On lavapipe every
// 8-wide invocation group costs about 0.2 us even when it does nothing, so
// few invocations that loop are much cheaper than one per cell.)
#define PV_FINE_LOCAL 32
#define PV_FINE_WGS 4
// poisson_tile.comp: tiles of PV_TILE x PV_TILE level-0 cells (even), one
// invocation a tile at a time; PV_TILE_WGS workgroups of PV_TILE_LOCAL.
#define PV_TILE 8
#define PV_TILE_LOCAL 8
#define PV_TILE_WGS 8
// poisson_coarse.comp runs as ONE workgroup of this many invocations: one
// 8-wide group, so its many barriers cost next to nothing.
#define PV_COARSE_WG 8
// Coarse levels at most (level 1 .. PV_MAX_COARSE).
#define PV_MAX_COARSE 7
// The coarsest level is solved exactly (dense inverse) when it has at most
// this many unknowns.
#define PV_COARSEST_MAX 64
#define PV_META 20

// Push constants of poisson_resid.comp and poisson_tile.comp (48 bytes).
#define PV_FINE_PC_FIELDS \
  int w0; int w1; int u1_base; int f1_base; \
  int list_off; int list_n; int pad0; int slot; \
  int h0; int ntx; int pad2; int pad3;

// Push constants of poisson_coarse.comp (32 bytes).
#define PV_COARSE_PC_FIELDS \
  int nlev; int meta_off; int nu1; int nu2; \
  int pad0; int pad1; int pad2; int pad3;

// Push constants of poisson_init.comp and poisson_compose.comp (64 bytes):
// the image width (and height: h_img), the box origin and size, level 1's
// width and its f1 base, the level-1 unknown list, the ring list (pairs box
// cell, multiplicity), the ring count and the first of the start's slots.
#define PV_INIT_PC_FIELDS \
  int w; int bx; int by; int w0; \
  int h0; int w1; int f1_base; int list_off; \
  int list_n; int ring_off; int ring_n; int ring; \
  int slot; int h_img; int luma; int pad1;

#endif
