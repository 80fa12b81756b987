#include "raster/attachments.h"

#include <cstring>

#include "raster/raster.h"
#include "vk/check.h"
#include "vk/commands.h"
#include "vk/context.h"

namespace im::raster {

static VkFormat pick_depth_format(const vk::Context& ctx) {
  const VkFormatFeatureFlags need =
      VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
  for (VkFormat f : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_D32_SFLOAT_S8_UINT, VK_FORMAT_X8_D24_UNORM_PACK32,
                     VK_FORMAT_D24_UNORM_S8_UINT, VK_FORMAT_D16_UNORM}) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(ctx.physical(), f, &fp);
    if ((fp.optimalTilingFeatures & need) == need) return f;
  }
  throw vk::VulkanError("Vulkan: no depth format usable as an attachment and copy source");
}

// Clear everything, keep it, end in TRANSFER_SRC for the read-back.
static vk::Handle<VkRenderPass> make_pass(VkDevice d, VkFormat depth_format) {
  VkAttachmentDescription att[3]{};
  const VkFormat fmts[3] = {Attachments::kColourFormat, Attachments::kIdFormat, depth_format};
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
  deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                         VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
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
  return IM_VK_CREATE(vkCreateRenderPass, d, rp);
}

Attachments::Attachments(const vk::Context& ctx, uint32_t w, uint32_t h) {
  const VkFormat depth_format = pick_depth_format(ctx);
  colour_ = vk::Image(ctx, w, h, kColourFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
  ids_ = vk::Image(ctx, w, h, kIdFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
  depth_ = vk::Image(ctx, w, h, depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT);
  colour_read_ = vk::Buffer(ctx, colour_.host_bytes(), 0, vk::MemoryUse::Staging);
  ids_read_ = vk::Buffer(ctx, ids_.host_bytes(), 0, vk::MemoryUse::Staging);
  depth_read_ = vk::Buffer(ctx, depth_.host_bytes(), 0, vk::MemoryUse::Staging);
  pass_ = make_pass(ctx.device(), depth_format);
  VkImageView views[3] = {colour_.view(), ids_.view(), depth_.view()};
  VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
  fb.renderPass = pass_.get();
  fb.attachmentCount = 3;
  fb.pAttachments = views;
  fb.width = w;
  fb.height = h;
  fb.layers = 1;
  framebuffer_ = IM_VK_CREATE(vkCreateFramebuffer, ctx.device(), fb);
}

void Attachments::begin_pass(VkCommandBuffer cmd, const glm::vec4& clear) const {
  VkClearValue cv[3]{};
  cv[0].color = {{clear.r, clear.g, clear.b, clear.a}};
  cv[1].color.uint32[0] = 0;
  cv[2].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rb.renderPass = pass_.get();
  rb.framebuffer = framebuffer_.get();
  rb.renderArea = {{0, 0}, {width(), height()}};
  rb.clearValueCount = 3;
  rb.pClearValues = cv;
  vkCmdBeginRenderPass(cmd, &rb, VK_SUBPASS_CONTENTS_INLINE);
}

void Attachments::record_read_back(VkCommandBuffer cmd) {
  // The render pass leaves every attachment in TRANSFER_SRC_OPTIMAL.
  for (vk::Image* im : {&colour_, &ids_, &depth_}) im->set_layout(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  colour_.record_copy_to(cmd, colour_read_);
  ids_.record_copy_to(cmd, ids_read_);
  depth_.record_copy_to(cmd, depth_read_);
  vk::record_host_read_barrier(cmd);
}

void Attachments::read(Frame& f) const {
  const int w = int(width()), h = int(height());
  f.width = w;
  f.height = h;
  const size_t n = size_t(w) * h;
  f.colour = Rgba8Image(w, h);
  std::memcpy(f.colour.px.data(), colour_read_.mapped(), n * 4);
  f.ids.resize(n);
  std::memcpy(f.ids.data(), ids_read_.mapped(), n * 4);
  f.depth.resize(n);
  const uint8_t* dp = static_cast<const uint8_t*>(depth_read_.mapped());
  switch (depth_format()) {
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
}

}  // namespace im::raster
