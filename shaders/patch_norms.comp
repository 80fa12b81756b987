#version 450
// |d|^2 of every grid patch of every database image of one chunk: the sum over
// the 36 pixels of R^2 + G^2 + B^2 (integers, exact in fp32: at most 7,022,700
// < 2^24), written in the padded table layout of patch_search_config.h.
#include "patch_search_config.h"
layout(local_size_x = PS_LOCAL_1D) in;
layout(binding = 0) uniform usamplerBuffer db;  // R32_UINT: packed RGBA8 in the chunk layout (patch_search_config.h)
layout(std430, binding = 1) writeonly buffer Norms { float norms[]; };
layout(push_constant) uniform PC { PS_PC_FIELDS } pc;

void main() {
  int cells = pc.cols * pc.rows;
  int cell = int(gl_GlobalInvocationID.x);
  int img = int(gl_GlobalInvocationID.y);
  if (cell >= cells || img >= pc.chunk_images) return;
  int c = cell % pc.cols, r = cell / pc.cols;
  int base = img * pc.image_stride + (3 * r) * pc.pitch + PS_MARGIN + 3 * c;
  float s = 0.0;
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 6; ++x) {
      uint p = texelFetch(db, base + y * pc.pitch + x).r;
      vec3 d = vec3(float(p & 0xffu), float((p >> 8) & 0xffu), float((p >> 16) & 0xffu));
      s += dot(d, d);
    }
  norms[img * pc.norm_stride + r * pc.norm_pitch + PS_NORM_MARGIN + c] = s;
}
