// Offscreen raster pass on Vulkan graphics pipelines (issue 5 item 4): one
// classic VkRenderPass with three attachments, colour R8G8B8A8_UNORM, object
// id R32_UINT and depth (D32_SFLOAT or the first supported depth format)
// (raster/attachments.h). Four pipelines share one layout (set 0: the
// base-colour texture, linear clamp-to-edge; set 1: two storage buffers;
// per-draw push constants: clip-from-model, colour, headlight, object id,
// flags, shaders/raster_config.h) (raster/pipelines.h):
//   meshes   raster_mesh.vert + raster_mesh.frag (may discard: alpha cutout)
//            or raster_opaque.frag (no discard: early depth test);
//   the face raster_face.vert (morph targets + skinning, face_eval.glsl) +
//            raster_opaque.frag;
//   tongue   raster_tongue.vert (grid displaced by the image's luminance,
//            tongue_eval.glsl) + raster_mesh.frag, made on first use.
//
// Conventions (Vulkan's): NDC x right, y DOWN (y = -1 is the top row), z in
// [0, 1]; depth test LESS with writes, cleared to 1. Pixel (x, y) is sampled
// at its centre; a quad from NDC (-1,-1) to (1,1) with uv (0,0) at the top
// left and (1,1) at the bottom right maps pixel centres onto texel centres
// when the texture has the target's size (see fullscreen_quad_reference).
//
//   raster::Renderer r(ctx, 1280, 720);
//   int tex = r.add_texture(image);
//   r.draw(mesh, clip_from_model, /*object_id=*/1, tex, /*unlit=*/true);
//   raster::Frame f = r.render({0, 0, 0, 1});   // draws are consumed
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"
#include "raster/attachments.h"
#include "raster/face_buffers.h"
#include "raster/pipelines.h"
#include "raster_config.h"  // PushConstants, RASTER_FLAG_*, TongueParams, face limits (shared with the GLSL)
#include "vk/commands.h"
#include "vk/descriptors.h"
#include "vk/image.h"
#include "vk/resources.h"

// im::Animation and im::vk::Context are declared by raster/face_buffers.h.
namespace im::raster {

using Mesh = im::Mesh;  // core/mesh.h

// Two triangles covering the axis-aligned rectangle (x0,y0)-(x1,y1) at depth
// z; uv (0,0) at (x0,y0) and (1,1) at (x1,y1). With clip_from_model = identity
// the coordinates are NDC.
Mesh make_quad(float x0, float y0, float x1, float y1, float z);

// Per-draw shading. unlit: colour * texture exactly. Lit: the same times
// ambient + (1 - ambient) |n . l|, with n the flat triangle normal and l the
// view direction through the image centre, both in model space (a headlight).
struct DrawStyle {
  bool unlit = true;
  glm::vec4 colour{1.0f};
  bool alpha_cutout = false;  // discard fragments whose alpha < 0.5
  float ambient = 0.3f;
  bool dark_back_faces = false;  // back faces a fixed dark red (the inside of the head through the mouth)
  bool outside_clockwise = false;  // the mesh's outside triangles appear clockwise in the framebuffer
};

struct Frame {
  int width = 0, height = 0;
  Rgba8Image colour;
  std::vector<uint32_t> ids;  // width * height, row-major from the top; 0 = nothing drawn
  std::vector<float> depth;   // width * height, in [0, 1]; 1 = cleared
  double gpu_ms = -1;         // render pass + read-back copies, from timestamps
  double pass_ms = -1;        // the render pass alone (the rest of gpu_ms is the copies)
};

struct RendererOptions {
  VkCullModeFlags cull = VK_CULL_MODE_NONE;
  VkFrontFace front_face = VK_FRONT_FACE_COUNTER_CLOCKWISE;
};

class Renderer {
 public:
  // The context's queue does graphics and has timestamps (vk::check_device).
  // Throws vk::VulkanError when the size is not positive or the formats are
  // unsupported.
  Renderer(const vk::Context& ctx, int width, int height, const RendererOptions& opt = {});
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  VkFormat depth_format() const { return target_.depth_format(); }

  // Uploads an RGBA8 texture (now) and returns its index for draw().
  int add_texture(const Rgba8Image& image);
  int texture_count() const { return int(textures_.size()); }

  // Queues a draw for the next render(). texture < 0: untextured (colour
  // only). The mesh is copied; object_id 0 is indistinguishable from clear.
  void draw(const Mesh& mesh, const glm::mat4& clip_from_model, uint32_t object_id, int texture, bool unlit);
  void draw(const Mesh& mesh, const glm::mat4& clip_from_model, uint32_t object_id, int texture,
            const DrawStyle& style);

  // The glTF face of an animation, uploaded once (base positions and morph
  // targets in a storage buffer, uv/joints/weights as vertex attributes,
  // triangles, base-colour texture). Returns its handle for draw_face(),
  // which must be given this same Animation object. Throws InputError when
  // the face has no triangles or more than FACE_MAX_MORPH_TARGETS targets.
  int add_face(const Animation& anim);
  // Queues the face at `frame`: morph weights and joint matrices are taken
  // from the animation now and the vertex shader (raster_face.vert,
  // face_eval.glsl) morphs and skins every vertex. `clip_from_world`. A
  // face may be drawn once per render(). style.outside_clockwise is flipped
  // when the frame's transform (the node's world, or the first joint's
  // matrix) mirrors, as glTF reverses the winding then. Throws InputError
  // when `anim` is not the object add_face was given.
  void draw_face(int face, const Animation& anim, int frame, const glm::mat4& clip_from_world, uint32_t object_id,
                 const DrawStyle& style);
  // Queues the tongue: a grid of one vertex per texel of `texture` (which
  // must have params.width x params.height), displaced in the vertex shader
  // (raster_tongue.vert, tongue_eval.glsl). clip_from_model maps the lower
  // teeth row space. At most kMaxTongueDraws per render() (more: InputError).
  static constexpr int kMaxTongueDraws = 8;
  void draw_tongue(const TongueParams& params, int texture, const glm::mat4& clip_from_model,
                   uint32_t object_id, const DrawStyle& style);

  // Clears, runs the queued draws in order, reads back all attachments (one
  // submit, waits) and forgets the draws.
  Frame render(const glm::vec4& clear_colour);

 private:
  enum class Kind : uint8_t { kMesh, kFace, kTongue };
  struct Draw {
    PushConstants pc;
    int texture;
    uint32_t first_index, index_count;
    int32_t vertex_offset;
    Kind kind = Kind::kMesh;
    int face = -1;      // kFace: index in faces_
    int tongue = -1;    // kTongue: slot in the tongue parameter buffer
  };
  struct Face {
    FaceBuffers gpu;
    int texture = -1;
    VkDescriptorSet set = VK_NULL_HANDLE;  // set 1: morph + frame
    bool drawn = false;                    // in the current render()
  };
  struct Texture {
    vk::Image image;
    VkDescriptorSet set;
  };
  VkDescriptorSet texture_set(VkImageView view);
  VkDescriptorSet storage_set(VkBuffer b0, VkDeviceSize off0, VkDeviceSize size0, VkBuffer b1, VkDeviceSize off1,
                              VkDeviceSize size1);
  void ensure_buffers(size_t vertex_bytes, size_t index_bytes);

  // The members own every Vulkan object; nothing is in flight between calls
  // (render() waits), so the reverse member order destroys them safely.
  const vk::Context& ctx_;
  int width_, height_;
  Attachments target_;
  Pipelines pipelines_;
  vk::Sampler sampler_;
  vk::DescriptorAllocator sets_;  // texture sets (set 0) and storage sets (set 1)
  vk::CommandContext cc_;         // 3 timestamps: start, after the copies, after the pass
  std::vector<Texture> textures_;
  vk::Image white_;  // bound for untextured draws
  VkDescriptorSet white_set_ = VK_NULL_HANDLE;
  std::vector<Face> faces_;
  vk::Buffer tongue_params_;  // kMaxTongueDraws slots of kTongueSlot bytes
  std::vector<VkDescriptorSet> tongue_sets_;
  int tongue_draws_ = 0;
  vk::Buffer vertex_buf_, index_buf_;
  std::vector<float> vertices_;  // 5 floats a vertex: x y z u v
  std::vector<uint32_t> indices_;
  std::vector<Draw> draws_;
};

// CPU reference of the fragment path for an unlit textured full-target quad
// (make_quad(-1,-1,1,1,z), identity matrix, colour 1): every pixel centre
// (x+0.5)/w, (y+0.5)/h sampled bilinearly with clamp-to-edge, as the GPU's
// linear sampler does. When the texture has the target's size this is the
// texture itself.
Rgba8Image fullscreen_quad_reference(const Rgba8Image& texture, int width, int height);

// face_vertex() (shaders/face_eval.glsl, the face's vertex shader function)
// run for every vertex by face_eval.comp over the buffers the renderer
// fills: the GPU side of the test against Animation::positions(frame). One
// vector of positions per frame asked for.
std::vector<std::vector<glm::vec3>> evaluate_face_gpu(const vk::Context& ctx, const Animation& anim,
                                                      const std::vector<int>& frames);

}  // namespace im::raster
