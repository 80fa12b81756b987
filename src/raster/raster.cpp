#include "raster/raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "core/error.h"
#include "formats/animation.h"
#include "vk/check.h"
#include "vk/compute.h"
#include "vk/context.h"
#include "vk/recorder.h"

namespace im::raster {

using vk::VulkanError;

// Descriptor sets a pool holds (the allocator adds pools as needed); each set
// is one texture or two storage buffers.
static constexpr uint32_t kSetsPerPool = 64;
static const std::vector<VkDescriptorPoolSize> kRasterSetSizes = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1},
                                                                  {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2}};
static constexpr VkDeviceSize kTongueSlot = 256;  // >= minStorageBufferOffsetAlignment (at most 256 by the spec)

static void fill_pc(PushConstants& pc, const glm::mat4& m, uint32_t object_id, bool textured, const DrawStyle& style);

Mesh make_quad(float x0, float y0, float x1, float y1, float z) {
  Mesh m;
  m.positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

static uint32_t checked_size(int v) {
  if (v <= 0) throw VulkanError("raster: target size must be positive");
  return uint32_t(v);
}

Renderer::Renderer(const vk::Context& ctx, int width, int height, const RendererOptions& opt)
    : ctx_(ctx),
      width_(width),
      height_(height),
      target_(ctx, checked_size(width), checked_size(height)),
      pipelines_(ctx.device(), target_.pass(), uint32_t(width), uint32_t(height), opt.cull, opt.front_face),
      sampler_(ctx),
      sets_(ctx.device(), kSetsPerPool, kRasterSetSizes),
      cc_(ctx, 3) {
  tongue_params_ = vk::Buffer(ctx, size_t(kTongueSlot) * kMaxTongueDraws, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                              vk::MemoryUse::Staging);
  for (int k = 0; k < kMaxTongueDraws; ++k)
    tongue_sets_.push_back(storage_set(tongue_params_.handle(), kTongueSlot * k, sizeof(TongueParams),
                                       tongue_params_.handle(), kTongueSlot * k, sizeof(TongueParams)));
  // A 1x1 white texture for untextured draws.
  white_ = vk::Image(ctx, 1, 1, Attachments::kColourFormat, VK_IMAGE_USAGE_SAMPLED_BIT);
  const uint8_t white[4] = {255, 255, 255, 255};
  white_.upload(ctx, white, 4);
  white_set_ = texture_set(white_.view());
}

VkDescriptorSet Renderer::storage_set(VkBuffer b0, VkDeviceSize off0, VkDeviceSize size0, VkBuffer b1,
                                      VkDeviceSize off1, VkDeviceSize size1) {
  const VkDescriptorSet set = sets_.allocate(pipelines_.storage_set_layout());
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

VkDescriptorSet Renderer::texture_set(VkImageView view) {
  const VkDescriptorSet set = sets_.allocate(pipelines_.texture_set_layout());
  VkDescriptorImageInfo ii{sampler_.handle(), view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  w.dstSet = set;
  w.dstBinding = 0;
  w.descriptorCount = 1;
  w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  w.pImageInfo = &ii;
  vkUpdateDescriptorSets(ctx_.device(), 1, &w, 0, nullptr);
  return set;
}

int Renderer::add_texture(const Rgba8Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.px.size() != size_t(image.width) * image.height * 4)
    throw VulkanError("raster: add_texture needs a non-empty RGBA8 image");
  Texture t;
  t.image = vk::Image(ctx_, uint32_t(image.width), uint32_t(image.height), Attachments::kColourFormat,
                      VK_IMAGE_USAGE_SAMPLED_BIT);
  t.image.upload(ctx_, image.px.data(), image.px.size());
  t.set = texture_set(t.image.view());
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

int Renderer::add_face(const Animation& a) {
  if (a.vertex_count() == 0 || a.triangles().empty())
    throw InputError(where(a.source(), "mesh", "no triangles (the raster pass draws a triangle mesh)"));
  Face f{FaceBuffers(ctx_, a)};
  f.texture = a.texture().px.empty() ? -1 : add_texture(a.texture());
  f.set = storage_set(f.gpu.morph().handle(), 0, VK_WHOLE_SIZE, f.gpu.frame().handle(), 0, VK_WHOLE_SIZE);
  faces_.push_back(std::move(f));
  return int(faces_.size()) - 1;
}

void Renderer::draw_face(int face, const Animation& a, int frame, const glm::mat4& clip_from_world,
                         uint32_t object_id, const DrawStyle& style_in) {
  if (face < 0 || face >= int(faces_.size())) throw VulkanError("raster: draw_face with unknown face " + std::to_string(face));
  Face& f = faces_[size_t(face)];
  if (f.drawn) throw VulkanError("raster: a face may be drawn once per render()");
  if (&a != &f.gpu.source())
    throw InputError("raster: draw_face(" + std::to_string(face) + ") was given the animation of '" + a.source() +
                     "', not the one add_face uploaded ('" + f.gpu.source().source() + "')");
  const std::vector<glm::mat4> m = f.gpu.write_frame(frame);
  DrawStyle style = style_in;
  style.colour *= a.base_color_factor();
  // glTF: a mirroring world transform (negative determinant) reverses the
  // winding, so the outside of a mirrored face turns the other way round.
  if (glm::determinant(glm::mat3(m[0])) < 0.0f) style.outside_clockwise = !style.outside_clockwise;
  Draw dr{};
  fill_pc(dr.pc, clip_from_world, object_id, f.texture >= 0, style);
  dr.texture = f.texture;
  dr.first_index = 0;
  dr.index_count = f.gpu.index_count();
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
  if (tongue_draws_ == kMaxTongueDraws)
    throw InputError("raster: more than " + std::to_string(kMaxTongueDraws) +
                     " tongue draws in one render() (Renderer::kMaxTongueDraws)");
  const vk::Image& img = textures_[size_t(texture)].image;
  if (p.width < 2 || p.height < 2 || uint32_t(p.width) != img.width() || uint32_t(p.height) != img.height())
    throw VulkanError("raster: draw_tongue: the parameters' grid is not the texture's size");
  pipelines_.tongue();  // made on the first tongue draw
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
  const size_t vbytes = vertices_.size() * sizeof(float), ibytes = indices_.size() * sizeof(uint32_t);
  if (!draws_.empty()) {
    ensure_buffers(std::max<size_t>(vbytes, 4), std::max<size_t>(ibytes, 4));
    // (memcpy from an empty vector's null data() is undefined even for 0
    // bytes: UBSan in the sanitizer tree.)
    if (vbytes) std::memcpy(vertex_buf_.mapped(), vertices_.data(), vbytes);
    if (ibytes) std::memcpy(index_buf_.mapped(), indices_.data(), ibytes);
  }

  VkCommandBuffer cmd = cc_.begin();
  cc_.write_timestamp(VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0);
  target_.begin_pass(cmd, clear);
  if (!draws_.empty()) {
    // Opaque draws use a fragment shader without discard, so that hidden
    // fragments are rejected by an early depth test before shading; the face
    // is opaque (its back faces are coloured, not discarded).
    VkPipeline bound = VK_NULL_HANDLE;
    Kind geometry = Kind::kMesh;
    int geometry_face = -2;
    const VkPipelineLayout layout = pipelines_.layout();
    for (const Draw& dr : draws_) {
      const VkPipeline p = dr.kind == Kind::kFace     ? pipelines_.face()
                           : dr.kind == Kind::kTongue ? pipelines_.tongue()
                                                      : pipelines_.mesh(dr.pc.flags & RASTER_FLAG_ALPHA_CUTOUT);
      if (p != bound) {
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
        bound = p;
      }
      if (dr.kind != geometry || dr.face != geometry_face) {
        // Each face has its own buffers; meshes share the renderer's and the
        // tongue needs only the index buffer.
        VkDeviceSize off = 0;
        if (dr.kind == Kind::kMesh) {
          VkBuffer vb = vertex_buf_.handle();
          vkCmdBindVertexBuffers(cmd, 0, 1, &vb, &off);
          vkCmdBindIndexBuffer(cmd, index_buf_.handle(), 0, VK_INDEX_TYPE_UINT32);
        } else if (dr.kind == Kind::kFace) {
          const FaceBuffers& f = faces_[size_t(dr.face)].gpu;
          VkBuffer vb = f.attrs().handle();
          vkCmdBindVertexBuffers(cmd, 0, 1, &vb, &off);
          vkCmdBindIndexBuffer(cmd, f.indices().handle(), 0, VK_INDEX_TYPE_UINT32);
        } else {
          vkCmdBindIndexBuffer(cmd, index_buf_.handle(), 0, VK_INDEX_TYPE_UINT32);
        }
        geometry = dr.kind;
        geometry_face = dr.face;
      }
      VkDescriptorSet sets[2] = {dr.texture >= 0 ? textures_[size_t(dr.texture)].set : white_set_, VK_NULL_HANDLE};
      uint32_t nsets = 1;
      if (dr.kind == Kind::kFace) sets[1] = faces_[size_t(dr.face)].set, nsets = 2;
      if (dr.kind == Kind::kTongue) sets[1] = tongue_sets_[size_t(dr.tongue)], nsets = 2;
      vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, 0, nsets, sets, 0, nullptr);
      vkCmdPushConstants(cmd, layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                         sizeof(PushConstants), &dr.pc);
      vkCmdDrawIndexed(cmd, dr.index_count, 1, dr.first_index, dr.vertex_offset, 0);
    }
  }
  vkCmdEndRenderPass(cmd);
  cc_.write_timestamp(VK_PIPELINE_STAGE_ALL_GRAPHICS_BIT, 2);
  target_.record_read_back(cmd);
  cc_.write_timestamp(VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 1);
  cc_.submit_and_wait();
  vertices_.clear();
  indices_.clear();
  draws_.clear();
  tongue_draws_ = 0;
  for (Face& fc : faces_) fc.drawn = false;

  Frame f;
  target_.read(f);
  const std::vector<double> ms = cc_.timestamps_ms(3);
  f.gpu_ms = ms[1];
  f.pass_ms = ms[2];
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
  const size_t n = a.vertex_count();
  FaceBuffers face(ctx, a);
  // The shader's joints and weights attributes as storage buffers.
  vk::Buffer jb(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  vk::Buffer wb(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::Staging);
  vk::Buffer out(ctx, n * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  const uint8_t* attrs = static_cast<const uint8_t*>(face.attrs().mapped());
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* v = attrs + i * FaceBuffers::kAttrBytes;
    std::memcpy(static_cast<uint8_t*>(jb.mapped()) + i * 16, v + FaceBuffers::kAttrJoints, 16);
    std::memcpy(static_cast<uint8_t*>(wb.mapped()) + i * 16, v + FaceBuffers::kAttrWeights, 16);
  }
  const VkDescriptorType sb = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  vk::Kernel k(ctx, "face_eval.comp", {sb, sb, sb, sb, sb}, 0);
  std::vector<std::vector<glm::vec3>> result;
  for (int frame : frames) {
    face.write_frame(frame);
    vk::Recorder rec(ctx);
    rec.dispatch(k,
                 {vk::Binding::buffer_of(face.morph()), vk::Binding::buffer_of(face.frame()),
                  vk::Binding::buffer_of(jb), vk::Binding::buffer_of(wb), vk::Binding::buffer_of(out)},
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
