// The tongue model (paper 5.2.3-5.2.4, method.md "Tongue"): an X-Z ellipse
// similar to teeth layer 10 of the lower row, a Gaussian Z-Y profile with
// sigma = 0.314 eye units, the scheduled tongue image as texture, and the
// image's luminance displacing a dense grid (one vertex per texel) in the
// vertex shader; posed per frame from the image's mean luminance (tip depth)
// and brightest pixel (tip height), curled toward the alveolar arch for /re/.
//
// Space: the LOWER teeth row space (model/teeth_model.h), eye units; the
// tongue moves with the jaw. Grid: vertex (i, j), i in [0, W), j in [0, H)
// of the W x H tongue image, index j * W + i, uv at the texel centre
// ((i + 0.5) / W, (j + 0.5) / H). Its position:
//   x = (i + 0.5 - W / 2) s,  y = y_floor + (H - j - 0.5) s,  s = 2 a_t / W
//   e = sqrt(max(0, 1 - ((x - x_tip) / a_t)^2))
//   g = exp(-(y - mu)^2 / (2 sigma^2))
//   z = (z_tip - b_t) + b_t e g + k_disp (L - mean_luma) / 255
//       - (curl ? k_curl max(0, y - mu)^2 / sigma : 0)
// with L the texel's Rec.601 luma (0-255) from its 8-bit RGB. The same
// formula is the GLSL function tongue_vertex() in shaders/tongue_eval.glsl
// (the vertex shader's), tested against tongue_positions() here.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"
#include "model/teeth_model.h"
#include "raster_config.h"  // struct TongueParams, shared with the GLSL

namespace im::model {

constexpr float kTongueSigma = 0.314f;  // eye units (paper 5.2.3)
constexpr float kTongueScale = 0.9f;    // tongue ellipse = lower layer 10 x this
constexpr float kTongueDisplacement = 0.08f;  // eye units per 255 luma levels
constexpr float kTongueCurl = 0.6f;
constexpr float kTipLineMargin = 0.03f;  // tip line A: this far behind lower layer 10's front
// The image's bottom edge: this many a_t below the lower incisal edge (y = 0).
// The databases frame the tongue as seen over the lower teeth, cut by the
// lower-teeth line near the bottom (row ~89 of 96 in the synthetic one: 7 rows
// of 2 a_t / 128 = 0.11 a_t), so that line lands on the incisal edge.
constexpr float kTongueFloorDrop = 0.11f;

// The shape of the tongue fixed by the teeth model.
struct TongueShape {
  float a_t = 0, b_t = 0;   // X and Z semi-axes
  float y_floor = 0;        // height of the image's bottom edge (row space): -kTongueFloorDrop a_t
  float z_anterior = 0;     // tip line A (lower anterior teeth)
  float z_posterior = 0;    // tip line P (posterior teeth: the arch's centre z)
};
TongueShape tongue_shape(const TeethModel& teeth);

// The std430 block tongue_vertex() reads (shaders/raster_config.h).
using TongueParams = raster::TongueParams;

// The pose of one frame from its tongue image (RGBA8, width x height):
// t = clamp((mean - darkest) / (brightest - darkest), 0, 1), z_tip =
// z_posterior + t (z_anterior - z_posterior); mu and x_tip at the brightest
// tongue pixel (TongueImageStats bx, by). curl: mu and z_tip are set to
// `alveolar` (row space), the point behind the upper teeth the tip curls to.
TongueParams pose_tongue(const TongueShape& shape, const uint8_t* rgba, int width, int height, double darkest,
                         double brightest, bool curl = false, glm::vec3 alveolar = glm::vec3(0));

// CPU reference of tongue_vertex(): the W * H grid positions (row space).
std::vector<glm::vec3> tongue_positions(const TongueParams& p, const uint8_t* rgba);
// One grid vertex (i, j) with texel luma L (the formula above, float, in the
// GLSL's operation order) and the texel's luma as tongue_vertex() computes it.
glm::vec3 tongue_point(const TongueParams& p, int i, int j, float luma);
float tongue_luma(const uint8_t* rgb);
// The grid's triangles (two per texel quad, (W-1)(H-1) quads) and uvs.
Mesh tongue_grid(int width, int height);

}  // namespace im::model
