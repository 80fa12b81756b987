#version 450
// Level 0 (h form, right side 0): the residual r = sum_{q in N_p} h_q - 4 h_p
// at the Omega cells, restricted to level 1 (P^T: weights 1, 1/2, 1/4 around
// (2I, 2J)) as level 1's right side f1, and u1 = 0, for every level-1
// unknown (the list at list_off). The max |r| over Omega and R, G, B goes to
// slots[slot] (float bits; atomicMax, r >= 0).
// RED_ONLY (specialization constant 1): the iterate comes from a black
// half-sweep, so black residuals are 0 (up to rounding) and only the 5 red
// cells of each 3 x 3 window are evaluated (17 reads instead of 25).
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "poisson_config.h"
layout(local_size_x_id = 0) in;  // PV_FINE_LOCAL (specialization constant 0)
layout(constant_id = 1) const int RED_ONLY = 0;
layout(binding = 0) uniform samplerBuffer U0;                       // RGBA32F, w0*h0
layout(std430, binding = 1) writeonly buffer Work { vec4 work[]; };
layout(std430, binding = 2) buffer Slots { uint slots[]; };
layout(binding = 3) uniform isamplerBuffer Ints;                    // cell lists
layout(push_constant) uniform PC { PV_FINE_PC_FIELDS } pc;

void main() {
  int stride = int(gl_NumWorkGroups.x * gl_WorkGroupSize.x);
  float m = 0.0;
  for (int t = int(gl_GlobalInvocationID.x); t < pc.list_n; t += stride) {
    int q = texelFetch(Ints, pc.list_off + t).x;  // a level-1 unknown
    int I = q % pc.w1, J = q / pc.w1;
    // Level-1 unknowns are interior (1 <= I <= w1 - 2): the 5 x 5 window
    // starts inside level 0; its last column / row may pass the edge by one
    // (w0 or h0 even): it is clamped, and is then only the neighbour of a
    // fixed (edge) cell, which is skipped.
    int c = (2 * J) * pc.w0 + 2 * I;
    int xr = min(2, pc.w0 - 1 - 2 * I), yr = min(2, pc.h0 - 1 - 2 * J);
    vec4 v[5][5];
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        bool need = (dx != -2 && dx != 2) || (dy != -2 && dy != 2);  // corners never needed
        if (RED_ONLY != 0) need = need && ((((dx + dy) & 1) != 0) || (abs(dx) <= 1 && abs(dy) <= 1));
        v[dy + 2][dx + 2] = need ? texelFetch(U0, c + min(dy, yr) * pc.w0 + min(dx, xr)) : vec4(0.0);
      }
    vec3 acc = vec3(0.0);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (RED_ONLY != 0 && ((dx + dy) & 1) != 0) continue;
        vec4 ce = v[dy + 2][dx + 2];
        if (ce.a > 0.5) {
          vec3 r = (v[dy + 2][dx + 1].rgb + v[dy + 2][dx + 3].rgb) + (v[dy + 1][dx + 2].rgb + v[dy + 3][dx + 2].rgb) -
                   4.0 * ce.rgb;
          acc += ((dx == 0 ? 1.0 : 0.5) * (dy == 0 ? 1.0 : 0.5)) * r;
          vec3 a = abs(r);
          m = max(m, max(a.r, max(a.g, a.b)));
        }
      }
    work[pc.f1_base + q] = vec4(acc, 0.0);
    work[pc.u1_base + q] = vec4(0.0);
  }
  float sm = subgroupMax(m);
  if (subgroupElect()) atomicMax(slots[pc.slot], floatBitsToUint(sm));
}
