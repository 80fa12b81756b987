#version 450
// After a pruned search: the field the next call's guesses read, by grid
// position (image, src_col, src_row, valid = 1); the buffer was cleared first,
// so positions not searched in this call read as invalid.
#include "patch_search_config.h"
layout(local_size_x = PS_LOCAL_1D) in;
layout(std430, binding = 0) readonly buffer Queries { ivec2 queries[]; };
layout(std430, binding = 1) readonly buffer Res { ivec4 result[]; };
layout(std430, binding = 2) writeonly buffer Field { ivec4 field[]; };
layout(push_constant) uniform PC { int n_queries; int cols; int pad0; int pad1; } pc;

void main() {
  int qi = int(gl_GlobalInvocationID.x);
  if (qi >= pc.n_queries) return;
  ivec2 q = queries[qi];
  field[q.y * pc.cols + q.x] = ivec4(result[qi].xyz, 1);
}
