// The raster pass's pipelines (part of raster::Renderer). One layout for all:
// set 0 the base-colour texture (combined image sampler, vertex + fragment:
// the tongue's vertex shader reads it too), set 1 two storage buffers for the
// vertex stage (the face: morph data + frame; the tongue: its parameters),
// and the push constants of raster_config.h. Four pipelines:
//   cutout   raster_mesh.vert + raster_mesh.frag (may discard: alpha cutout)
//   opaque   raster_mesh.vert + raster_opaque.frag (no discard: early depth test)
//   face     raster_face.vert + raster_opaque.frag (vertex attributes uv,
//            joints, weights: FaceBuffers::kAttrBytes a vertex)
//   tongue   raster_tongue.vert + raster_mesh.frag (no vertex attributes),
//            made on first use.
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "vk/handle.h"

namespace im::raster {

class Pipelines {
 public:
  // Pipelines for `pass` (subpass 0, two colour attachments and depth) with
  // a fixed width x height viewport, the given culling and front face.
  Pipelines(VkDevice device, VkRenderPass pass, uint32_t width, uint32_t height, VkCullModeFlags cull,
            VkFrontFace front_face);

  VkPipelineLayout layout() const { return layout_.get(); }
  VkDescriptorSetLayout texture_set_layout() const { return texture_layout_.get(); }
  VkDescriptorSetLayout storage_set_layout() const { return storage_layout_.get(); }
  VkPipeline mesh(bool alpha_cutout) const { return alpha_cutout ? cutout_.get() : opaque_.get(); }
  VkPipeline face() const { return face_.get(); }
  VkPipeline tongue();

 private:
  // `attrs` read binding 0, `stride` bytes a vertex; none: no vertex input.
  vk::Handle<VkPipeline> make(VkShaderModule vert, VkShaderModule frag, uint32_t stride,
                              const std::vector<VkVertexInputAttributeDescription>& attrs) const;

  VkDevice device_;
  VkRenderPass pass_;
  uint32_t width_, height_;
  VkCullModeFlags cull_;
  VkFrontFace front_face_;
  vk::Handle<VkDescriptorSetLayout> texture_layout_, storage_layout_;
  vk::Handle<VkPipelineLayout> layout_;
  vk::Handle<VkShaderModule> mesh_vert_, mesh_frag_, opaque_frag_, face_vert_, tongue_vert_;
  vk::Handle<VkPipeline> cutout_, opaque_, face_, tongue_;
};

}  // namespace im::raster
