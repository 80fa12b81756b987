#include "raster/face_buffers.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "core/error.h"
#include "formats/animation.h"
#include "raster_config.h"

namespace im::raster {

// Base positions then each target's displacements, vec4 (w = 0) each.
static void pack_morph(const Animation& a, float* mp) {
  const size_t n = a.vertex_count(), nt = a.morph_targets().size();
  auto put = [&](size_t slot, const glm::vec3& v) {
    mp[slot * 4 + 0] = v.x;
    mp[slot * 4 + 1] = v.y;
    mp[slot * 4 + 2] = v.z;
    mp[slot * 4 + 3] = 0.0f;
  };
  for (size_t i = 0; i < n; ++i) put(i, a.base_positions()[i]);
  for (size_t t = 0; t < nt; ++t)
    for (size_t i = 0; i < n; ++i) put((t + 1) * n + i, a.morph_targets()[t][i]);
}

static void pack_attrs(const Animation& a, uint32_t joint_count, uint8_t* ap) {
  const bool skinned = a.skinned();
  for (size_t i = 0; i < a.vertex_count(); ++i) {
    const glm::vec2 uv = a.uvs().empty() ? glm::vec2(0) : a.uvs()[i];
    const glm::uvec4 j = skinned ? a.joints()[i] : glm::uvec4(0);
    const glm::vec4 w = skinned ? a.weights()[i] : glm::vec4(0);
    for (int c = 0; c < FACE_JOINTS_PER_VERTEX; ++c)
      if (skinned && j[c] >= joint_count)
        throw InputError(where(a.source(), "JOINTS_0", "vertex " + std::to_string(i) + " uses joint " +
                                                           std::to_string(j[c]) + "; the skin has " +
                                                           std::to_string(joint_count) + " joints"));
    uint8_t* v = ap + i * FaceBuffers::kAttrBytes;
    std::memcpy(v + FaceBuffers::kAttrUv, &uv, 8);
    std::memcpy(v + FaceBuffers::kAttrJoints, &j, 16);
    std::memcpy(v + FaceBuffers::kAttrWeights, &w, 16);
  }
}

static size_t frame_bytes(uint32_t joint_count) {
  return FACE_FRAME_HEADER_BYTES + size_t(std::max<uint32_t>(joint_count, 1)) * sizeof(glm::mat4);
}

FaceBuffers::FaceBuffers(const vk::Context& ctx, const Animation& a) : source_(&a) {
  const size_t n = a.vertex_count(), nt = a.morph_targets().size();
  if (nt > FACE_MAX_MORPH_TARGETS)
    throw InputError(where(a.source(), "morph targets",
                           "the face has " + std::to_string(nt) + " morph targets; the raster pass takes at most " +
                               std::to_string(FACE_MAX_MORPH_TARGETS) + " (FACE_MAX_MORPH_TARGETS)"));
  vertex_count_ = uint32_t(n);
  joint_count_ = uint32_t(a.joint_matrices(0).size());  // 1 (the node's world) when unskinned
  index_count_ = uint32_t(a.triangles().size());
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  morph_ = vk::Buffer(ctx, (nt + 1) * n * 16, storage, vk::MemoryUse::Staging);
  pack_morph(a, static_cast<float*>(morph_.mapped()));
  attrs_ = vk::Buffer(ctx, n * kAttrBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, vk::MemoryUse::Staging);
  pack_attrs(a, joint_count_, static_cast<uint8_t*>(attrs_.mapped()));
  indices_ = vk::Buffer(ctx, size_t(index_count_) * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, vk::MemoryUse::Staging);
  std::memcpy(indices_.mapped(), a.triangles().data(), size_t(index_count_) * 4);
  frame_ = vk::Buffer(ctx, frame_bytes(joint_count_), storage, vk::MemoryUse::Staging);
}

std::vector<glm::mat4> FaceBuffers::write_frame(int frame) {
  const Animation& a = *source_;
  const std::vector<float> w = a.morph_weights(frame);
  std::vector<glm::mat4> m = a.joint_matrices(frame);
  if (m.size() != std::max<uint32_t>(joint_count_, 1))
    throw InputError(where(a.source(), "skin", "frame " + std::to_string(frame) + " has " + std::to_string(m.size()) +
                                                   " joint matrices, frame 0 had " + std::to_string(joint_count_)));
  uint8_t* fp = static_cast<uint8_t*>(frame_.mapped());
  const uint32_t head[4] = {vertex_count_, uint32_t(a.morph_targets().size()), uint32_t(m.size()),
                            a.skinned() ? 1u : 0u};
  std::memcpy(fp, head, 16);
  float weights[FACE_MAX_MORPH_TARGETS] = {};
  for (size_t t = 0; t < w.size() && t < FACE_MAX_MORPH_TARGETS; ++t) weights[t] = w[t];
  std::memcpy(fp + 16, weights, sizeof weights);
  std::memcpy(fp + FACE_FRAME_HEADER_BYTES, m.data(), m.size() * sizeof(glm::mat4));
  return m;
}

}  // namespace im::raster
