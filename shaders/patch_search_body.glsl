// Exact 6x6 patch search (method.md): the body of patch_search.comp and,
// with PS_MEAN_REMOVED defined, of patch_search_mean.comp (the search in a
// colour-normalised space, DetailOptions::mean_removed_search):
//   cost = 36 SSD - sum_c (Sq_c - Sd_c)^2 = 36 |(q - mean q) - (d - mean d)|^2,
// Sq_c, Sd_c the patches' sums of channel c over their 36 pixels (integers
// below 2^14, exact in fp32); 36 SSD < 2^28 and the correction are formed
// in integers, so this cost is exact too.
//
// One invocation = one run of PS_RUN adjacent query patches x images_per_slot
// database images. Runs start at columns col0 = 2 (mod 4) (col0 >= -2), so
// with the layout's left margin every window starts on a 4-word boundary. For each image it fetches the 18-row window once, 4 pixels a
// fetch, and forms for the 25 grid positions of each query
// cost = |q|^2 + |d|^2 - 2 q.d. All terms are integers below 2^24, so fp32
// arithmetic is exact in any order: the result equals the integer SSD bit for
// bit. All loops are unrolled except the image loop (images_per_slot
// iterations, far below lavapipe's silent 65,535-iteration cut).
#extension GL_EXT_control_flow_attributes : require
#include "patch_search_config.h"
layout(local_size_x = PS_LOCAL_X) in;

layout(binding = 0) uniform usamplerBuffer db;     // R32G32B32A32_UINT: 4 packed RGBA8 pixels a texel
layout(binding = 1) uniform samplerBuffer norms;   // R32G32B32A32F: |d|^2 table (patch_search_config.h), 4 cells a texel
layout(binding = 2) uniform usamplerBuffer query;  // R32_UINT: the query image, packed RGBA8, W*H texels
struct Run { int col0; int row; int q[PS_RUN]; };  // q[k]: query index of patch (col0+k,row), -1 if not searched
layout(std430, binding = 3) readonly buffer Runs { Run runs[]; };
// best per (query, slot): x = cost, y = image << 5 | (a * 5 + b); 0xffffffff when none.
layout(std430, binding = 4) writeonly buffer Partial { uvec2 partial[]; };
// With use_flags: per query (dense, ...) from the pruned kernel; a run none of
// whose queries is dense has nothing to do here.
layout(std430, binding = 5) readonly buffer Flags { uvec2 flags[]; };
layout(push_constant) uniform PC { PS_PC_FIELDS } pc;

#define WX (3 * PS_RUN + 15)            // window width in pixels
#define NQ ((WX + 3) / 4)               // 4-pixel groups fetched per window row
#define QX (3 * PS_RUN + 3)             // query pixels per row of the run

vec3 unpack_rgb(uint p) { return vec3(float(p & 0xffu), float((p >> 8) & 0xffu), float((p >> 16) & 0xffu)); }

void main() {
  // Workgroups walk all runs (x) for one group of image slots (y) before the next,
  // so the same images' rows stay in cache across the runs.
  int slot = int(gl_WorkGroupID.y) * PS_LOCAL_X + int(gl_LocalInvocationID.x);
  Run run = runs[pc.run_offset + int(gl_WorkGroupID.x)];
  if (pc.use_flags != 0) {
    bool any = false;
    [[unroll]] for (int k = 0; k < PS_RUN; ++k)
      if (run.q[k] >= 0 && flags[run.q[k]].x != 0u) any = true;
    if (!any) return;
  }
  int first = slot * pc.images_per_slot;
  int W = pc.width;

  // Query pixels of the run: (3*PS_RUN + 3) x 6, i.e. 3x3 blocks (qbx, qby),
  // qbx = 0..PS_RUN, qby = 0..1; query patch k is blocks k, k+1 of both rows.
  vec3 qp[6][QX];
  [[unroll]] for (int v = 0; v < 6; ++v)
    [[unroll]] for (int u = 0; u < QX; ++u)
      qp[v][u] = unpack_rgb(texelFetch(query, (3 * run.row + v) * W + clamp(3 * run.col0 + u, 0, W - 1)).r);
  float qq[PS_RUN];
  [[unroll]] for (int k = 0; k < PS_RUN; ++k) {
    qq[k] = 0.0;
    [[unroll]] for (int v = 0; v < 6; ++v)
      [[unroll]] for (int u = 0; u < 6; ++u) qq[k] += dot(qp[v][3 * k + u], qp[v][3 * k + u]);
  }
#ifdef PS_MEAN_REMOVED
  vec3 sq[PS_RUN];  // the query patches' channel sums
  [[unroll]] for (int k = 0; k < PS_RUN; ++k) {
    sq[k] = vec3(0.0);
    [[unroll]] for (int v = 0; v < 6; ++v)
      [[unroll]] for (int u = 0; u < 6; ++u) sq[k] += qp[v][3 * k + u];
  }
#endif
  bool rowok[5];
  [[unroll]] for (int a = 0; a < 5; ++a) rowok[a] = run.row - 2 + a >= 0 && run.row - 2 + a < pc.rows;
  int colmin = 2 - run.col0;                // b + k >= colmin
  int colmax = pc.cols - 1 - run.col0 + 2;  // b + k <= colmax

  uint best_cost[PS_RUN];
  uint best_id[PS_RUN];
  [[unroll]] for (int k = 0; k < PS_RUN; ++k) { best_cost[k] = 0xffffffffu; best_id[k] = 0xffffffffu; }

  int y0 = 3 * (run.row - 2);
  // Word of window pixel (0, 0): a multiple of 4 (PS_MARGIN + 3 (col0 - 2), col0 = 2 mod 4).
  int xword = PS_MARGIN + 3 * (run.col0 - 2);
  int n_here = clamp(pc.chunk_images - first, 0, pc.images_per_slot);
  for (int t = 0; t < n_here; ++t) {
    int img = first + t;
    int ibase = img * pc.image_stride + xword;
    float acc[PS_RUN][25];
    [[unroll]] for (int k = 0; k < PS_RUN; ++k)
      [[unroll]] for (int j = 0; j < 25; ++j) acc[k][j] = 0.0;
    // Block products: T[qby][qbx][b] = query block (qbx, qby) . database
    // block at displacement (b - 2, dy), accumulated over the 3 rows of the
    // current database block row; each is shared by query patches qbx-1 and
    // qbx (the 3-pixel overlap of the stride-3 grid), so the arithmetic is
    // (PS_RUN + 1) * 2 * 25 * 27 multiply-adds per image instead of PS_RUN * 25 * 108.
    float T[2][PS_RUN + 1][5];
#ifdef PS_MEAN_REMOVED
    // Channel sums of the window's 3x3 blocks: block (j, wby) covers window
    // pixels [3 j, 3 j + 3) x [3 wby, 3 wby + 3); a candidate is 2 x 2 blocks.
    vec3 B[6][WX / 3];
#endif

    [[unroll]] for (int y = 0; y < 18; ++y) {
      int wby = y / 3, vv = y % 3;
      int g4 = (ibase + clamp(y0 + y, 0, pc.height - 1) * pc.pitch) >> 2;
      uvec4 grp[NQ];
      [[unroll]] for (int j = 0; j < NQ; ++j) grp[j] = texelFetch(db, g4 + j);
      vec3 d[WX];
      [[unroll]] for (int x = 0; x < WX; ++x) d[x] = unpack_rgb(grp[x >> 2][x & 3]);
#ifdef PS_MEAN_REMOVED
      [[unroll]] for (int j = 0; j < WX / 3; ++j) {
        vec3 rs = (d[3 * j] + d[3 * j + 1]) + d[3 * j + 2];
        if (vv == 0) B[wby][j] = rs;
        else B[wby][j] += rs;
      }
#endif
      [[unroll]] for (int qby = 0; qby < 2; ++qby) {
        int dy = wby - qby - 2;
        if (dy >= -2 && dy <= 2) {
          [[unroll]] for (int qbx = 0; qbx <= PS_RUN; ++qbx)
            [[unroll]] for (int b = 0; b < 5; ++b) {
              vec3 m = qp[3 * qby + vv][3 * qbx + 0] * d[3 * (qbx + b) + 0] +
                       qp[3 * qby + vv][3 * qbx + 1] * d[3 * (qbx + b) + 1] +
                       qp[3 * qby + vv][3 * qbx + 2] * d[3 * (qbx + b) + 2];
              float s = (m.x + m.y) + m.z;
              if (vv == 0) T[qby][qbx][b] = s;
              else T[qby][qbx][b] += s;
            }
          if (vv == 2) {  // block row complete: fold into the candidates of row a = dy + 2
            [[unroll]] for (int k = 0; k < PS_RUN; ++k)
              [[unroll]] for (int b = 0; b < 5; ++b) acc[k][(dy + 2) * 5 + b] += T[qby][k][b] + T[qby][k + 1][b];
          }
        }
      }
    }
    // Candidates in (row, col) order; strict < keeps the lowest image, row, col.
    [[unroll]] for (int a = 0; a < 5; ++a) {
      if (!rowok[a]) continue;
      int n4 = (img * pc.norm_stride + (run.row - 2 + a) * pc.norm_pitch + PS_NORM_MARGIN + run.col0 - 2) >> 2;
      vec4 nv[(PS_RUN + 7) / 4];
      [[unroll]] for (int j = 0; j < (PS_RUN + 7) / 4; ++j) nv[j] = texelFetch(norms, n4 + j);
      [[unroll]] for (int k = 0; k < PS_RUN; ++k)
        [[unroll]] for (int b = 0; b < 5; ++b) {
          if (b + k < colmin || b + k > colmax) continue;
          float dd = nv[(b + k) >> 2][(b + k) & 3];
#ifdef PS_MEAN_REMOVED
          vec3 sd = (B[a][k + b] + B[a][k + b + 1]) + (B[a + 1][k + b] + B[a + 1][k + b + 1]);
          ivec3 ds = ivec3(sq[k] - sd);
          uint cost = 36u * uint(qq[k] + dd - 2.0 * acc[k][a * 5 + b]) - uint(ds.x * ds.x + ds.y * ds.y + ds.z * ds.z);
#else
          uint cost = uint(qq[k] + dd - 2.0 * acc[k][a * 5 + b]);
#endif
          if (cost < best_cost[k]) {
            best_cost[k] = cost;
            best_id[k] = uint(pc.chunk_first_image + img) << 5 | uint(a * 5 + b);
          }
        }
    }
  }
  if (first >= pc.chunk_images) return;
  [[unroll]] for (int k = 0; k < PS_RUN; ++k)
    if (run.q[k] >= 0) partial[run.q[k] * pc.slots_total + pc.chunk_first_slot + slot] = uvec2(best_cost[k], best_id[k]);
}
