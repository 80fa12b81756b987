#version 450
// Per query: the lexicographic minimum of (cost, image, position) over all
// slots' partial bests, i.e. the tie rule lowest image, then row, then col.
#include "patch_search_config.h"
layout(local_size_x = PS_LOCAL_1D) in;
layout(std430, binding = 0) readonly buffer Partial { uvec2 partial[]; };
layout(std430, binding = 1) readonly buffer Queries { ivec2 queries[]; };
// out[q] = (image, src_col, src_row, cost)
layout(std430, binding = 2) writeonly buffer Out { ivec4 result[]; };
// With use_flags: only the queries the pruned kernel left (flags[q].x != 0).
layout(std430, binding = 3) readonly buffer Flags { uvec2 flags[]; };
layout(push_constant) uniform PC { int n_queries; int slots_total; int use_flags; int pad1; } pc;

void main() {
  int qi = int(gl_GlobalInvocationID.x);
  if (qi >= pc.n_queries) return;
  if (pc.use_flags != 0 && flags[qi].x == 0u) return;
  uvec2 best = uvec2(0xffffffffu);
  for (int s = 0; s < pc.slots_total; ++s) {
    uvec2 p = partial[qi * pc.slots_total + s];
    if (p.x < best.x || (p.x == best.x && p.y < best.y)) best = p;
  }
  int pos = int(best.y & 31u);
  ivec2 qp = queries[qi];
  result[qi] = ivec4(int(best.y >> 5), qp.x - 2 + pos % 5, qp.y - 2 + pos / 5, int(best.x));
}
