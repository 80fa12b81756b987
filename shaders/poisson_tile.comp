#version 450
// One V(0,1) post-smoothing step on level 0, fused: coarse-grid correction
// (bilinear interpolation of level 1's u1) + red half-sweep + black
// half-sweep, h form, tile by tile in registers. A tile is PV_TILE x PV_TILE
// cells; it reads its cells and a 2-cell halo once (the black cells of the
// halo with the correction applied, the red cells within 1 recomputed), so
// one dispatch replaces three and each cell is read about 3 times instead of
// 9. Reads `src` (h^{k-1}), writes the Omega cells of its tile into `dst`
// (h^k; ping-pong, because tiles read each other's cells). The max
// |h^k - h^{k-1}| over the tile's Omega cells goes to slots[slot].
// Red cells: (x + y) even; tile origins are multiples of PV_TILE (even), so
// the colour and the level-1 cells a cell interpolates from are known at
// compile time from its position in the tile (all loops are unrolled).
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_EXT_control_flow_attributes : require
#include "poisson_config.h"
layout(local_size_x_id = 0) in;  // PV_TILE_LOCAL (specialization constant 0)
layout(binding = 0) uniform samplerBuffer Src;                     // RGBA32F, w0*h0
layout(std430, binding = 1) writeonly buffer Dst { vec4 dst[]; };  // RGBA32F, w0*h0
layout(binding = 2) uniform samplerBuffer Work;                    // RGBA32F: u1 at u1_base
layout(binding = 3) uniform isamplerBuffer Ints;                   // tile list
layout(std430, binding = 4) buffer Slots { uint slots[]; };
layout(push_constant) uniform PC { PV_FINE_PC_FIELDS } pc;

#define R (PV_TILE + 4)       // region side: the tile and a 2-cell halo
#define C (PV_TILE / 2 + 3)   // level-1 cells covering the region

void main() {
  int stride = int(gl_NumWorkGroups.x * gl_WorkGroupSize.x);
  float m = 0.0;
  for (int t = int(gl_GlobalInvocationID.x); t < pc.list_n; t += stride) {
    int tile = texelFetch(Ints, pc.list_off + t).x;
    int x0 = (tile % pc.ntx) * PV_TILE, y0 = (tile / pc.ntx) * PV_TILE;
    // Region cell (i, j) is (x0 - 2 + i, y0 - 2 + j); reads are clamped to
    // the box (a clamped cell is the box's fixed edge, used only as the
    // neighbour of a fixed cell).
    vec4 v[R][R];
    [[unroll]] for (int j = 0; j < R; ++j) {
      int y = clamp(y0 - 2 + j, 0, pc.h0 - 1);
      [[unroll]] for (int i = 0; i < R; ++i) v[j][i] = texelFetch(Src, y * pc.w0 + clamp(x0 - 2 + i, 0, pc.w0 - 1));
    }
    // Level-1 cells (x0/2 - 1 + a, y0/2 - 1 + b), clamped to the level-1
    // grid (an Omega cell only interpolates from cells inside it).
    vec3 c[C][C];
    [[unroll]] for (int b = 0; b < C; ++b) {
      int yy = clamp(y0 / 2 - 1 + b, 0, pc.h0 / 2);
      [[unroll]] for (int a = 0; a < C; ++a)
        c[b][a] = texelFetch(Work, pc.u1_base + yy * pc.w1 + clamp(x0 / 2 - 1 + a, 0, pc.w1 - 1)).rgb;
    }
    // Black cells of the region with the correction (Omega cells only).
    vec3 cb[R][R];
    [[unroll]] for (int j = 0; j < R; ++j)
      [[unroll]] for (int i = 0; i < R; ++i) {
        if (((i + j) & 1) == 0) continue;
        // x = x0 - 2 + i: x >> 1 = x0/2 + ((i - 2) >> 1), (x + 1) >> 1 = x0/2 + ((i - 1) >> 1)
        int a0 = ((i - 2) >> 1) + 1, a1 = ((i - 1) >> 1) + 1, b0 = ((j - 2) >> 1) + 1, b1 = ((j - 1) >> 1) + 1;
        vec3 e = 0.25 * ((c[b0][a0] + c[b0][a1]) + (c[b1][a0] + c[b1][a1]));
        cb[j][i] = v[j][i].rgb + v[j][i].a * e;
      }
    // New red cells within 1 of the tile.
    vec3 nr[R][R];
    [[unroll]] for (int j = 1; j < R - 1; ++j)
      [[unroll]] for (int i = 1; i < R - 1; ++i) {
        if (((i + j) & 1) != 0) continue;
        vec3 s = (cb[j][i - 1] + cb[j][i + 1]) + (cb[j - 1][i] + cb[j + 1][i]);
        nr[j][i] = v[j][i].a > 0.5 ? 0.25 * s : v[j][i].rgb;
      }
    // The tile: new black cells from the new red ones; write the Omega cells.
    [[unroll]] for (int j = 2; j < R - 2; ++j)
      [[unroll]] for (int i = 2; i < R - 2; ++i) {
        vec3 nv;
        if (((i + j) & 1) == 0) {
          nv = nr[j][i];
        } else {
          nv = 0.25 * ((nr[j][i - 1] + nr[j][i + 1]) + (nr[j - 1][i] + nr[j + 1][i]));
        }
        int x = x0 - 2 + i, y = y0 - 2 + j;
        if (v[j][i].a > 0.5 && x < pc.w0 && y < pc.h0) {  // Omega cells lie inside the box
          vec3 d = abs(nv - v[j][i].rgb);
          m = max(m, max(d.r, max(d.g, d.b)));
          dst[y * pc.w0 + x] = vec4(nv, 1.0);
        }
      }
  }
  float sm = subgroupMax(m);
  if (subgroupElect()) atomicMax(slots[pc.slot], floatBitsToUint(sm));
}
