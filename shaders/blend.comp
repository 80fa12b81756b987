#version 450
// Overlap blending (method.md): out = (sum w*v + W/2) / W per channel with
// w(x) w(y), w = 1,2,3,3,2,1, over the selected patches covering the pixel,
// in integers (bit-equal to blend_patches_cpu); uncovered pixels keep the
// input. At most 2 x 2 patches cover a pixel.
// pc.shift != 0: mean-shifted patches (DetailOptions::shift_patches): each
// patch's values move by its query patch's mean minus its own (per channel,
// the 36 pixels' sums Sq and Sc), out = floor((sum w (36 v + Sq - Sc) + 18 W)
// / (36 W)) clamped to [0, 255], in integers (bit-equal to the CPU).
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) readonly buffer Input { uint input_px[]; };   // packed RGBA8, W*H
layout(std430, binding = 1) readonly buffer Cell { int cell_query[]; };   // per grid cell: query index or -1
layout(std430, binding = 2) readonly buffer Patches { uint patches[]; };  // per query: 36 packed pixels
layout(std430, binding = 3) writeonly buffer Output { uint out_px[]; };
layout(std430, binding = 4) writeonly buffer Covered { uint covered[]; }; // 1 where a patch covers
layout(push_constant) uniform PC { int width; int height; int cols; int rows; int shift; } pc;

const uint wt[6] = uint[6](1u, 2u, 3u, 3u, 2u, 1u);

void main() {
  int x = int(gl_GlobalInvocationID.x), y = int(gl_GlobalInvocationID.y);
  if (x >= pc.width || y >= pc.height) return;
  uvec3 sum = uvec3(0);
  ivec3 ssum = ivec3(0);  // shift: sum of w (36 v + Sq - Sc)
  uint wsum = 0u;
  int c_lo = max(0, (x - 3) / 3), c_hi = min(pc.cols - 1, x / 3);
  int r_lo = max(0, (y - 3) / 3), r_hi = min(pc.rows - 1, y / 3);
  for (int r = r_lo; r <= r_hi; ++r)
    for (int c = c_lo; c <= c_hi; ++c) {
      int u = x - 3 * c, v = y - 3 * r;
      if (u < 0 || u > 5 || v < 0 || v > 5) continue;
      int q = cell_query[r * pc.cols + c];
      if (q < 0) continue;
      uint w = wt[u] * wt[v];
      uint p = patches[q * 36 + v * 6 + u];
      uvec3 pv = uvec3(p & 0xffu, (p >> 8) & 0xffu, (p >> 16) & 0xffu);
      sum += w * pv;
      wsum += w;
      if (pc.shift != 0) {
        ivec3 sq = ivec3(0), sc = ivec3(0);
        for (int k = 0; k < 36; ++k) {
          uint a = input_px[(3 * r + k / 6) * pc.width + 3 * c + k % 6], b = patches[q * 36 + k];
          sq += ivec3(int(a & 0xffu), int((a >> 8) & 0xffu), int((a >> 16) & 0xffu));
          sc += ivec3(int(b & 0xffu), int((b >> 8) & 0xffu), int((b >> 16) & 0xffu));
        }
        ssum += int(w) * (36 * ivec3(pv) + sq - sc);
      }
    }
  uint idx = uint(y * pc.width + x);
  uint inp = input_px[idx];
  if (wsum == 0u) {
    out_px[idx] = inp;
    covered[idx] = 0u;
  } else {
    uvec3 o = (sum + wsum / 2u) / wsum;
    if (pc.shift != 0) {
      int W36 = 36 * int(wsum);
      ivec3 num = ssum + ivec3(W36 / 2);
      for (int k = 0; k < 3; ++k) {
        int fl = num[k] >= 0 ? num[k] / W36 : -((-num[k] + W36 - 1) / W36);  // floor
        o[k] = uint(clamp(fl, 0, 255));
      }
    }
    out_px[idx] = o.r | (o.g << 8) | (o.b << 16) | (inp & 0xff000000u);
    covered[idx] = 1u;
  }
}
