// The raster pass's fragment stage (src/raster/raster.cpp), shared by
// raster_mesh.frag (with RASTER_ALPHA_CUTOUT: discards alpha < 0.5 when the
// draw asks, which turns early depth testing off for the whole pipeline) and
// raster_opaque.frag (no discard, so hidden fragments are rejected before
// shading: the face and the wall). Flags: RASTER_FLAG_* (raster_config.h).
#include "raster_config.h"

layout(location = 0) in vec2 v_uv;
layout(location = 1) in vec3 v_model;

layout(push_constant) uniform PC { RASTER_PC_FIELDS } pc;

layout(set = 0, binding = 0) uniform sampler2D base_colour;

layout(location = 0) out vec4 out_colour;
layout(location = 1) out uint out_id;

void main() {
  // Back faces (the inside of a closed surface, seen through an opening
  // such as the mouth) are a fixed dark red, as the synthetic speaker's
  // software renderer shades them.
  if ((pc.flags & RASTER_FLAG_DARK_BACK_FACES) != 0u) {
    bool outside = ((pc.flags & RASTER_FLAG_OUTSIDE_CW) != 0u) ? !gl_FrontFacing : gl_FrontFacing;
    if (!outside) {
      out_colour = vec4(0.23, 0.07, 0.07, 1.0);
      out_id = pc.object_id;
      return;
    }
  }
  vec4 c = pc.colour;
  if ((pc.flags & RASTER_FLAG_TEXTURED) != 0u) c *= texture(base_colour, v_uv);
#ifdef RASTER_ALPHA_CUTOUT
  if ((pc.flags & RASTER_FLAG_ALPHA_CUTOUT) != 0u && c.a < 0.5) discard;
#endif
  if ((pc.flags & RASTER_FLAG_UNLIT) == 0u) {
    // Flat two-sided Lambert with a headlight (the mesh carries no normals).
    vec3 n = cross(dFdx(v_model), dFdy(v_model));
    float len = length(n);
    float d = len > 0.0 ? abs(dot(n / len, pc.light.xyz)) : 1.0;
    c.rgb *= pc.light.w + (1.0 - pc.light.w) * d;
  }
  out_colour = c;
  out_id = pc.object_id;
}
