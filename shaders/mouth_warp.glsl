// The mouth crop's and paste's coordinate arithmetic and filter, the GLSL
// twin of src/composite/mouth_warp.cpp (documented in composite/mouth_warp.h):
// the same float operations in the same order, marked precise (SPIR-V
// NoContraction: no fused multiply-add, no reassociation), then integers.
// Include after the push-constant block `pc` (MW_PC_FIELDS).
#ifndef INNERMOUTH_MOUTH_WARP_GLSL
#define INNERMOUTH_MOUTH_WARP_GLSL

// This invocation's index in the 1-D dispatch (mouth_warp_config.h).
uint mw_invocation() {
  return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * uint(MW_LOCAL) + gl_LocalInvocationID.x;
}

// M * (x + 0.5, y + 0.5, 1): p.x = (m00 cx + m10 cy) + m20, p.y likewise.
vec2 mw_map_centre(int x, int y) {
  precise float cx = float(x) + 0.5;
  precise float cy = float(y) + 0.5;
  precise float ax = pc.m00 * cx;
  precise float bx = pc.m10 * cy;
  precise float ay = pc.m01 * cx;
  precise float by = pc.m11 * cy;
  precise float px = (ax + bx) + pc.m20;
  precise float py = (ay + by) + pc.m21;
  return vec2(px, py);
}

// One coordinate of the filter at sample position s (pixel-index
// coordinates): (first tap index, weight of the second tap in 1/256).
ivec2 mw_axis(float s, int size) {
  precise float sc = min(max(s, -2.0), float(size) + 1.0);
  precise float fl = floor(sc);
  precise float v = (sc - fl) * 256.0;
  int f = int(v);
  precise float r = v - float(f);
  if (r >= 0.5) f += 1;
  return ivec2(int(fl), clamp(f, 0, 256));
}

struct MwTaps {
  int i0, j0;
  uint w00, w10, w01, w11;
};

// The taps of the filter for the point p (s = p - 0.5) in a w x h image.
MwTaps mw_taps(vec2 p, int w, int h) {
  precise float sx = p.x - 0.5;
  precise float sy = p.y - 0.5;
  ivec2 ax = mw_axis(sx, w), ay = mw_axis(sy, h);
  uint fx = uint(ax.y), fy = uint(ay.y);
  MwTaps t;
  t.i0 = ax.x;
  t.j0 = ay.x;
  t.w00 = (256u - fx) * (256u - fy);
  t.w10 = fx * (256u - fy);
  t.w01 = (256u - fx) * fy;
  t.w11 = fx * fy;
  return t;
}

uvec4 mw_unpack(uint c) { return (uvec4(c) >> uvec4(0u, 8u, 16u, 24u)) & 255u; }
uint mw_pack(uvec4 v) { return v.x | (v.y << 8) | (v.z << 16) | (v.w << 24); }

// The filter over 4 packed RGBA8 taps, all 4 channels.
uint mw_bilinear(MwTaps t, uint c00, uint c10, uint c01, uint c11) {
  uvec4 v = (t.w00 * mw_unpack(c00) + t.w10 * mw_unpack(c10) + t.w01 * mw_unpack(c01) + t.w11 * mw_unpack(c11) +
             32768u) >> 16;
  return mw_pack(v);
}

#endif
