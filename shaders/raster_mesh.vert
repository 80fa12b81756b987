#version 450
#extension GL_GOOGLE_include_directive : require
// Raster pass (src/raster/raster.cpp): one mesh draw. The push-constant
// block (raster_config.h) is the same in every raster shader.
#include "raster_config.h"
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec2 in_uv;

layout(push_constant) uniform PC { RASTER_PC_FIELDS } pc;

layout(location = 0) out vec2 v_uv;
layout(location = 1) out vec3 v_model;

void main() {
  v_uv = in_uv;
  v_model = in_pos;
  gl_Position = pc.clip_from_model * vec4(in_pos, 1.0);
}
