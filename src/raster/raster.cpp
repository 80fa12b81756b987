#include "raster/raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "formats/animation.h"
#include "vk/check.h"
#include "vk/compute.h"
#include "vk/recorder.h"
#include "vk/context.h"

namespace im::raster {

using vk::VulkanError;

static constexpr uint32_t kSetsPerPool = 64;
static constexpr VkFormat kColourFormat = VK_FORMAT_R8G8B8A8_UNORM;
static constexpr VkFormat kIdFormat = VK_FORMAT_R32_UINT;
static constexpr uint32_t kStorageSets = 64;
static constexpr VkDeviceSize kTongueSlot = 256;  // >= minStorageBufferOffsetAlignment (at most 256 by the spec)

static void fill_pc(PushConstants& pc, const glm::mat4& m, uint32_t object_id, bool textured, const DrawStyle& style);

Mesh make_quad(float x0, float y0, float x1, float y1, float z) {
  Mesh m;
  m.positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

static VkFormat pick_depth_format(const vk::Context& ctx) {
  const VkFormatFeatureFlags need =
      VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
  for (VkFormat f : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_D32_SFLOAT_S8_UINT, VK_FORMAT_X8_D24_UNORM_PACK32,
                     VK_FORMAT_D24_UNORM_S8_UINT, VK_FORMAT_D16_UNORM}) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(ctx.physical(), f, &fp);
    if ((fp.optimalTilingFeatures & need) == need) return f;
  }
  throw VulkanError("Vulkan: no depth format usable as an attachment and copy source");
}

Renderer::Renderer(const vk::Context& ctx, int width, int height, const RendererOptions& opt)
    : ctx_(ctx), width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw VulkanError("raster: target size must be positive");
  {
    uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical(), &n, nullptr);
    std::vector<VkQueueFamilyProperties> q(n);
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical(), &n, q.data());
    if (ctx.queue_family() >= n || !(q[ctx.queue_family()].queueFlags & VK_QUEUE_GRAPHICS_BIT))
      throw VulkanError("raster: the device's queue (family " + std::to_string(ctx.queue_family()) +
                        ") does not support graphics");
  }
  VkDevice d = ctx.device();
  try {
    depth_format_ = pick_depth_format(ctx);
    const uint32_t w = uint32_t(width), h = uint32_t(height);
    colour_ = vk::Image(ctx, w, h, kColourFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
    ids_ = vk::Image(ctx, w, h, kIdFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
    depth_ = vk::Image(ctx, w, h, depth_format_, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT);
    colour_read_ = vk::Buffer(ctx, colour_.host_bytes(), 0, vk::MemoryUse::Staging);
    ids_read_ = vk::Buffer(ctx, ids_.host_bytes(), 0, vk::MemoryUse::Staging);
    depth_read_ = vk::Buffer(ctx, depth_.host_bytes(), 0, vk::MemoryUse::Staging);
    sampler_ = vk::Sampler(ctx);

    // Render pass: clear everything, keep it, end in TRANSFER_SRC for read-back.
    VkAttachmentDescription att[3]{};
    const VkFormat fmts[3] = {kColourFormat, kIdFormat, depth_format_};
    for (int i = 0; i < 3; ++i) {
      att[i].format = fmts[i];
      att[i].samples = VK_SAMPLE_COUNT_1_BIT;
      att[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
      att[i].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
      att[i].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
      att[i].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
      att[i].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
      att[i].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    }
    VkAttachmentReference colour_refs[2] = {{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL},
                                            {1, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL}};
    VkAttachmentReference depth_ref{2, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 2;
    sub.pColorAttachments = colour_refs;
    sub.pDepthStencilAttachment = &depth_ref;
    VkSubpassDependency deps[2]{};
    // Earlier read-back copies (previous frame) before this frame's writes.
    deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    deps[0].dstSubpass = 0;
    deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[0].srcAccessMask = 0;
    deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT |
                           VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT |
                            VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT;
    // Attachment writes before the read-back copies.
    deps[1].srcSubpass = 0;
    deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    VkRenderPassCreateInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    rp.attachmentCount = 3;
    rp.pAttachments = att;
    rp.subpassCount = 1;
    rp.pSubpasses = &sub;
    rp.dependencyCount = 2;
    rp.pDependencies = deps;
    IM_VK_CHECK(vkCreateRenderPass(d, &rp, nullptr, &pass_));

    VkImageView views[3] = {colour_.view(), ids_.view(), depth_.view()};
    VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fb.renderPass = pass_;
    fb.attachmentCount = 3;
    fb.pAttachments = views;
    fb.width = w;
    fb.height = h;
    fb.layers = 1;
    IM_VK_CHECK(vkCreateFramebuffer(d, &fb, nullptr, &framebuffer_));

    // Set 0: the base-colour texture (the tongue's vertex shader reads it too).
    VkDescriptorSetLayoutBinding b{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                   VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    li.bindingCount = 1;
    li.pBindings = &b;
    IM_VK_CHECK(vkCreateDescriptorSetLayout(d, &li, nullptr, &set_layout_));
    // Set 1: two storage buffers for the vertex stage (face: morph data +
    // frame; tongue: its parameters twice).
    VkDescriptorSetLayoutBinding sb[2] = {
        {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
        {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}};
    li.bindingCount = 2;
    li.pBindings = sb;
    IM_VK_CHECK(vkCreateDescriptorSetLayout(d, &li, nullptr, &storage_layout_));
    VkDescriptorSetLayout sets[2] = {set_layout_, storage_layout_};
    VkPushConstantRange pr{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(PushConstants)};
    VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pli.setLayoutCount = 2;
    pli.pSetLayouts = sets;
    pli.pushConstantRangeCount = 1;
    pli.pPushConstantRanges = &pr;
    IM_VK_CHECK(vkCreatePipelineLayout(d, &pli, nullptr, &layout_));
    {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kStorageSets * 2};
      VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      pi.maxSets = kStorageSets;
      pi.poolSizeCount = 1;
      pi.pPoolSizes = &size;
      IM_VK_CHECK(vkCreateDescriptorPool(d, &pi, nullptr, &storage_pool_));
    }

    frag_ = vk::make_shader_module(d, "raster_mesh.frag");
    opaque_frag_ = vk::make_shader_module(d, "raster_opaque.frag");
    vert_ = vk::make_shader_module(d, "raster_mesh.vert");
    face_vert_ = vk::make_shader_module(d, "raster_face.vert");
    {
      VkVertexInputBindingDescription vb{0, 5 * sizeof(float), VK_VERTEX_INPUT_RATE_VERTEX};
      VkVertexInputAttributeDescription va[2] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                 {1, 0, VK_FORMAT_R32G32_SFLOAT, 3 * sizeof(float)}};
      VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
      vi.vertexBindingDescriptionCount = 1;
      vi.pVertexBindingDescriptions = &vb;
      vi.vertexAttributeDescriptionCount = 2;
      vi.pVertexAttributeDescriptions = va;
      pipeline_ = create_pipeline(opt, vert_, frag_, vi);
      opaque_pipeline_ = create_pipeline(opt, vert_, opaque_frag_, vi);
    }
    {
      // Face attributes: uv (2 floats), joints (4 uints), weights (4 floats).
      VkVertexInputBindingDescription vb{0, 10 * 4, VK_VERTEX_INPUT_RATE_VERTEX};
      VkVertexInputAttributeDescription va[3] = {{1, 0, VK_FORMAT_R32G32_SFLOAT, 0},
                                                 {2, 0, VK_FORMAT_R32G32B32A32_UINT, 8},
                                                 {3, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 24}};
      VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
      vi.vertexBindingDescriptionCount = 1;
      vi.pVertexBindingDescriptions = &vb;
      vi.vertexAttributeDescriptionCount = 3;
      vi.pVertexAttributeDescriptions = va;
      face_pipeline_ = create_pipeline(opt, face_vert_, opaque_frag_, vi);
    }
    opt_ = opt;  // the tongue's pipeline is made on its first draw_tongue()
    tongue_params_ = vk::Buffer(ctx, size_t(kTongueSlot) * kMaxTongueDraws, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                vk::MemoryUse::Staging);
    for (int k = 0; k < kMaxTongueDraws; ++k)
      tongue_sets_.push_back(allocate_storage_set(tongue_params_.handle(), kTongueSlot * k,
                                                  sizeof(TongueParams), tongue_params_.handle(),
                                                  kTongueSlot * k, sizeof(TongueParams)));

    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    cpi.queueFamilyIndex = ctx.queue_family();
    IM_VK_CHECK(vkCreateCommandPool(d, &cpi, nullptr, &cmd_pool_));
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = cmd_pool_;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    IM_VK_CHECK(vkAllocateCommandBuffers(d, &cai, &cmd_));
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    IM_VK_CHECK(vkCreateFence(d, &fi, nullptr, &fence_));
    uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical(), &n, nullptr);
    std::vector<VkQueueFamilyProperties> q(n);
    vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical(), &n, q.data());
    if (q[ctx.queue_family()].timestampValidBits != 0) {
      VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = 3;
      IM_VK_CHECK(vkCreateQueryPool(d, &qi, nullptr, &queries_));
    }

    // A 1x1 white texture for untextured draws.
    white_ = vk::Image(ctx, 1, 1, kColourFormat, VK_IMAGE_USAGE_SAMPLED_BIT);
    const uint8_t white[4] = {255, 255, 255, 255};
    white_.upload(ctx, white, 4);
    white_set_ = allocate_set(white_.view());
  } catch (...) {
    destroy();
    throw;
  }
}

VkPipeline Renderer::create_pipeline(const RendererOptions& opt, VkShaderModule vert, VkShaderModule frag,
                                     const VkPipelineVertexInputStateCreateInfo& vi) {
  VkDevice d = ctx_.device();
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
  VkRect2D sc{{0, 0}, {uint32_t(width_), uint32_t(height_)}};
  VkPipelineViewportStateCreateInfo vs{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vs.viewportCount = 1;
  vs.pViewports = &vp;
  vs.scissorCount = 1;
  vs.pScissors = &sc;
  VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = opt.cull;
  rs.frontFace = opt.front_face;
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
  gi.layout = layout_;
  gi.renderPass = pass_;
  gi.subpass = 0;
  VkPipeline p = VK_NULL_HANDLE;
  IM_VK_CHECK(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &gi, nullptr, &p));
  return p;
}

VkDescriptorSet Renderer::allocate_storage_set(VkBuffer b0, VkDeviceSize off0, VkDeviceSize size0, VkBuffer b1,
                                               VkDeviceSize off1, VkDeviceSize size1) {
  if (storage_sets_ == kStorageSets) throw VulkanError("raster: too many faces (descriptor pool exhausted)");
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = storage_pool_;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &storage_layout_;
  VkDescriptorSet set = VK_NULL_HANDLE;
  IM_VK_CHECK(vkAllocateDescriptorSets(ctx_.device(), &ai, &set));
  ++storage_sets_;
  VkDescriptorBufferInfo bi[2] = {{b0, off0, size0}, {b1, off1, size1}};
  VkWriteDescriptorSet w[2]{};
  for (int k = 0; k < 2; ++k) {
    w[k] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w[k].dstSet = set;
    w[k].dstBinding = uint32_t(k);
    w[k].descriptorCount = 1;
    w[k].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w[k].pBufferInfo = &bi[k];
  }
  vkUpdateDescriptorSets(ctx_.device(), 2, w, 0, nullptr);
  return set;
}

VkDescriptorSet Renderer::allocate_set(VkImageView view) {
  VkDevice d = ctx_.device();
  if (pools_.empty() || sets_in_pool_ == kSetsPerPool) {
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, kSetsPerPool};
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = kSetsPerPool;
    pi.poolSizeCount = 1;
    pi.pPoolSizes = &size;
    VkDescriptorPool p = VK_NULL_HANDLE;
    IM_VK_CHECK(vkCreateDescriptorPool(d, &pi, nullptr, &p));
    pools_.push_back(p);
    sets_in_pool_ = 0;
  }
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pools_.back();
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &set_layout_;
  VkDescriptorSet set = VK_NULL_HANDLE;
  IM_VK_CHECK(vkAllocateDescriptorSets(d, &ai, &set));
  ++sets_in_pool_;
  VkDescriptorImageInfo ii{sampler_.handle(), view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  w.dstSet = set;
  w.dstBinding = 0;
  w.descriptorCount = 1;
  w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  w.pImageInfo = &ii;
  vkUpdateDescriptorSets(d, 1, &w, 0, nullptr);
  return set;
}

void Renderer::destroy() {
  VkDevice d = ctx_.device();
  // render() waits for its submit before returning, so nothing is in flight.
  for (VkDescriptorPool p : pools_) vkDestroyDescriptorPool(d, p, nullptr);
  pools_.clear();
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (fence_) vkDestroyFence(d, fence_, nullptr);
  if (cmd_pool_) vkDestroyCommandPool(d, cmd_pool_, nullptr);
  if (storage_pool_) vkDestroyDescriptorPool(d, storage_pool_, nullptr);
  storage_pool_ = VK_NULL_HANDLE;
  for (VkPipeline* p : {&pipeline_, &opaque_pipeline_, &face_pipeline_, &tongue_pipeline_}) {
    if (*p) vkDestroyPipeline(d, *p, nullptr);
    *p = VK_NULL_HANDLE;
  }
  for (VkShaderModule* m : {&vert_, &frag_, &opaque_frag_, &face_vert_, &tongue_vert_}) {
    if (*m) vkDestroyShaderModule(d, *m, nullptr);
    *m = VK_NULL_HANDLE;
  }
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(d, set_layout_, nullptr);
  if (storage_layout_) vkDestroyDescriptorSetLayout(d, storage_layout_, nullptr);
  storage_layout_ = VK_NULL_HANDLE;
  faces_.clear();
  tongue_sets_.clear();
  tongue_params_.reset();
  if (framebuffer_) vkDestroyFramebuffer(d, framebuffer_, nullptr);
  if (pass_) vkDestroyRenderPass(d, pass_, nullptr);
  queries_ = VK_NULL_HANDLE;
  fence_ = VK_NULL_HANDLE;
  cmd_pool_ = VK_NULL_HANDLE;
  cmd_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  framebuffer_ = VK_NULL_HANDLE;
  pass_ = VK_NULL_HANDLE;
  textures_.clear();
  white_.reset();
  vertex_buf_.reset();
  index_buf_.reset();
  colour_.reset();
  ids_.reset();
  depth_.reset();
  colour_read_.reset();
  ids_read_.reset();
  depth_read_.reset();
  sampler_.reset();
}

Renderer::~Renderer() { destroy(); }

int Renderer::add_texture(const Rgba8Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.px.size() != size_t(image.width) * image.height * 4)
    throw VulkanError("raster: add_texture needs a non-empty RGBA8 image");
  Texture t;
  t.image = vk::Image(ctx_, uint32_t(image.width), uint32_t(image.height), kColourFormat, VK_IMAGE_USAGE_SAMPLED_BIT);
  t.image.upload(ctx_, image.px.data(), image.px.size());
  t.set = allocate_set(t.image.view());
  textures_.push_back(std::move(t));
  return int(textures_.size()) - 1;
}

void Renderer::draw(const Mesh& mesh, const glm::mat4& clip_from_model, uint32_t object_id, int texture, bool unlit) {
  DrawStyle s;
  s.unlit = unlit;
  draw(mesh, clip_from_model, object_id, texture, s);
}

void Renderer::draw(const Mesh& mesh, const glm::mat4& m, uint32_t object_id, int texture, const DrawStyle& style) {
  if (texture >= int(textures_.size())) throw VulkanError("raster: draw with unknown texture " + std::to_string(texture));
  const size_t nv = mesh.positions.size();
  if (!mesh.uvs.empty() && mesh.uvs.size() != nv) throw VulkanError("raster: mesh has uvs.size() != positions.size()");
  if (nv == 0) return;
  if (nv > size_t(INT32_MAX) / 2) throw VulkanError("raster: mesh too large");
  for (uint32_t i : mesh.indices)
    if (i >= nv) throw VulkanError("raster: mesh index " + std::to_string(i) + " out of range");
  const size_t count = mesh.indices.empty() ? nv : mesh.indices.size();
  if (count % 3 != 0) throw VulkanError("raster: mesh index count is not a multiple of 3");

  Draw dr{};
  fill_pc(dr.pc, m, object_id, texture >= 0, style);
  dr.texture = texture;
  dr.first_index = uint32_t(indices_.size());
  dr.index_count = uint32_t(count);
  dr.vertex_offset = int32_t(vertices_.size() / 5);
  for (size_t i = 0; i < nv; ++i) {
    const glm::vec3& p = mesh.positions[i];
    const glm::vec2 uv = mesh.uvs.empty() ? glm::vec2(0) : mesh.uvs[i];
    vertices_.insert(vertices_.end(), {p.x, p.y, p.z, uv.x, uv.y});
  }
  if (mesh.indices.empty())
    for (size_t i = 0; i < nv; ++i) indices_.push_back(uint32_t(i));
  else
    indices_.insert(indices_.end(), mesh.indices.begin(), mesh.indices.end());
  draws_.push_back(dr);
}

static void fill_pc(PushConstants& pc, const glm::mat4& m, uint32_t object_id, bool textured, const DrawStyle& style) {
  pc.clip_from_model = m;
  pc.colour = style.colour;
  glm::vec3 l(0, 0, 1);
  if (!style.unlit) {
    // Headlight: the model-space direction of the ray through the image centre.
    const glm::mat4 inv = glm::inverse(m);
    glm::vec4 a = inv * glm::vec4(0, 0, 0, 1), b = inv * glm::vec4(0, 0, 1, 1);
    glm::vec3 dir = glm::vec3(b) / b.w - glm::vec3(a) / a.w;
    if (std::isfinite(dir.x) && std::isfinite(dir.y) && std::isfinite(dir.z) && glm::length(dir) > 0)
      l = glm::normalize(dir);
  }
  pc.light = glm::vec4(l, style.ambient);
  pc.object_id = object_id;
  pc.flags = (style.unlit ? RASTER_FLAG_UNLIT : 0u) | (textured ? RASTER_FLAG_TEXTURED : 0u) |
             (style.alpha_cutout ? RASTER_FLAG_ALPHA_CUTOUT : 0u) |
             (style.dark_back_faces ? RASTER_FLAG_DARK_BACK_FACES : 0u) |
             (style.outside_clockwise ? RASTER_FLAG_OUTSIDE_CW : 0u);
}

// The face's buffers (face_eval.glsl's layout), shared by the renderer and
// evaluate_face_gpu().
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

// 40 bytes a vertex: uv (2 floats), joints (4 uints), weights (4 floats).
static void pack_attrs(const Animation& a, uint32_t joint_count, uint8_t* ap) {
  const bool skinned = a.skinned();
  for (size_t i = 0; i < a.vertex_count(); ++i) {
    const glm::vec2 uv = a.uvs().empty() ? glm::vec2(0) : a.uvs()[i];
    const glm::uvec4 j = skinned ? a.joints()[i] : glm::uvec4(0);
    const glm::vec4 w = skinned ? a.weights()[i] : glm::vec4(0);
    for (int c = 0; c < FACE_JOINTS_PER_VERTEX; ++c)
      if (skinned && j[c] >= joint_count)
        throw VulkanError("raster: face vertex " + std::to_string(i) + " uses a joint out of range");
    std::memcpy(ap + i * 40, &uv, 8);
    std::memcpy(ap + i * 40 + 8, &j, 16);
    std::memcpy(ap + i * 40 + 24, &w, 16);
  }
}

static size_t frame_bytes(uint32_t joint_count) { return FACE_FRAME_HEADER_BYTES + size_t(std::max<uint32_t>(joint_count, 1)) * 64; }

// Returns the frame's joint matrices (the node's world when unskinned).
static std::vector<glm::mat4> pack_frame(const Animation& a, int frame, uint32_t joint_count, uint8_t* fp) {
  const std::vector<float> w = a.morph_weights(frame);
  std::vector<glm::mat4> m = a.joint_matrices(frame);
  if (m.size() != std::max<uint32_t>(joint_count, 1)) throw VulkanError("raster: joint count changed between frames");
  const uint32_t head[4] = {uint32_t(a.vertex_count()), uint32_t(a.morph_targets().size()), uint32_t(m.size()),
                            a.skinned() ? 1u : 0u};
  std::memcpy(fp, head, 16);
  float weights[FACE_MAX_MORPH_TARGETS] = {};
  for (size_t t = 0; t < w.size() && t < FACE_MAX_MORPH_TARGETS; ++t) weights[t] = w[t];
  std::memcpy(fp + 16, weights, sizeof weights);
  std::memcpy(fp + FACE_FRAME_HEADER_BYTES, m.data(), m.size() * 64);
  return m;
}

int Renderer::add_face(const Animation& a) {
  const size_t n = a.vertex_count();
  if (n == 0 || a.triangles().empty()) throw VulkanError("raster: add_face needs a mesh with triangles");
  const size_t nt = a.morph_targets().size();
  if (nt > FACE_MAX_MORPH_TARGETS)
    throw VulkanError("raster: the face has " + std::to_string(nt) + " morph targets; at most " +
                      std::to_string(FACE_MAX_MORPH_TARGETS) + " are supported");
  Face f;
  f.vertex_count = uint32_t(n);
  f.target_count = uint32_t(nt);
  f.skinned = a.skinned();
  f.joint_count = uint32_t(a.joint_matrices(0).size());  // 1 (the node's world) when unskinned
  f.index_count = uint32_t(a.triangles().size());
  f.source = &a;
  f.morph = vk::Buffer(ctx_, (nt + 1) * n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  pack_morph(a, static_cast<float*>(f.morph.mapped()));
  f.attrs = vk::Buffer(ctx_, n * 40, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, vk::MemoryUse::Staging);
  pack_attrs(a, f.joint_count, static_cast<uint8_t*>(f.attrs.mapped()));
  f.indices = vk::Buffer(ctx_, f.index_count * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, vk::MemoryUse::Staging);
  std::memcpy(f.indices.mapped(), a.triangles().data(), size_t(f.index_count) * 4);
  f.frame = vk::Buffer(ctx_, frame_bytes(f.joint_count), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  f.texture = a.texture().px.empty() ? -1 : add_texture(a.texture());
  f.set = allocate_storage_set(f.morph.handle(), 0, VK_WHOLE_SIZE, f.frame.handle(), 0, VK_WHOLE_SIZE);
  faces_.push_back(std::move(f));
  return int(faces_.size()) - 1;
}

void Renderer::draw_face(int face, const Animation& a, int frame, const glm::mat4& clip_from_world,
                         uint32_t object_id, const DrawStyle& style_in) {
  if (face < 0 || face >= int(faces_.size())) throw VulkanError("raster: draw_face with unknown face " + std::to_string(face));
  Face& f = faces_[size_t(face)];
  if (f.drawn) throw VulkanError("raster: a face may be drawn once per render()");
  if (&a != f.source) throw VulkanError("raster: draw_face with another animation than add_face's");
  const std::vector<glm::mat4> m = pack_frame(a, frame, f.joint_count, static_cast<uint8_t*>(f.frame.mapped()));
  DrawStyle style = style_in;
  style.colour *= a.base_color_factor();
  // glTF: a mirroring world transform (negative determinant) reverses the
  // winding, so the outside of a mirrored face turns the other way round.
  if (glm::determinant(glm::mat3(m[0])) < 0.0f) style.outside_clockwise = !style.outside_clockwise;
  Draw dr{};
  fill_pc(dr.pc, clip_from_world, object_id, f.texture >= 0, style);
  dr.texture = f.texture;
  dr.first_index = 0;
  dr.index_count = f.index_count;
  dr.vertex_offset = 0;
  dr.kind = Kind::kFace;
  dr.face = face;
  f.drawn = true;
  draws_.push_back(dr);
}

void Renderer::draw_tongue(const TongueParams& p, int texture, const glm::mat4& clip_from_model,
                           uint32_t object_id, const DrawStyle& style) {
  if (texture < 0 || texture >= int(textures_.size()))
    throw VulkanError("raster: draw_tongue needs a texture, got " + std::to_string(texture));
  if (tongue_draws_ == kMaxTongueDraws) throw VulkanError("raster: too many tongue draws in one render()");
  const vk::Image& img = textures_[size_t(texture)].image;
  if (p.width < 2 || p.height < 2 || uint32_t(p.width) != img.width() || uint32_t(p.height) != img.height())
    throw VulkanError("raster: draw_tongue: the parameters' grid is not the texture's size");
  if (!tongue_pipeline_) {
    tongue_vert_ = vk::make_shader_module(ctx_.device(), "raster_tongue.vert");
    VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    tongue_pipeline_ = create_pipeline(opt_, tongue_vert_, frag_, vi);
  }
  const int slot = tongue_draws_++;
  std::memcpy(static_cast<uint8_t*>(tongue_params_.mapped()) + kTongueSlot * slot, &p, sizeof p);
  Draw dr{};
  fill_pc(dr.pc, clip_from_model, object_id, true, style);
  dr.texture = texture;
  dr.first_index = uint32_t(indices_.size());
  const uint32_t W = uint32_t(p.width), H = uint32_t(p.height);
  for (uint32_t j = 0; j + 1 < H; ++j)
    for (uint32_t i = 0; i + 1 < W; ++i) {
      const uint32_t a = j * W + i, b = a + 1, c = a + W, d = c + 1;
      indices_.insert(indices_.end(), {a, c, b, b, c, d});
    }
  dr.index_count = uint32_t(indices_.size()) - dr.first_index;
  dr.vertex_offset = 0;
  dr.kind = Kind::kTongue;
  dr.tongue = slot;
  draws_.push_back(dr);
}

void Renderer::ensure_buffers(size_t vertex_bytes, size_t index_bytes) {
  // Host-visible buffers (device-local too on unified memory such as
  // lavapipe); host writes before vkQueueSubmit are visible to the device.
  if (!vertex_buf_ || vertex_buf_.size() < vertex_bytes)
    vertex_buf_ = vk::Buffer(ctx_, std::max(vertex_bytes * 3 / 2, size_t(4096)), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                             vk::MemoryUse::Staging);
  if (!index_buf_ || index_buf_.size() < index_bytes)
    index_buf_ = vk::Buffer(ctx_, std::max(index_bytes * 3 / 2, size_t(4096)), VK_BUFFER_USAGE_INDEX_BUFFER_BIT,
                            vk::MemoryUse::Staging);
}

Frame Renderer::render(const glm::vec4& clear) {
  VkDevice d = ctx_.device();
  const size_t vbytes = vertices_.size() * sizeof(float), ibytes = indices_.size() * sizeof(uint32_t);
  if (!draws_.empty()) {
    ensure_buffers(std::max<size_t>(vbytes, 4), std::max<size_t>(ibytes, 4));
    std::memcpy(vertex_buf_.mapped(), vertices_.data(), vbytes);
    std::memcpy(index_buf_.mapped(), indices_.data(), ibytes);
  }

  IM_VK_CHECK(vkResetCommandBuffer(cmd_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  IM_VK_CHECK(vkBeginCommandBuffer(cmd_, &bi));
  if (queries_) {
    vkCmdResetQueryPool(cmd_, queries_, 0, 3);
    vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
  }
  VkClearValue cv[3]{};
  cv[0].color = {{clear.r, clear.g, clear.b, clear.a}};
  cv[1].color.uint32[0] = 0;
  cv[2].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rb.renderPass = pass_;
  rb.framebuffer = framebuffer_;
  rb.renderArea = {{0, 0}, {uint32_t(width_), uint32_t(height_)}};
  rb.clearValueCount = 3;
  rb.pClearValues = cv;
  vkCmdBeginRenderPass(cmd_, &rb, VK_SUBPASS_CONTENTS_INLINE);
  if (!draws_.empty()) {
    // Opaque draws use a fragment shader without discard, so that hidden
    // fragments are rejected by an early depth test before shading; the face
    // is opaque (its back faces are coloured, not discarded).
    VkPipeline bound = VK_NULL_HANDLE;
    Kind geometry = Kind::kMesh;
    int geometry_face = -2;
    for (const Draw& dr : draws_) {
      const VkPipeline p = dr.kind == Kind::kFace     ? face_pipeline_
                           : dr.kind == Kind::kTongue ? tongue_pipeline_
                           : (dr.pc.flags & RASTER_FLAG_ALPHA_CUTOUT) ? pipeline_
                                                              : opaque_pipeline_;
      if (p != bound) {
        vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
        bound = p;
      }
      if (dr.kind != geometry || dr.face != geometry_face) {
        // Each face has its own buffers; meshes share the renderer's and the
        // tongue needs only the index buffer.
        VkDeviceSize off = 0;
        if (dr.kind == Kind::kMesh) {
          VkBuffer vb = vertex_buf_.handle();
          vkCmdBindVertexBuffers(cmd_, 0, 1, &vb, &off);
          vkCmdBindIndexBuffer(cmd_, index_buf_.handle(), 0, VK_INDEX_TYPE_UINT32);
        } else if (dr.kind == Kind::kFace) {
          const Face& f = faces_[size_t(dr.face)];
          VkBuffer vb = f.attrs.handle();
          vkCmdBindVertexBuffers(cmd_, 0, 1, &vb, &off);
          vkCmdBindIndexBuffer(cmd_, f.indices.handle(), 0, VK_INDEX_TYPE_UINT32);
        } else {
          vkCmdBindIndexBuffer(cmd_, index_buf_.handle(), 0, VK_INDEX_TYPE_UINT32);
        }
        geometry = dr.kind;
        geometry_face = dr.face;
      }
      VkDescriptorSet sets[2] = {dr.texture >= 0 ? textures_[size_t(dr.texture)].set : white_set_, VK_NULL_HANDLE};
      uint32_t nsets = 1;
      if (dr.kind == Kind::kFace) sets[1] = faces_[size_t(dr.face)].set, nsets = 2;
      if (dr.kind == Kind::kTongue) sets[1] = tongue_sets_[size_t(dr.tongue)], nsets = 2;
      vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, nsets, sets, 0, nullptr);
      vkCmdPushConstants(cmd_, layout_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                         sizeof(PushConstants), &dr.pc);
      vkCmdDrawIndexed(cmd_, dr.index_count, 1, dr.first_index, dr.vertex_offset, 0);
    }
  }
  vkCmdEndRenderPass(cmd_);
  if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_ALL_GRAPHICS_BIT, queries_, 2);
  // The render pass leaves every attachment in TRANSFER_SRC_OPTIMAL.
  colour_.record_copy_to(cmd_, colour_read_);
  ids_.record_copy_to(cmd_, ids_read_);
  depth_.record_copy_to(cmd_, depth_read_);
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
  if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
  IM_VK_CHECK(vkEndCommandBuffer(cmd_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  IM_VK_CHECK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  IM_VK_CHECK(vkWaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX));
  IM_VK_CHECK(vkResetFences(d, 1, &fence_));
  colour_.set_layout(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  ids_.set_layout(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  depth_.set_layout(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  vertices_.clear();
  indices_.clear();
  draws_.clear();
  tongue_draws_ = 0;
  for (Face& fc : faces_) fc.drawn = false;

  Frame f;
  f.width = width_;
  f.height = height_;
  const size_t n = size_t(width_) * height_;
  f.colour = Rgba8Image(width_, height_);
  std::memcpy(f.colour.px.data(), colour_read_.mapped(), n * 4);
  f.ids.resize(n);
  std::memcpy(f.ids.data(), ids_read_.mapped(), n * 4);
  f.depth.resize(n);
  const uint8_t* dp = static_cast<const uint8_t*>(depth_read_.mapped());
  switch (depth_format_) {
    case VK_FORMAT_D32_SFLOAT:
    case VK_FORMAT_D32_SFLOAT_S8_UINT: std::memcpy(f.depth.data(), dp, n * 4); break;
    case VK_FORMAT_X8_D24_UNORM_PACK32:
    case VK_FORMAT_D24_UNORM_S8_UINT:
      for (size_t i = 0; i < n; ++i) {
        uint32_t v;
        std::memcpy(&v, dp + i * 4, 4);
        f.depth[i] = float(v & 0xFFFFFFu) / float(0xFFFFFF);
      }
      break;
    default:
      for (size_t i = 0; i < n; ++i) {
        uint16_t v;
        std::memcpy(&v, dp + i * 2, 2);
        f.depth[i] = float(v) / 65535.0f;
      }
  }
  if (queries_) {
    uint64_t t[3] = {0, 0, 0};
    IM_VK_CHECK(vkGetQueryPoolResults(d, queries_, 0, 3, sizeof t, t, 8,
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const double period = double(ctx_.props().limits.timestampPeriod) * 1e-6;
    f.gpu_ms = double(t[1] - t[0]) * period;
    f.pass_ms = double(t[2] - t[0]) * period;
  }
  return f;
}

static inline float texel(const Rgba8Image& t, int x, int y, int c) {
  x = std::clamp(x, 0, t.width - 1);
  y = std::clamp(y, 0, t.height - 1);
  return float(t.at(x, y)[c]);
}

Rgba8Image fullscreen_quad_reference(const Rgba8Image& tex, int width, int height) {
  Rgba8Image out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      // Pixel centre -> uv -> texel space (texel centres at integer + 0.5).
      const double u = (x + 0.5) / width * tex.width - 0.5, v = (y + 0.5) / height * tex.height - 0.5;
      const int x0 = int(std::floor(u)), y0 = int(std::floor(v));
      const float fx = float(u - x0), fy = float(v - y0);
      for (int c = 0; c < 4; ++c) {
        const float a = texel(tex, x0, y0, c) * (1 - fx) + texel(tex, x0 + 1, y0, c) * fx;
        const float b = texel(tex, x0, y0 + 1, c) * (1 - fx) + texel(tex, x0 + 1, y0 + 1, c) * fx;
        out.at(x, y)[c] = uint8_t(std::lround(std::clamp(a * (1 - fy) + b * fy, 0.0f, 255.0f)));
      }
    }
  return out;
}

std::vector<std::vector<glm::vec3>> evaluate_face_gpu(const vk::Context& ctx, const Animation& a,
                                                      const std::vector<int>& frames) {
  const size_t n = a.vertex_count(), nt = a.morph_targets().size();
  if (nt > FACE_MAX_MORPH_TARGETS) throw VulkanError("raster: too many morph targets");
  const uint32_t joints = uint32_t(a.joint_matrices(0).size());
  vk::Buffer morph(ctx, (nt + 1) * n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  vk::Buffer fr(ctx, frame_bytes(joints), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  std::vector<uint8_t> attrs(n * 40);
  pack_morph(a, static_cast<float*>(morph.mapped()));
  pack_attrs(a, joints, attrs.data());
  vk::Buffer jb(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  vk::Buffer wb(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  vk::Buffer out(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(static_cast<uint8_t*>(jb.mapped()) + i * 16, attrs.data() + i * 40 + 8, 16);
    std::memcpy(static_cast<uint8_t*>(wb.mapped()) + i * 16, attrs.data() + i * 40 + 24, 16);
  }
  const VkDescriptorType sb = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  vk::Kernel k(ctx, "face_eval.comp", {sb, sb, sb, sb, sb}, 0);
  std::vector<std::vector<glm::vec3>> result;
  for (int frame : frames) {
    pack_frame(a, frame, joints, static_cast<uint8_t*>(fr.mapped()));
    vk::Recorder rec(ctx);
    rec.dispatch(k,
                 {vk::Binding::buffer_of(morph), vk::Binding::buffer_of(fr), vk::Binding::buffer_of(jb),
                  vk::Binding::buffer_of(wb), vk::Binding::buffer_of(out)},
                 nullptr, 0, uint32_t((n + 63) / 64));
    std::vector<float> o(n * 4);
    rec.download(out, o.data(), n * 16);
    rec.submit();
    std::vector<glm::vec3> p(n);
    for (size_t i = 0; i < n; ++i) p[i] = glm::vec3(o[i * 4], o[i * 4 + 1], o[i * 4 + 2]);
    result.push_back(std::move(p));
  }
  return result;
}

}  // namespace im::raster
