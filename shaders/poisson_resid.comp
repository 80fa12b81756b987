#version 450
// One V-cycle step on level 0 (h form, right side 0): the residual
// r = sum_{q in N_p} h_q - 4 h_p at every Omega cell, restricted to level 1
// (full weighting times 4 = P^T: weights 1, 1/2, 1/4), written as level 1's
// right side f1; level 1's correction u1 is reset to 0. The max |r| over
// Omega and R, G, B goes to slots[slot] (float bits, atomicMax: r >= 0).
// One invocation per level-1 cell (I, J); it reads the 5 x 5 fine window
// around (2I, 2J).
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "poisson_config.h"
layout(local_size_x = PV_LOCAL) in;
layout(binding = 0) uniform samplerBuffer U0;             // RGBA32F, w0*h0
layout(std430, binding = 1) writeonly buffer Work { vec4 work[]; };
layout(std430, binding = 2) buffer Slots { uint slots[]; };
layout(push_constant) uniform PC { PV_FINE_PC_FIELDS } pc;

void main() {
  int id = int(gl_GlobalInvocationID.x);
  float m = 0.0;
  if (id < pc.w1 * pc.h1) {
    int I = id % pc.w1, J = id / pc.w1;
    vec4 v[5][5];
    // Clamped reads: a clamped cell lies on the outer ring of level 0 (fixed),
    // and is only used as a neighbour of a cell that is skipped.
    for (int dy = 0; dy < 5; ++dy)
      for (int dx = 0; dx < 5; ++dx) {
        int x = clamp(2 * I - 2 + dx, 0, pc.w0 - 1), y = clamp(2 * J - 2 + dy, 0, pc.h0 - 1);
        v[dy][dx] = texelFetch(U0, y * pc.w0 + x);
      }
    vec3 acc = vec3(0.0);
    for (int dy = 1; dy <= 3; ++dy)
      for (int dx = 1; dx <= 3; ++dx) {
        int x = 2 * I - 2 + dx, y = 2 * J - 2 + dy;
        vec4 c = v[dy][dx];
        if (x >= 1 && y >= 1 && x <= pc.w0 - 2 && y <= pc.h0 - 2 && c.a > 0.5) {
          vec3 r = (v[dy][dx - 1].rgb + v[dy][dx + 1].rgb) + (v[dy - 1][dx].rgb + v[dy + 1][dx].rgb) - 4.0 * c.rgb;
          float w = (dx == 2 ? 1.0 : 0.5) * (dy == 2 ? 1.0 : 0.5);
          acc += w * r;
          vec3 a = abs(r);
          m = max(m, max(a.r, max(a.g, a.b)));
        }
      }
    work[pc.f1_base + id] = vec4(acc, 0.0);
    work[pc.u1_base + id] = vec4(0.0);
  }
  float sm = subgroupMax(m);
  if (subgroupElect()) atomicMax(slots[pc.slot], floatBitsToUint(sm));
}
