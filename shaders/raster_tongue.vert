#version 450
#extension GL_GOOGLE_include_directive : require
// Raster pass: the tongue, a grid of one vertex per texel of its image,
// displaced here by the image's luminance (tongue_eval.glsl, the formula of
// model/tongue_model.h) - no tessellation stages. No vertex attributes:
// vertex k is texel (k % W, k / W). Push constants as raster_mesh.vert
// (clip_from_model: clip from the lower teeth row space).
#include "raster_config.h"
layout(push_constant) uniform PC { RASTER_PC_FIELDS } pc;

#include "tongue_eval.glsl"

layout(set = 0, binding = 0) uniform sampler2D base_colour;
layout(std430, set = 1, binding = 0) readonly buffer Tongue { TongueParams tongue; };

layout(location = 0) out vec2 v_uv;
layout(location = 1) out vec3 v_model;

void main() {
  int k = gl_VertexIndex;
  int i = k % tongue.width, j = k / tongue.width;
  vec4 texel = texelFetch(base_colour, ivec2(i, j), 0);
  vec3 p = tongue_vertex(tongue, i, j, texel);
  v_uv = vec2((float(i) + 0.5) / float(tongue.width), (float(j) + 0.5) / float(tongue.height));
  v_model = p;
  gl_Position = pc.clip_from_model * vec4(p, 1.0);
}
