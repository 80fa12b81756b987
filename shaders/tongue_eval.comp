#version 450
// The tongue grid's positions on the GPU with tongue_eval.glsl (the raster
// vertex shader's function), for the test against model::tongue_positions().
// Binding 0: the TongueParams; 1: the RGBA8 image, one uint a pixel
// (R in the low byte); 2: vec4 positions out (w = 1), index j * W + i.
#extension GL_GOOGLE_include_directive : require
#include "tongue_eval.glsl"
layout(local_size_x = 16, local_size_y = 8) in;
layout(std430, binding = 0) readonly buffer Params { TongueParams params; };
layout(std430, binding = 1) readonly buffer Image { uint texels[]; };
layout(std430, binding = 2) writeonly buffer Out { vec4 positions[]; };

void main() {
  TongueParams p = params;
  int i = int(gl_GlobalInvocationID.x), j = int(gl_GlobalInvocationID.y);
  if (i >= p.width || j >= p.height) return;
  int k = j * p.width + i;
  vec4 texel = unpackUnorm4x8(texels[k]);
  positions[k] = vec4(tongue_vertex(p, i, j, texel), 1.0);
}
