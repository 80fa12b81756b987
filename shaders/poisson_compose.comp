#version 450
// The image VkPoisson::solve returns, from the device iterate
// (VkPoisson::solve_device): in Omega, round(clamp(g + h, 0, 255)) (halves
// away from zero, as std::lround of the host's double g + h), the frame
// elsewhere, alpha from the frame. Exact in float: for v = g + h >= 0 the
// result is floor(v + 1/2) = g + floor(h) + (h >= floor(h) + 1/2), each
// term exact for |h| <= 1024 (beyond, the clamp decides anyway).
// pc.luma != 0: the correction on luminance only (DetailOptions::
// luma_poisson): every channel gets hY = 0.299 h.r + 0.587 h.g + 0.114 h.b,
// the chroma stays the guide's (poisson_luma_to_image on the CPU).
#include "poisson_config.h"
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) readonly buffer Frame { uint frame_px[]; };
layout(std430, binding = 1) readonly buffer Guide { uint guide_px[]; };
layout(std430, binding = 2) readonly buffer Omega { uint omega_w[]; };
layout(std430, binding = 3) readonly buffer H { vec4 h[]; };
layout(std430, binding = 4) writeonly buffer Out { uint out_px[]; };
layout(push_constant) uniform PC { PV_INIT_PC_FIELDS } pc;

void main() {
  int x = int(gl_GlobalInvocationID.x), y = int(gl_GlobalInvocationID.y);
  if (x >= pc.w || y >= pc.h_img) return;
  int P = y * pc.w + x;
  uint f = frame_px[P];
  int bx = x - pc.bx, by = y - pc.by;
  if (bx >= 0 && by >= 0 && bx < pc.w0 && by < pc.h0) {
    int p = by * pc.w0 + bx;
    if (((omega_w[p >> 2] >> (8 * (p & 3))) & 0xffu) != 0u) {
      vec3 hv = h[p].rgb;
      if (pc.luma != 0) hv = vec3(dot(hv, vec3(0.299, 0.587, 0.114)));
      uint g = guide_px[P], o = f & 0xff000000u;
      for (int c = 0; c < 3; ++c) {
        float hc = clamp(hv[c], -1024.0, 1024.0);
        int k = int(hc);  // truncation, exact
        if (float(k) > hc) k -= 1;  // floor
        int up = hc >= float(k) + 0.5 ? 1 : 0;
        int v = clamp(int((g >> (8 * c)) & 0xffu) + k + up, 0, 255);
        o |= uint(v) << (8 * c);
      }
      out_px[P] = o;
      return;
    }
  }
  out_px[P] = f;
}
