// The raster pass foundation (issue 5 items 4 and 6): vk::Image round trips
// and the offscreen Renderer (known-answer textured quad, depth test, object
// ids, clear colour, odd and large target sizes), validation layer on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "formats/animation.h"
#include "formats/glb_builder.h"
#include "raster/raster.h"
#include "test_support.h"
#include "vk/check.h"
#include "vk/context.h"
#include "vk/image.h"

namespace im {
namespace {

Rgba8Image random_image(int w, int h, uint64_t seed) {
  Rgba8Image img(w, h);
  img.px = test::random_rgba(size_t(w) * h, seed);
  return img;
}

// Largest per-channel difference between two same-size images.
int max_diff(const Rgba8Image& a, const Rgba8Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  int m = 0;
  for (size_t i = 0; i < std::min(a.px.size(), b.px.size()); ++i) m = std::max(m, std::abs(int(a.px[i]) - int(b.px[i])));
  return m;
}

class VkImageTest : public test::VkTest {};

TEST_F(VkImageTest, Rgba8UploadDownloadRoundTrip) {
  auto& c = test::ctx();
  const Rgba8Image img = random_image(173, 97, 11);
  vk::Image im(c, 173, 97, VK_FORMAT_R8G8B8A8_UNORM, VK_IMAGE_USAGE_SAMPLED_BIT);
  EXPECT_EQ(im.host_bytes(), img.px.size());
  im.upload(c, img.px.data(), img.px.size());
  EXPECT_EQ(im.layout(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  const auto back = im.download(c);
  EXPECT_EQ(im.layout(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  EXPECT_EQ(back, img.px);
}

TEST_F(VkImageTest, R32UintRoundTripAndMove) {
  auto& c = test::ctx();
  std::vector<uint32_t> v(37 * 23);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint32_t(i * 2654435761u);
  vk::Image a(c, 37, 23, VK_FORMAT_R32_UINT, VK_IMAGE_USAGE_SAMPLED_BIT);
  a.upload(c, v.data(), v.size() * 4, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  vk::Image b = std::move(a);
  EXPECT_FALSE(a);
  ASSERT_TRUE(b);
  const auto back = b.download(c);
  ASSERT_EQ(back.size(), v.size() * 4);
  EXPECT_EQ(std::memcmp(back.data(), v.data(), back.size()), 0);
}

TEST_F(VkImageTest, WrongUploadSizeAndSamplerCreation) {
  auto& c = test::ctx();
  vk::Image im(c, 4, 4, VK_FORMAT_R8G8B8A8_UNORM, VK_IMAGE_USAGE_SAMPLED_BIT);
  std::vector<uint8_t> small(10);
  EXPECT_THROW(im.upload(c, small.data(), small.size()), vk::VulkanError);
  vk::Sampler s(c);
  EXPECT_NE(s.handle(), VK_NULL_HANDLE);
  vk::Sampler t = std::move(s);
  EXPECT_EQ(s.handle(), VK_NULL_HANDLE);
  EXPECT_NE(t.handle(), VK_NULL_HANDLE);
}

class RasterTest : public test::VkTest {};

// Issue 5 item 6: an unlit textured quad covering the target equals its
// texture within 1 level (texture size = target size: texel centres).
void known_answer(int w, int h, uint64_t seed) {
  raster::Renderer r(test::ctx(), w, h);
  const Rgba8Image tex = random_image(w, h, seed);
  const int t = r.add_texture(tex);
  r.draw(raster::make_quad(-1, -1, 1, 1, 0.5f), glm::mat4(1.0f), 7, t, true);
  const raster::Frame f = r.render({0, 0, 0, 0});
  ASSERT_EQ(f.colour.width, w);
  ASSERT_EQ(f.colour.height, h);
  // The CPU reference is the texture itself at this size.
  EXPECT_EQ(max_diff(raster::fullscreen_quad_reference(tex, w, h), tex), 0);
  EXPECT_LE(max_diff(f.colour, tex), 1) << w << "x" << h;
  EXPECT_EQ(std::count(f.ids.begin(), f.ids.end(), 7u), ptrdiff_t(w) * h);
  for (float z : f.depth) ASSERT_NEAR(z, 0.5f, 1e-6f);
  EXPECT_GT(f.gpu_ms, 0.0);
}

TEST_F(RasterTest, UnlitTexturedQuadEqualsItsTexture) { known_answer(173, 97, 5); }

TEST_F(RasterTest, UnlitTexturedQuadEqualsItsTextureAt1280x720) { known_answer(1280, 720, 6); }

TEST_F(RasterTest, ClearColourWhereNothingIsDrawn) {
  raster::Renderer r(test::ctx(), 37, 23);
  const raster::Frame f = r.render({1.0f, 0.0f, 64.0f / 255.0f, 1.0f});
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) {
      const uint8_t* p = f.colour.at(x, y);
      ASSERT_EQ(p[0], 255);
      ASSERT_EQ(p[1], 0);
      ASSERT_EQ(p[2], 64);
      ASSERT_EQ(p[3], 255);
    }
  for (uint32_t id : f.ids) ASSERT_EQ(id, 0u);
  for (float z : f.depth) ASSERT_EQ(z, 1.0f);
}

// Pixel (px, py) boundaries in NDC for a w x h target.
float ndc_x(int px, int w) { return 2.0f * float(px) / float(w) - 1.0f; }
float ndc_y(int py, int h) { return 2.0f * float(py) / float(h) - 1.0f; }

// A solid (untextured, unlit) quad over pixels [x0,x1) x [y0,y1): colour and
// id inside, clear outside; then a second frame from the same renderer.
void pixel_rect(int w, int h, int x0, int y0, int x1, int y1) {
  raster::Renderer r(test::ctx(), w, h);
  for (int frame = 0; frame < 2; ++frame) {
    raster::DrawStyle s;
    s.colour = {0.0f, 1.0f, 0.0f, 1.0f};
    const uint32_t id = 42 + uint32_t(frame);
    r.draw(raster::make_quad(ndc_x(x0, w), ndc_y(y0, h), ndc_x(x1, w), ndc_y(y1, h), 0.25f), glm::mat4(1.0f), id, -1,
           s);
    const raster::Frame f = r.render({0.0f, 0.0f, 1.0f, 1.0f});
    size_t bad = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool in = x >= x0 && x < x1 && y >= y0 && y < y1;
        const uint8_t* p = f.colour.at(x, y);
        const uint32_t want_id = in ? id : 0u;
        const uint8_t want[4] = {0, uint8_t(in ? 255 : 0), uint8_t(in ? 0 : 255), 255};
        const float want_z = in ? 0.25f : 1.0f;
        const size_t i = size_t(y) * w + x;
        if (std::memcmp(p, want, 4) != 0 || f.ids[i] != want_id || std::abs(f.depth[i] - want_z) > 1e-6f) ++bad;
      }
    EXPECT_EQ(bad, 0u) << w << "x" << h << " frame " << frame;
  }
}

TEST_F(RasterTest, IdsAndColourInsideAQuadClearOutside37x23) { pixel_rect(37, 23, 5, 3, 30, 17); }

TEST_F(RasterTest, IdsAndColourInsideAQuadClearOutside1280x720) { pixel_rect(1280, 720, 101, 57, 1003, 611); }

TEST_F(RasterTest, DepthTestKeepsTheNearerQuadInEitherOrder) {
  const int w = 64, h = 48;
  raster::Renderer r(test::ctx(), w, h);
  raster::DrawStyle red, green;
  red.colour = {1, 0, 0, 1};
  green.colour = {0, 1, 0, 1};
  // Near (z 0.2, red, id 1) over the left 3/4; far (z 0.6, green, id 2) over the right 3/4.
  const raster::Mesh near_q = raster::make_quad(-1, -1, 0.5f, 1, 0.2f), far_q = raster::make_quad(-0.5f, -1, 1, 1, 0.6f);
  for (int order = 0; order < 2; ++order) {
    if (order == 0) {
      r.draw(near_q, glm::mat4(1.0f), 1, -1, red);
      r.draw(far_q, glm::mat4(1.0f), 2, -1, green);
    } else {
      r.draw(far_q, glm::mat4(1.0f), 2, -1, green);
      r.draw(near_q, glm::mat4(1.0f), 1, -1, red);
    }
    const raster::Frame f = r.render({0, 0, 0, 1});
    size_t bad = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        // NDC -0.5 and 0.5 are pixel boundaries 16 and 48.
        const bool is_near = x < 48;
        const uint8_t* p = f.colour.at(x, y);
        const size_t i = size_t(y) * w + x;
        if (is_near ? (p[0] != 255 || p[1] != 0 || f.ids[i] != 1u || std::abs(f.depth[i] - 0.2f) > 1e-6f)
                    : (p[0] != 0 || p[1] != 255 || f.ids[i] != 2u || std::abs(f.depth[i] - 0.6f) > 1e-6f))
          ++bad;
      }
    EXPECT_EQ(bad, 0u) << "order " << order;
  }
}

TEST_F(RasterTest, MatrixAndCullingAndBadInput) {
  // A model-space unit quad placed by a matrix into the left half; with
  // back-face culling on, the same quad wound the other way disappears.
  const int w = 40, h = 20;
  glm::mat4 m(1.0f);
  m[0][0] = 0.5f;   // x scale
  m[3][0] = -0.5f;  // x offset: [-1, 0]
  raster::Mesh q = raster::make_quad(-1, -1, 1, 1, 0.5f);
  {
    raster::Renderer r(test::ctx(), w, h);
    r.draw(q, m, 9, -1, true);
    const raster::Frame f = r.render({0, 0, 0, 1});
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) ASSERT_EQ(f.ids[size_t(y) * w + x], x < 20 ? 9u : 0u) << x << "," << y;
    raster::Mesh bad = q;
    bad.indices.push_back(99);
    bad.indices.push_back(0);
    bad.indices.push_back(1);
    EXPECT_THROW(r.draw(bad, m, 1, -1, true), vk::VulkanError);
    EXPECT_THROW(r.draw(q, m, 1, 5, true), vk::VulkanError);
  }
  raster::RendererOptions opt;
  opt.cull = VK_CULL_MODE_BACK_BIT;
  raster::Renderer r(test::ctx(), w, h, opt);
  // make_quad's winding in framebuffer space (y down) is clockwise on
  // screen; Vulkan's "counter-clockwise" front face is judged in
  // framebuffer coordinates, so find out which winding survives.
  raster::Mesh flipped = q;
  for (size_t i = 0; i < flipped.indices.size(); i += 3) std::swap(flipped.indices[i + 1], flipped.indices[i + 2]);
  r.draw(q, glm::mat4(1.0f), 1, -1, true);
  const raster::Frame a = r.render({0, 0, 0, 1});
  r.draw(flipped, glm::mat4(1.0f), 1, -1, true);
  const raster::Frame b = r.render({0, 0, 0, 1});
  const auto na = std::count(a.ids.begin(), a.ids.end(), 1u), nb = std::count(b.ids.begin(), b.ids.end(), 1u);
  EXPECT_EQ(na + nb, ptrdiff_t(w) * h) << "exactly one winding is culled";
  EXPECT_TRUE(na == 0 || nb == 0);
}

TEST_F(RasterTest, LitShadingDarkensAnObliqueQuad) {
  // A quad facing the headlight is at full brightness; a quad tilted about
  // y is darker: ambient + (1 - ambient) |n . l| with l = +z here.
  const int w = 32, h = 32;
  raster::Renderer r(test::ctx(), w, h);
  raster::DrawStyle lit;
  lit.unlit = false;
  lit.ambient = 0.2f;
  r.draw(raster::make_quad(-0.5f, -0.5f, 0.5f, 0.5f, 0.5f), glm::mat4(1.0f), 1, -1, lit);
  const raster::Frame f = r.render({0, 0, 0, 1});
  EXPECT_NEAR(f.colour.at(16, 16)[0], 255, 1);
  const float c = 0.5f, s = 0.8660254f;
  raster::Mesh tilted;
  tilted.positions = {{-0.5f * c, -0.5f, 0.5f - 0.5f * s * 0.5f}, {0.5f * c, -0.5f, 0.5f + 0.5f * s * 0.5f},
                      {0.5f * c, 0.5f, 0.5f + 0.5f * s * 0.5f}, {-0.5f * c, 0.5f, 0.5f - 0.5f * s * 0.5f}};
  // The expected shade comes from the actual geometry's normal.
  tilted.indices = {0, 1, 2, 0, 2, 3};
  r.draw(tilted, glm::mat4(1.0f), 1, -1, lit);
  const raster::Frame g = r.render({0, 0, 0, 1});
  const glm::vec3 n = glm::normalize(glm::cross(tilted.positions[1] - tilted.positions[0],
                                                tilted.positions[3] - tilted.positions[0]));
  const float want = 255.0f * (0.2f + 0.8f * std::abs(n.z));
  EXPECT_NEAR(float(g.colour.at(16, 16)[0]), want, 2.0f);
  EXPECT_EQ(g.ids[16 * w + 16], 1u);
}

// --- bad input data is an InputError (exit 1), not a VulkanError (exit 3) ---

// A face of 3x3 vertices (8 triangles) with `targets` morph targets (all
// zero), landmarks in the mesh's extras and a one-key translation channel
// (the loader wants an animation), written as DIR/face.glb.
Animation face_with_targets(const std::filesystem::path& dir, int targets) {
  using nlohmann::json;
  GlbBuilder g;
  std::vector<glm::vec3> pos, zero(9, glm::vec3(0));
  std::vector<uint32_t> tris;
  for (uint32_t r = 0; r < 3; ++r)
    for (uint32_t c = 0; c < 3; ++c) {
      pos.push_back({0.01f * float(c), 0.01f * float(r), 0.0f});
      const uint32_t a = r * 3 + c;
      if (r < 2 && c < 2) tris.insert(tris.end(), {a, a + 1, a + 3, a + 1, a + 4, a + 3});
    }
  const int p = g.vec3s(pos, 34962, true), d = g.vec3s(zero, 34962, true), ix = g.indices(tris);
  const int times = g.floats({0.0f}, 1, "SCALAR", 0, true), moves = g.vec3s({glm::vec3(0)}, 0, false);
  json prim = {{"attributes", {{"POSITION", p}}}, {"indices", ix}, {"mode", 4}};
  for (int t = 0; t < targets; ++t) prim["targets"].push_back({{"POSITION", d}});
  const json lm = {{"format", "innermouth-landmarks"}, {"version", 1}, {"mesh", 0}, {"ans", 0}, {"chin", 1},
                   {"eye_left", 2}, {"eye_right", 3}, {"inner_lip", {0, 1, 2, 5, 8, 7, 6, 3}}};
  const json sampler = {{"input", times}, {"output", moves}};
  const json channel = {{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}};
  json doc = {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", {{{"nodes", {0}}}}}, {"nodes", {{{"mesh", 0}}}}};
  doc["meshes"] = json::array({{{"primitives", json::array({prim})}, {"extras", {{"innermouth_landmarks", lm}}}}});
  doc["animations"] = json::array({{{"samplers", json::array({sampler})}, {"channels", json::array({channel})}}});
  const std::vector<uint8_t> glb = g.finish(doc);
  const std::filesystem::path file = dir / "face.glb";
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(glb.data()), std::streamsize(glb.size()));
  return load_animation(file, {});
}

TEST_F(RasterTest, TooManyMorphTargetsIsAnInputError) {
  test::TempDir tmp("raster-targets");
  const Animation ok = face_with_targets(tmp.path(), FACE_MAX_MORPH_TARGETS);
  raster::Renderer r(test::ctx(), 16, 16);
  EXPECT_NO_THROW(r.add_face(ok));
  const Animation over = face_with_targets(tmp.path(), FACE_MAX_MORPH_TARGETS + 1);
  ASSERT_EQ(over.morph_targets().size(), size_t(FACE_MAX_MORPH_TARGETS + 1));
  test::expect_input_error([&] { r.add_face(over); }, {"face.glb", "17 morph targets", "at most 16"}, "add_face");
  test::expect_input_error([&] { raster::evaluate_face_gpu(test::ctx(), over, {0}); }, {"face.glb", "17 morph targets"},
                           "evaluate_face_gpu");
}

TEST_F(RasterTest, DrawingAFaceWithAnotherAnimationIsAnInputError) {
  test::TempDir tmp("raster-other");
  const Animation a = face_with_targets(tmp.path(), 2);
  const Animation copy = a;  // the same data, another object
  raster::Renderer r(test::ctx(), 16, 16);
  const int face = r.add_face(a);
  test::expect_input_error([&] { r.draw_face(face, copy, 0, glm::mat4(1.0f), 1, {}); },
                           {"draw_face(0)", "face.glb", "add_face"}, "draw_face");
  EXPECT_NO_THROW(r.draw_face(face, a, 0, glm::mat4(1.0f), 1, {}));
  r.render({0, 0, 0, 1});
}

TEST_F(RasterTest, MoreTongueDrawsThanTheLimitIsAnInputError) {
  raster::Renderer r(test::ctx(), 16, 16);
  const int t = r.add_texture(random_image(4, 3, 7));
  raster::TongueParams p{};
  p.width = 4;
  p.height = 3;
  p.a_t = p.b_t = p.sigma = 1.0f;
  for (int k = 0; k < raster::Renderer::kMaxTongueDraws; ++k) r.draw_tongue(p, t, glm::mat4(1.0f), 4, {});
  test::expect_input_error([&] { r.draw_tongue(p, t, glm::mat4(1.0f), 4, {}); }, {"more than 8 tongue draws"},
                           "draw_tongue");
  r.render({0, 0, 0, 1});
  EXPECT_NO_THROW(r.draw_tongue(p, t, glm::mat4(1.0f), 4, {})) << "render() starts a new count";
  r.render({0, 0, 0, 1});
}

}  // namespace
}  // namespace im
