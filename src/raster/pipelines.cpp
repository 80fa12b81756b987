#include "raster/pipelines.h"

#include <vector>

#include "raster/face_buffers.h"
#include "raster_config.h"
#include "vk/check.h"
#include "vk/compute.h"

namespace im::raster {

// Mesh vertices: position (3 floats), uv (2 floats).
static constexpr uint32_t kMeshVertexBytes = 5 * sizeof(float);

Pipelines::Pipelines(VkDevice d, VkRenderPass pass, uint32_t width, uint32_t height, VkCullModeFlags cull,
                     VkFrontFace front_face)
    : device_(d), pass_(pass), width_(width), height_(height), cull_(cull), front_face_(front_face) {
  VkDescriptorSetLayoutBinding b{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                 VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  li.bindingCount = 1;
  li.pBindings = &b;
  texture_layout_ = IM_VK_CREATE(vkCreateDescriptorSetLayout, d, li);
  VkDescriptorSetLayoutBinding sb[2] = {
      {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
      {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}};
  li.bindingCount = 2;
  li.pBindings = sb;
  storage_layout_ = IM_VK_CREATE(vkCreateDescriptorSetLayout, d, li);
  VkDescriptorSetLayout sets[2] = {texture_layout_.get(), storage_layout_.get()};
  VkPushConstantRange pr{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(PushConstants)};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 2;
  pli.pSetLayouts = sets;
  pli.pushConstantRangeCount = 1;
  pli.pPushConstantRanges = &pr;
  layout_ = IM_VK_CREATE(vkCreatePipelineLayout, d, pli);

  mesh_frag_ = vk::make_shader_module(d, "raster_mesh.frag");
  opaque_frag_ = vk::make_shader_module(d, "raster_opaque.frag");
  mesh_vert_ = vk::make_shader_module(d, "raster_mesh.vert");
  face_vert_ = vk::make_shader_module(d, "raster_face.vert");
  const std::vector<VkVertexInputAttributeDescription> mesh_attrs = {
      {0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0}, {1, 0, VK_FORMAT_R32G32_SFLOAT, 3 * sizeof(float)}};
  cutout_ = make(mesh_vert_.get(), mesh_frag_.get(), kMeshVertexBytes, mesh_attrs);
  opaque_ = make(mesh_vert_.get(), opaque_frag_.get(), kMeshVertexBytes, mesh_attrs);
  face_ = make(face_vert_.get(), opaque_frag_.get(), FaceBuffers::kAttrBytes,
               {{1, 0, VK_FORMAT_R32G32_SFLOAT, FaceBuffers::kAttrUv},
                {2, 0, VK_FORMAT_R32G32B32A32_UINT, FaceBuffers::kAttrJoints},
                {3, 0, VK_FORMAT_R32G32B32A32_SFLOAT, FaceBuffers::kAttrWeights}});
}

VkPipeline Pipelines::tongue() {
  if (!tongue_) {
    tongue_vert_ = vk::make_shader_module(device_, "raster_tongue.vert");
    tongue_ = make(tongue_vert_.get(), mesh_frag_.get(), 0, {});
  }
  return tongue_.get();
}

vk::Handle<VkPipeline> Pipelines::make(VkShaderModule vert, VkShaderModule frag, uint32_t stride,
                                       const std::vector<VkVertexInputAttributeDescription>& attrs) const {
  // One vertex buffer (binding 0) of `stride` bytes a vertex, or none.
  VkVertexInputBindingDescription vb{0, stride, VK_VERTEX_INPUT_RATE_VERTEX};
  VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  if (!attrs.empty()) {
    vi.vertexBindingDescriptionCount = 1;
    vi.pVertexBindingDescriptions = &vb;
    vi.vertexAttributeDescriptionCount = uint32_t(attrs.size());
    vi.pVertexAttributeDescriptions = attrs.data();
  }
  VkPipelineShaderStageCreateInfo stages[2]{};
  stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vert;
  stages[0].pName = "main";
  stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = frag;
  stages[1].pName = "main";

  VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkViewport vp{0, 0, float(width_), float(height_), 0.0f, 1.0f};
  VkRect2D sc{{0, 0}, {width_, height_}};
  VkPipelineViewportStateCreateInfo vs{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vs.viewportCount = 1;
  vs.pViewports = &vp;
  vs.scissorCount = 1;
  vs.pScissors = &sc;
  VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = cull_;
  rs.frontFace = front_face_;
  rs.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  ds.depthTestEnable = VK_TRUE;
  ds.depthWriteEnable = VK_TRUE;
  ds.depthCompareOp = VK_COMPARE_OP_LESS;
  VkPipelineColorBlendAttachmentState cb[2]{};
  // Blending off (the id target is an integer format); identical states,
  // since independentBlend is not enabled.
  for (auto& c : cb) c.colorWriteMask = 0xF;
  VkPipelineColorBlendStateCreateInfo cbs{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  cbs.attachmentCount = 2;
  cbs.pAttachments = cb;
  VkGraphicsPipelineCreateInfo gi{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  gi.stageCount = 2;
  gi.pStages = stages;
  gi.pVertexInputState = &vi;
  gi.pInputAssemblyState = &ia;
  gi.pViewportState = &vs;
  gi.pRasterizationState = &rs;
  gi.pMultisampleState = &ms;
  gi.pDepthStencilState = &ds;
  gi.pColorBlendState = &cbs;
  gi.layout = layout_.get();
  gi.renderPass = pass_;
  gi.subpass = 0;
  VkPipeline p = VK_NULL_HANDLE;
  IM_VK_CHECK(vkCreateGraphicsPipelines(device_, VK_NULL_HANDLE, 1, &gi, nullptr, &p));
  return vk::Handle<VkPipeline>(device_, p);
}

}  // namespace im::raster
