// Shared by C++ (src/raster/, src/model/tongue_model.h) and GLSL (shaders/raster_*,
// face_eval*, tongue_eval*): the raster pass's push constants, flag bits,
// face limits and the tongue's parameters, written once. In C++ the GLSL
// types are glm's (mat4 = 16 floats column-major, vec4 = 4 floats, both
// 4-byte aligned), so each struct has exactly its std430 layout; the sizes
// are asserted below.
#ifndef INNERMOUTH_RASTER_CONFIG_H
#define INNERMOUTH_RASTER_CONFIG_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
#endif

// Draw flags (PushConstants::flags), read by raster_frag.glsl.
#define RASTER_FLAG_UNLIT 1u             // colour * texture, no headlight
#define RASTER_FLAG_TEXTURED 2u          // multiply by the base-colour texture
#define RASTER_FLAG_ALPHA_CUTOUT 4u      // discard alpha < 0.5 (raster_mesh.frag only)
#define RASTER_FLAG_DARK_BACK_FACES 8u   // back faces a fixed dark red (the inside of the head)
#define RASTER_FLAG_OUTSIDE_CW 16u       // the outside triangles are clockwise in the framebuffer

// The face (face_eval.glsl): morph weights travel as vec4 weights[4] in the
// frame buffer, so at most 16 targets; each vertex has 4 joint influences
// (uvec4 joints, vec4 weights). The joint count itself is not limited (an
// unsized mat4 array).
#define FACE_MAX_MORPH_TARGETS 16
#define FACE_JOINTS_PER_VERTEX 4
// Bytes of the frame buffer before the joint matrices: 4 uint counts, then
// the morph weights.
#define FACE_FRAME_HEADER_BYTES (16 + 4 * FACE_MAX_MORPH_TARGETS)

// Push constants of every raster pipeline (std430, 104 bytes): clip from
// model (clip from world for the face, from the lower teeth row space for the
// tongue); colour multiplies the texture (or is the colour when untextured);
// light.xyz the model-space headlight direction, light.w the ambient (lit
// draws); object_id the value written to the id attachment; flags
// RASTER_FLAG_*.
#define RASTER_PC_FIELDS \
  mat4 clip_from_model; \
  vec4 colour; \
  vec4 light; \
  uint object_id; \
  uint flags;

// The tongue's parameters (model/tongue_model.h gives the formula; std430,
// 16 scalars, 64 bytes): semi-axes, tip depth and height, tip x, sigma,
// displacement per 255 luma levels, the image's mean luma, the floor, the
// grid spacing, the curl strength and switch, the W x H grid, padding.
#define TONGUE_PARAMS_FIELDS \
  float a_t; float b_t; float z_tip; float mu; \
  float x_tip; float sigma; float k_disp; float mean_luma; \
  float y_floor; float px_scale; float k_curl; int curl; \
  int width; int height; int pad0; int pad1;

#ifdef __cplusplus
namespace im::raster {
#endif

struct TongueParams {
  TONGUE_PARAMS_FIELDS
};

#ifdef __cplusplus
static_assert(sizeof(TongueParams) == 64 && sizeof(int) == 4);

// GLSL declares the block itself: layout(push_constant) uniform PC { RASTER_PC_FIELDS } pc;
struct PushConstants {
  using mat4 = glm::mat4;
  using vec4 = glm::vec4;
  using uint = uint32_t;
  RASTER_PC_FIELDS
};
static_assert(sizeof(PushConstants) == 104);
}  // namespace im::raster
#endif

#endif
