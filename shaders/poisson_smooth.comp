#version 450
// One red (color 0) or black (color 1) Gauss-Seidel half-sweep on level 0,
// h form: h_p = (sum_{q in N_p} h_q) / 4 for the Omega cells p with
// (x + y) % 2 == color. A cell's new value does not depend on its old one,
// so with `prolong` set the red pass also applies the coarse-grid correction
// (bilinear interpolation of level 1's u1) to the black neighbours it reads;
// the black pass that follows overwrites every black cell, so the stored
// black values need no correction.
#include "poisson_config.h"
layout(local_size_x = PV_SMOOTH_X, local_size_y = PV_SMOOTH_Y) in;
layout(binding = 0) uniform samplerBuffer U0;               // RGBA32F, w0*h0 (read)
layout(std430, binding = 1) writeonly buffer U0w { vec4 u0w[]; };  // same buffer (write)
layout(binding = 2) uniform samplerBuffer Work;             // RGBA32F: u1 at u1_base
layout(push_constant) uniform PC { PV_FINE_PC_FIELDS } pc;

vec3 interp(int qx, int qy) {
  int i0 = qx >> 1, i1 = (qx + 1) >> 1, j0 = qy >> 1, j1 = (qy + 1) >> 1;
  int b = pc.u1_base;
  return 0.25 * ((texelFetch(Work, b + j0 * pc.w1 + i0).rgb + texelFetch(Work, b + j0 * pc.w1 + i1).rgb) +
                 (texelFetch(Work, b + j1 * pc.w1 + i0).rgb + texelFetch(Work, b + j1 * pc.w1 + i1).rgb));
}

void main() {
  int i = int(gl_GlobalInvocationID.x), y = int(gl_GlobalInvocationID.y);
  int x = 2 * i + ((y + pc.color) & 1);
  if (x < 1 || y < 1 || x > pc.w0 - 2 || y > pc.h0 - 2) return;
  int p = y * pc.w0 + x;
  if (texelFetch(U0, p).a < 0.5) return;  // fixed cell
  vec4 l = texelFetch(U0, p - 1), r = texelFetch(U0, p + 1);
  vec4 d = texelFetch(U0, p - pc.w0), u = texelFetch(U0, p + pc.w0);
  vec3 s = (l.rgb + r.rgb) + (d.rgb + u.rgb);
  if (pc.prolong != 0) {
    // Only Omega neighbours are corrected (a = 1); interp() of an Omega cell
    // reads level-1 cells inside the level-1 grid.
    if (l.a > 0.5) s += interp(x - 1, y);
    if (r.a > 0.5) s += interp(x + 1, y);
    if (d.a > 0.5) s += interp(x, y - 1);
    if (u.a > 0.5) s += interp(x, y + 1);
  }
  u0w[p] = vec4(0.25 * s, 1.0);
}
