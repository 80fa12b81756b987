#version 450
#extension GL_GOOGLE_include_directive : require
// Raster pass: the glTF face, morphed and skinned here (face_eval.glsl) from
// the per-frame weights and joint matrices. Push constants as raster_mesh.vert
// (clip_from_model is clip-from-world). Fragment stage: raster_opaque.frag.
#include "raster_config.h"
layout(location = 1) in vec2 in_uv;
layout(location = 2) in uvec4 in_joints;
layout(location = 3) in vec4 in_weights;

layout(push_constant) uniform PC { RASTER_PC_FIELDS } pc;

#include "face_eval.glsl"

layout(location = 0) out vec2 v_uv;
layout(location = 1) out vec3 v_model;

void main() {
  vec3 p = face_vertex(uint(gl_VertexIndex), in_joints, in_weights);
  v_uv = in_uv;
  v_model = p;
  gl_Position = pc.clip_from_model * vec4(p, 1.0);
}
