#version 450
// The crop into the mouth database's frame (composite/mouth_warp.h crop_ref
// and crop_mask_ref, bit for bit). Specialization constant 0 picks the mode:
//   0 (colour): src = the frame, packed RGBA8 (one uint a pixel, R in the low
//     byte), src_w x src_h; dst = the database image, dst_w x dst_h;
//     invocation i writes pixel i (items = dst_w * dst_h).
//   1 (mask): src = the frame mask, one byte a pixel packed 4 to a uint
//     (byte n of the mask is bits 8 (n % 4) .. of word n / 4); dst = the
//     database mask in the same packing; invocation i writes word i, mask
//     bytes 4i .. 4i + 3 (items = ceil(dst_w * dst_h / 4); the bytes past
//     the end in the last word are written 0).
// pc.m*: to_frame.
#extension GL_GOOGLE_include_directive : require
#include "mouth_warp_config.h"
layout(local_size_x = MW_LOCAL) in;
layout(constant_id = 0) const int MODE = 0;
layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) writeonly buffer Dst { uint dst[]; };
layout(push_constant) uniform PC { MW_PC_FIELDS } pc;
#include "mouth_warp.glsl"

uint colour_at(int x, int y) {
  x = clamp(x, 0, pc.src_w - 1);
  y = clamp(y, 0, pc.src_h - 1);
  return src[y * pc.src_w + x];
}

void main() {
  uint i = mw_invocation();
  if (i >= uint(pc.items)) return;
  if (MODE == 0) {
    int y = int(i / uint(pc.dst_w)), x = int(i) - y * pc.dst_w;
    MwTaps t = mw_taps(mw_map_centre(x, y), pc.src_w, pc.src_h);
    dst[i] = mw_bilinear(t, colour_at(t.i0, t.j0), colour_at(t.i0 + 1, t.j0), colour_at(t.i0, t.j0 + 1),
                         colour_at(t.i0 + 1, t.j0 + 1));
  } else {
    uint n_px = uint(pc.dst_w) * uint(pc.dst_h);
    uint word = 0u;
    for (uint k = 0u; k < 4u; ++k) {
      uint n = i * 4u + k;
      if (n >= n_px) break;
      int y = int(n / uint(pc.dst_w)), x = int(n) - y * pc.dst_w;
      vec2 p = mw_map_centre(x, y);
      if (!(p.x >= 0.0 && p.x < float(pc.src_w) && p.y >= 0.0 && p.y < float(pc.src_h))) continue;
      uint m = uint(int(floor(p.y)) * pc.src_w + int(floor(p.x)));
      if (((src[m >> 2] >> ((m & 3u) * 8u)) & 255u) > 127u) word |= 255u << (k * 8u);
    }
    dst[i] = word;
  }
}
