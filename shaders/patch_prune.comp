#version 450
// The pruned exact patch search (issue 12), one invocation a query patch:
// the same steps in the same order as PrunedPatchSearch
// (src/detail/patch_search_pruned.h, its CPU reference), so the answer and
// the count of costed candidates equal it.
//  (1) guesses: the previous field at this patch and at its 4 neighbours
//      shifted one patch toward it, then image 0 at this patch; each checked
//      and re-costed exactly (images s * N / 8, s = 1..7, at this patch
//      follow the window check, for a query that is walked);
//  (2) the window: per position, the order entries with (Tq - T)^2 <=
//      108 best; more than dense_q10 / 1024 of the candidates (or more than
//      max_window, far below lavapipe's silent 65,535-iteration loop cut) and
//      the query is left to the brute-force kernel (flags.x = 1);
//  (3) otherwise the walk outward from Tq, nearer side first, stopping once
//      (Tq - T)^2 > 108 best; an entry's cell key (4 texel fetches) rules it
//      out when 9 best < key, or 9 best == key and it comes after the best on
//      (image, row, col); else its exact SSD (rows of 6 fetches, stopping
//      once the partial sum exceeds best).
// All arithmetic is integer: d^2 <= 27,540^2 and 108 best <= 758,451,600 fit
// uint; key <= 12 * 2,295^2.
#extension GL_EXT_control_flow_attributes : require
#include "patch_search_config.h"
layout(local_size_x = PS_LOCAL_1D) in;  // one invocation a query

// The database chunks (R32_UINT: one packed RGBA8 pixel a texel, the chunk
// layout of patch_search_config.h); image i is in chunk i / chunk_size.
// Bindings past the last chunk repeat chunk 0 and are never read.
layout(binding = 0) uniform usamplerBuffer db0;
layout(binding = 1) uniform usamplerBuffer db1;
layout(binding = 2) uniform usamplerBuffer db2;
layout(binding = 3) uniform usamplerBuffer db3;
layout(binding = 4) uniform usamplerBuffer order;  // R32_UINT: T | image << 16, [position][N], sorted by (T, image)
layout(binding = 5) uniform usamplerBuffer cells;  // R32_UINT: [cell][image], 3 x 10 bits: R, G, B sums >> 2
layout(binding = 6) uniform usamplerBuffer query;  // R32_UINT: the query image, packed RGBA8, W*H texels
layout(std430, binding = 7) readonly buffer Queries { ivec2 queries[]; };
// The previous field by grid position: (image, src_col, src_row, valid).
layout(std430, binding = 8) readonly buffer Field { ivec4 field[]; };
// out[q] = (image, src_col, src_row, cost), written when the query is not dense.
layout(std430, binding = 9) writeonly buffer Out { ivec4 result[]; };
// flags[q] = (dense, exact costs started).
layout(std430, binding = 10) writeonly buffer Flags { uvec2 flags[]; };
layout(push_constant) uniform PC {
  int width; int height; int cols; int rows;
  int n_images; int n_queries; int pitch; int image_stride;
  int has_prev; int max_window; int dense_q10; int chunk_size;
} pc;

uint fetch_db(int chunk, int at) {
  if (chunk == 0) return texelFetch(db0, at).r;
  if (chunk == 1) return texelFetch(db1, at).r;
  if (chunk == 2) return texelFetch(db2, at).r;
  return texelFetch(db3, at).r;
}

uint qpx[36];  // the query patch, packed RGBA8, row-major

// Exact SSD against image i at grid patch (c, r); some value > limit once a
// row's partial sum exceeds limit.
uint ssd(int i, int r, int c, uint limit) {
  uint sum = 0u;
  int chunk = i / pc.chunk_size;
  int base = (i - chunk * pc.chunk_size) * pc.image_stride + 3 * r * pc.pitch + PS_MARGIN + 3 * c;
  [[unroll]] for (int dy = 0; dy < 6; ++dy) {
    [[unroll]] for (int dx = 0; dx < 6; ++dx) {
      uint a = qpx[dy * 6 + dx], b = fetch_db(chunk, base + dx);
      ivec3 d = ivec3(int(a & 0xffu) - int(b & 0xffu), int((a >> 8) & 0xffu) - int((b >> 8) & 0xffu),
                      int((a >> 16) & 0xffu) - int((b >> 16) & 0xffu));
      sum += uint(d.x * d.x + d.y * d.y + d.z * d.z);
    }
    if (sum > limit) return sum;
    base += pc.pitch;
  }
  return sum;
}

// First entry k in [lo, hi) of position `pbase` with T >= v (hi if none).
int lower_t(int pbase, int lo, int hi, int v) {
  while (lo < hi) {
    int m = (lo + hi) >> 1;
    if (int(texelFetch(order, pbase + m).r & 0xffffu) < v) lo = m + 1;
    else hi = m;
  }
  return lo;
}

uint isqrt(uint v) {
  uint h = uint(sqrt(float(v)));
  while (h * h > v) --h;
  while ((h + 1u) * (h + 1u) <= v) ++h;
  return h;
}

uint best_cost;
int best_i, best_r, best_c;
uint evaluated;

bool before(int i, int r, int c) {
  return i < best_i || (i == best_i && (r < best_r || (r == best_r && c < best_c)));
}

void offer(uint cst, int i, int r, int c) {
  if (cst < best_cost || (cst == best_cost && before(i, r, c))) {
    best_cost = cst;
    best_i = i;
    best_r = r;
    best_c = c;
  }
}

void try_guess(int i, int r, int c, int r0, int r1, int c0, int c1) {
  if (i < 0 || i >= pc.n_images || r < r0 || r > r1 || c < c0 || c > c1) return;
  if (i == best_i && r == best_r && c == best_c) return;
  evaluated++;
  offer(ssd(i, r, c, best_cost), i, r, c);
}

// Lower bound of |Q - S| for a cell sum S known as S >> 2 = s (S in [4s, 4s + 3]).
int gap(int q, uint s) { return max(0, max(int(s << 2) - q, q - int(s << 2) - 3)); }

void main() {
  int qi = int(gl_GlobalInvocationID.x);
  if (qi >= pc.n_queries) return;
  ivec2 qp = queries[qi];
  int N = pc.n_images;
  int r0 = max(0, qp.y - 2), r1 = min(pc.rows - 1, qp.y + 2);
  int c0 = max(0, qp.x - 2), c1 = min(pc.cols - 1, qp.x + 2);
  uint cands = uint((r1 - r0 + 1) * (c1 - c0 + 1)) * uint(N);

  int qcell[12];
  [[unroll]] for (int k = 0; k < 12; ++k) qcell[k] = 0;
  [[unroll]] for (int dy = 0; dy < 6; ++dy)
    [[unroll]] for (int dx = 0; dx < 6; ++dx) {
      uint p = texelFetch(query, (3 * qp.y + dy) * pc.width + 3 * qp.x + dx).r;
      qpx[dy * 6 + dx] = p;
      int k = (dx / 3 + 2 * (dy / 3)) * 3;
      qcell[k] += int(p & 0xffu);
      qcell[k + 1] += int((p >> 8) & 0xffu);
      qcell[k + 2] += int((p >> 16) & 0xffu);
    }
  int qt = 0;
  [[unroll]] for (int k = 0; k < 12; ++k) qt += qcell[k];

  best_cost = 0xffffffffu;
  best_i = -1;
  best_r = -1;
  best_c = -1;
  evaluated = 0u;
  // (1) Guesses.
  if (pc.has_prev != 0) {
    const ivec2 nb[5] = ivec2[5](ivec2(0, 0), ivec2(-1, 0), ivec2(1, 0), ivec2(0, -1), ivec2(0, 1));
    [[unroll]] for (int k = 0; k < 5; ++k) {
      int pcol = qp.x + nb[k].x, prow = qp.y + nb[k].y;
      if (pcol < 0 || pcol >= pc.cols || prow < 0 || prow >= pc.rows) continue;
      ivec4 e = field[prow * pc.cols + pcol];
      if (e.w == 0) continue;
      try_guess(e.x, e.z - nb[k].y, e.y - nb[k].x, r0, r1, c0, c1);
    }
  }
  try_guess(0, qp.y, qp.x, r0, r1, c0, c1);  // sample 0: image 0 here

  // (2) The window.
  {
    int h = int(isqrt(108u * best_cost));
    uint in_window = 0u;
    uint limit = min(uint(pc.max_window), (cands * uint(pc.dense_q10)) / 1024u);  // over it: brute force
    for (int r = r0; r <= r1 && in_window <= limit; ++r)
      for (int c = c0; c <= c1 && in_window <= limit; ++c) {
        int pbase = (r * pc.cols + c) * N;
        int lo = lower_t(pbase, 0, N, max(0, qt - h));
        int hi = lower_t(pbase, lo, N, qt + h + 1);
        in_window += uint(hi - lo);
      }
    if (in_window > limit) {
      flags[qi] = uvec2(1u, evaluated + cands);
      return;
    }
  }
  // The other 7 samples, only for a query that will be walked.
  int last = 0;
  [[unroll]] for (int s = 1; s < 8; ++s) {
    int i = (s * N) / 8;
    if (i == last) continue;
    last = i;
    try_guess(i, qp.y, qp.x, r0, r1, c0, c1);
  }

  // (3) The walk, outward from Tq, nearer side first; the entries next on
  // each side are kept so that each is fetched once.
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      int pbase = (r * pc.cols + c) * N;
      int cb[4];
      [[unroll]] for (int k = 0; k < 4; ++k) cb[k] = ((r + k / 2) * (pc.cols + 1) + (c + k % 2)) * N;
      int mid = lower_t(pbase, 0, N, qt);
      int L = mid - 1, R = mid;
      uint el = L >= 0 ? texelFetch(order, pbase + L).r : 0u;
      uint er = R < N ? texelFetch(order, pbase + R).r : 0u;
      for (;;) {
        int dl = L >= 0 ? qt - int(el & 0xffffu) : 0x7fffffff;
        int dr = R < N ? int(er & 0xffffu) - qt : 0x7fffffff;
        bool left = dl <= dr;
        int d = left ? dl : dr;
        if (d == 0x7fffffff || uint(d) * uint(d) > 108u * best_cost) break;
        int i;
        if (left) {
          i = int(el >> 16);
          --L;
          el = L >= 0 ? texelFetch(order, pbase + L).r : 0u;
        } else {
          i = int(er >> 16);
          ++R;
          er = R < N ? texelFetch(order, pbase + R).r : 0u;
        }
        uint key = 0u;
        [[unroll]] for (int k = 0; k < 4; ++k) {
          uint w = texelFetch(cells, cb[k] + i).r;
          [[unroll]] for (int ch = 0; ch < 3; ++ch) {
            int g = gap(qcell[k * 3 + ch], (w >> (10 * ch)) & 0x3ffu);
            key += uint(g * g);
          }
        }
        uint lim = 9u * best_cost;
        if (key > lim || (key == lim && !before(i, r, c))) continue;
        if (i == best_i && r == best_r && c == best_c) continue;
        evaluated++;
        offer(ssd(i, r, c, best_cost), i, r, c);
      }
    }
  result[qi] = ivec4(best_i, best_c, best_r, int(best_cost));
  flags[qi] = uvec2(0u, evaluated);
}
