// One glTF face on the GPU (part of raster::Renderer, one per add_face; also
// evaluate_face_gpu's input), in face_eval.glsl's layout: the base positions
// and morph targets (storage, vec4 each), the per-vertex attributes (vertex
// buffer), the triangles (index buffer) and the frame buffer (storage:
// counts, morph weights, joint matrices), rewritten by write_frame. All
// host-visible.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "vk/resources.h"

namespace im {
class Animation;
}
namespace im::vk {
class Context;
}

namespace im::raster {

class FaceBuffers {
 public:
  // One vertex's attributes: uv (2 floats), joints (4 uints), weights (4 floats).
  static constexpr uint32_t kAttrUv = 0, kAttrJoints = 8, kAttrWeights = 24, kAttrBytes = 40;

  // Uploads `anim`, which must outlive this object. Throws InputError (naming
  // anim.source()) when the face exceeds raster_config.h's limits or a vertex
  // uses a joint the skin lacks.
  FaceBuffers(const vk::Context& ctx, const Animation& anim);

  // Writes frame `frame` of the animation into frame(); returns its joint
  // matrices (the node's world when unskinned). Throws InputError when the
  // frame's joint count differs from frame 0's.
  std::vector<glm::mat4> write_frame(int frame);

  const Animation& source() const { return *source_; }
  const vk::Buffer& morph() const { return morph_; }
  const vk::Buffer& attrs() const { return attrs_; }
  const vk::Buffer& indices() const { return indices_; }
  const vk::Buffer& frame() const { return frame_; }
  uint32_t vertex_count() const { return vertex_count_; }
  uint32_t index_count() const { return index_count_; }

 private:
  const Animation* source_;
  uint32_t vertex_count_ = 0, index_count_ = 0, joint_count_ = 0;
  vk::Buffer morph_, attrs_, indices_, frame_;
};

}  // namespace im::raster
