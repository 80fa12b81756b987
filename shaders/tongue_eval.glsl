// The tongue's displaced grid (model/tongue_model.h): vertex (i, j) of the
// W x H tongue image, its position in the lower teeth row space (eye units).
// Included by the raster vertex shader and by tongue_eval.comp (the test's
// GPU-vs-CPU check); no bindings here. The float operations follow
// model::tongue_point() in the same order.
#ifndef TONGUE_EVAL_GLSL
#define TONGUE_EVAL_GLSL

// struct TongueParams (std430, 64 bytes; model::TongueParams in C++).
#include "raster_config.h"

// Rec.601 luma (0-255) of the texel's 8-bit RGB (texel in [0, 1], UNORM8).
float tongue_luma(vec4 texel) {
  vec3 c = floor(texel.rgb * 255.0 + 0.5);
  return 0.299 * c.r + 0.587 * c.g + 0.114 * c.b;
}

vec3 tongue_vertex(TongueParams p, int i, int j, vec4 texel) {
  float s = p.px_scale;
  float x = (float(i) + 0.5 - float(p.width) * 0.5) * s;
  float y = p.y_floor + (float(p.height - j) - 0.5) * s;
  float dx = (x - p.x_tip) / p.a_t;
  float e = sqrt(max(0.0, 1.0 - dx * dx));
  float dy = y - p.mu;
  float g = exp(-(dy * dy) / (2.0 * p.sigma * p.sigma));
  float z = (p.z_tip - p.b_t) + p.b_t * e * g + p.k_disp * (tongue_luma(texel) - p.mean_luma) / 255.0;
  if (p.curl != 0) {
    float c = max(0.0, dy);
    z -= p.k_curl * (c * c) / p.sigma;
  }
  return vec3(x, y, z);
}

#endif
