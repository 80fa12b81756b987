#version 450
// Raster pass (src/raster/raster.cpp): one mesh draw. The push-constant
// block is shared with raster_mesh.frag and mirrors raster::PushConstants.
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec2 in_uv;

layout(push_constant) uniform PC {
  mat4 clip_from_model;
  vec4 colour;       // multiplies the texture (or is the colour when untextured)
  vec4 light;        // xyz: model-space headlight direction, w: ambient (lit draws)
  uint object_id;
  uint flags;        // 1 unlit, 2 textured, 4 alpha cutout (discard a < 0.5)
} pc;

layout(location = 0) out vec2 v_uv;
layout(location = 1) out vec3 v_model;

void main() {
  v_uv = in_uv;
  v_model = in_pos;
  gl_Position = pc.clip_from_model * vec4(in_pos, 1.0);
}
