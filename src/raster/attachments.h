// The raster pass's render target (part of raster::Renderer): colour
// R8G8B8A8_UNORM, object id R32_UINT and depth (D32_SFLOAT or the first
// depth format usable as an attachment and copy source), a host-visible
// read-back buffer for each, the render pass that clears all three and
// leaves them in TRANSFER_SRC_OPTIMAL, and its framebuffer.
#pragma once
#include <vulkan/vulkan.h>

#include <cstdint>
#include <glm/glm.hpp>

#include "vk/handle.h"
#include "vk/image.h"
#include "vk/resources.h"

namespace im::vk {
class Context;
}

namespace im::raster {

struct Frame;

class Attachments {
 public:
  static constexpr VkFormat kColourFormat = VK_FORMAT_R8G8B8A8_UNORM;
  static constexpr VkFormat kIdFormat = VK_FORMAT_R32_UINT;

  // Throws vk::VulkanError when no depth format can be an attachment and a
  // copy source.
  Attachments(const vk::Context& ctx, uint32_t width, uint32_t height);

  VkRenderPass pass() const { return pass_.get(); }
  VkFormat depth_format() const { return depth_.format(); }
  uint32_t width() const { return colour_.width(); }
  uint32_t height() const { return colour_.height(); }

  // Begins the render pass: colour cleared to `clear`, ids to 0, depth to 1.
  void begin_pass(VkCommandBuffer cmd, const glm::vec4& clear) const;
  // After the render pass ended: copies every attachment into its read-back
  // buffer, visible to the host once the submit has been waited for.
  void record_read_back(VkCommandBuffer cmd);
  // After that submit: f's size, colour, ids and depth (as floats in [0, 1]).
  void read(Frame& f) const;

 private:
  vk::Image colour_, ids_, depth_;
  vk::Buffer colour_read_, ids_read_, depth_read_;
  vk::Handle<VkRenderPass> pass_;
  vk::Handle<VkFramebuffer> framebuffer_;
};

}  // namespace im::raster
