#version 450
#extension GL_GOOGLE_include_directive : require
// Read-back of face_vertex() for the tests: out[i] = the world position of
// vertex i this frame (the vertex shader's computation, without the raster).
layout(local_size_x = 64) in;
#define FACE_SET 0
#include "face_eval.glsl"
layout(std430, set = 0, binding = 2) readonly buffer Joints { uvec4 joints_of[]; };
layout(std430, set = 0, binding = 3) readonly buffer Weights { vec4 weights_of[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Out { vec4 out_pos[]; };
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= frame.vertex_count) return;
  out_pos[i] = vec4(face_vertex(i, joints_of[i], weights_of[i]), 1.0);
}
