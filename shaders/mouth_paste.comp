#version 450
// The paste back into the frame (composite/mouth_warp.h paste_ref, bit for
// bit), over a region of the frame (reg_x, reg_y, reg_w x reg_h; the whole
// frame by default): invocation i does region pixels 4i .. 4i + 3
// (row-major, items = ceil(reg_w * reg_h / 4)) and writes their 4 output
// pixels and the alpha word holding their 4 alpha bytes (the bytes past the
// end of the region in the last word are written 0).
// Bindings: 0 the raster (packed RGBA8, one uint a pixel, dst_w x dst_h);
// 1 the database image (packed RGBA8, src_w x src_h); 2 the database mask
// (one byte a pixel, 4 to a uint); 3 the output frame (packed RGBA8, the
// region: reg_w x reg_h); 4 the output alpha (one byte a pixel, 4 to a uint,
// the region). pc.m*: to_db.
#extension GL_GOOGLE_include_directive : require
#include "mouth_warp_config.h"
layout(local_size_x = MW_LOCAL) in;
layout(std430, binding = 0) readonly buffer Raster { uint raster[]; };
layout(std430, binding = 1) readonly buffer DbImage { uint db_image[]; };
layout(std430, binding = 2) readonly buffer DbMask { uint db_mask[]; };
layout(std430, binding = 3) writeonly buffer OutFrame { uint out_frame[]; };
layout(std430, binding = 4) writeonly buffer OutAlpha { uint out_alpha[]; };
layout(push_constant) uniform PC { MW_PC_FIELDS } pc;
#include "mouth_warp.glsl"

// 255 where the database mask byte at (x, y) is > 127; 0 there and outside.
uint mask_at(int x, int y) {
  if (x < 0 || y < 0 || x >= pc.src_w || y >= pc.src_h) return 0u;
  uint n = uint(y * pc.src_w + x);
  return ((db_mask[n >> 2] >> ((n & 3u) * 8u)) & 255u) > 127u ? 255u : 0u;
}

uint colour_at(int x, int y) {
  x = clamp(x, 0, pc.src_w - 1);
  y = clamp(y, 0, pc.src_h - 1);
  return db_image[y * pc.src_w + x];
}

void main() {
  uint i = mw_invocation();
  if (i >= uint(pc.items)) return;
  uint n_px = uint(pc.reg_w) * uint(pc.reg_h);
  uint alphas = 0u;
  for (uint k = 0u; k < 4u; ++k) {
    uint n = i * 4u + k;
    if (n >= n_px) break;
    int ry = int(n / uint(pc.reg_w)), rx = int(n) - ry * pc.reg_w;
    int x = pc.reg_x + rx, y = pc.reg_y + ry;
    MwTaps t = mw_taps(mw_map_centre(x, y), pc.src_w, pc.src_h);
    uint alpha = (t.w00 * mask_at(t.i0, t.j0) + t.w10 * mask_at(t.i0 + 1, t.j0) + t.w01 * mask_at(t.i0, t.j0 + 1) +
                  t.w11 * mask_at(t.i0 + 1, t.j0 + 1) + 32768u) >> 16;
    uint r = raster[y * pc.dst_w + x];
    if (alpha != 0u) {
      uvec4 c = mw_unpack(mw_bilinear(t, colour_at(t.i0, t.j0), colour_at(t.i0 + 1, t.j0), colour_at(t.i0, t.j0 + 1),
                                      colour_at(t.i0 + 1, t.j0 + 1)));
      uvec4 o = mw_unpack(r);
      uvec3 b = (o.rgb * (255u - alpha) + c.rgb * alpha + 127u) / 255u;
      r = b.r | (b.g << 8) | (b.b << 16) | (r & 0xff000000u);
    }
    out_frame[n] = r;
    alphas |= alpha << (k * 8u);
  }
  out_alpha[i] = alphas;
}
