#version 450
// Copies the 36 source pixels of every selected patch whose database image
// lies in this chunk into patches[query * 36 + pixel] (packed RGBA8).
#include "patch_search_config.h"
layout(local_size_x = 36) in;
layout(binding = 0) uniform usamplerBuffer db;  // R32_UINT: packed RGBA8 in the chunk layout (patch_search_config.h)
layout(std430, binding = 1) readonly buffer Nnf { ivec4 nnf[]; };  // (image, src_col, src_row, unused)
layout(std430, binding = 2) buffer Patches { uint patches[]; };
layout(push_constant) uniform PC { int width; int height; int n_queries; int chunk_first_image; int chunk_images; int pitch; int image_stride; int pad0; } pc;

void main() {
  int qi = int(gl_WorkGroupID.x) + int(gl_WorkGroupID.y) * 65535;
  int p = int(gl_LocalInvocationID.x);
  if (qi >= pc.n_queries) return;
  ivec4 e = nnf[qi];
  int img = e.x - pc.chunk_first_image;
  if (img < 0 || img >= pc.chunk_images) return;
  int x = 3 * e.y + p % 6, y = 3 * e.z + p / 6;
  patches[qi * 36 + p] = texelFetch(db, img * pc.image_stride + y * pc.pitch + PS_MARGIN + x).r;
}
