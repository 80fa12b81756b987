// The quasi-3D teeth model (model/teeth_model.h): layer ratios, semi-axes,
// the shared centre, the texture mapping, the mesh layout, refusals, and the
// glb writer (Khronos validator, tinygltf round trip).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <tiny_gltf.h>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "model/teeth_model.h"
#include "teeth/teeth.h"
#include "test_support.h"

namespace fs = std::filesystem;
using im::model::TeethModel;
using im::model::TeethRowModel;
using im::model::kTeethLayers;

namespace {

// A row cut from an imaginary 517 x 389 photo: rectangle [x0, x1) x [y0, y1),
// teeth as alpha-255 blobs with a few transparent margin columns.
im::teeth::TeethRow make_row(int x0, int y0, int x1, int y1, glm::vec2 tip, int margin_l, int margin_r, uint32_t seed) {
  im::teeth::TeethRow r;
  r.found = true;
  r.x0 = x0, r.y0 = y0, r.x1 = x1, r.y1 = y1;
  r.tip = tip;
  r.texture = im::Rgba8Image(x1 - x0, y1 - y0);
  uint32_t s = seed * 2654435761u + 1;
  for (int y = 0; y < r.texture.height; ++y)
    for (int x = 0; x < r.texture.width; ++x) {
      uint8_t* p = r.texture.at(x, y);
      s = s * 1664525u + 1013904223u;
      p[0] = uint8_t(200 + (s >> 28));
      p[1] = uint8_t(190 + ((s >> 20) & 15));
      p[2] = uint8_t(170 + ((s >> 12) & 15));
      const bool tooth = x >= margin_l && x < r.texture.width - margin_r && ((x + y) % 11 != 0);
      p[3] = tooth ? 255 : 0;
      if (tooth) ++r.tooth_pixels;
    }
  return r;
}

im::teeth::TeethExtraction make_extraction(bool lower = true) {
  im::teeth::TeethExtraction ex;
  ex.width = 517, ex.height = 389;
  ex.eye_right = {197.25f, 121.5f};
  ex.eye_left = {320.95f, 119.0f};
  ex.eye_distance_px = glm::length(ex.eye_left - ex.eye_right);
  ex.centre_x = 259.3f;
  // Upper: the tip off-centre in its rectangle (left side wider).
  ex.upper = make_row(197, 180, 331, 211, {266.3f, 210.5f}, 3, 5, 11);
  if (lower) ex.lower = make_row(209, 212, 322, 237, {265.8f, 212.6f}, 2, 1, 12);
  ex.split_y = 211.6f;
  return ex;
}

// The tooth extent's half-width around the tip (eye units), computed here
// independently of the builder.
double expected_half_width(const im::teeth::TeethRow& r, float eye) {
  int lo = r.texture.width, hi = -1;
  for (int y = 0; y < r.texture.height; ++y)
    for (int x = 0; x < r.texture.width; ++x)
      if (r.texture.at(x, y)[3] > 127) lo = std::min(lo, x), hi = std::max(hi, x);
  return std::max(double(r.tip.x) - (r.x0 + lo), (r.x0 + hi + 1) - double(r.tip.x)) / eye;
}

}  // namespace

TEST(TeethModel, LayerRatiosExactEndsAndLinear) {
  EXPECT_EQ(im::model::layer_ratio_minor(0), 0.556f);
  EXPECT_EQ(im::model::layer_ratio_major(0), 1.0f);
  EXPECT_EQ(im::model::layer_ratio_minor(9), 0.444f);
  EXPECT_EQ(im::model::layer_ratio_major(9), 0.981f);
  const double dmin = (0.444 - 0.556) / 9, dmaj = (0.981 - 1.0) / 9;
  for (int k = 0; k < kTeethLayers; ++k) {
    EXPECT_NEAR(im::model::layer_ratio_minor(k), 0.556 + dmin * k, 1e-7) << k;
    EXPECT_NEAR(im::model::layer_ratio_major(k), 1.0 + dmaj * k, 1e-7) << k;
    if (k > 0) {
      EXPECT_NEAR(im::model::layer_ratio_minor(k) - im::model::layer_ratio_minor(k - 1), dmin, 1e-6) << k;
      EXPECT_NEAR(im::model::layer_ratio_major(k) - im::model::layer_ratio_major(k - 1), dmaj, 1e-6) << k;
    }
  }
}

TEST(TeethModel, SemiAxesFromTheFormulaAndSharedCentre) {
  const auto ex = make_extraction();
  const TeethModel m = im::model::build_teeth_model(ex);
  EXPECT_FLOAT_EQ(m.photo_eye_distance_px, ex.eye_distance_px);
  for (const TeethRowModel* row : {&m.upper, &m.lower}) {
    const auto& src = row == &m.upper ? ex.upper : ex.lower;
    ASSERT_TRUE(row->present);
    EXPECT_NEAR(row->A, expected_half_width(src, ex.eye_distance_px), 1e-6);
    // Texture rectangle in row space.
    EXPECT_NEAR(row->X0, (src.x0 - src.tip.x) / ex.eye_distance_px, 1e-6);
    EXPECT_NEAR(row->X1, (src.x1 - src.tip.x) / ex.eye_distance_px, 1e-6);
    EXPECT_NEAR(row->Y1, (src.tip.y - src.y0) / ex.eye_distance_px, 1e-6);
    EXPECT_NEAR(row->Y0, (src.tip.y - src.y1) / ex.eye_distance_px, 1e-6);
    EXPECT_GT(row->Y1, row->Y0);
    for (int k = 0; k < kTeethLayers; ++k) {
      const double t = k / 9.0, rmin = 0.556 + (0.444 - 0.556) * t, rmaj = 1 + (0.981 - 1) * t;
      EXPECT_NEAR(row->a[k], row->A * rmin / 0.556, 1e-6 * row->A) << k;
      EXPECT_NEAR(row->b[k], row->A / 0.556 * rmaj, 1e-6 * row->A) << k;
      // The major axis is along Z, and layers thin inward.
      EXPECT_GT(row->b[k], row->a[k]);
      if (k) {
        EXPECT_LT(row->a[k], row->a[k - 1]);
      }
    }
    EXPECT_FLOAT_EQ(row->a[0], row->A);
    EXPECT_FLOAT_EQ(row->centre_z, -row->b[0]);
    // Layer 1 passes through the tip (x = 0, z = 0): centre_z + b_0 = 0.
    EXPECT_EQ(row->centre_z + row->b[0], 0.0f);
    // Front thinning 1.9 %, sides 20 %.
    EXPECT_NEAR(row->b[9] / row->b[0], 0.981, 1e-6);
    EXPECT_NEAR(row->a[9] / row->a[0], 0.444 / 0.556, 1e-6);
    // Every vertex of layer k lies on its ellipse about the shared centre.
    const uint32_t per_layer = uint32_t(row->mesh.positions.size() / kTeethLayers);
    float front0 = -1e9f;
    for (size_t v = 0; v < row->mesh.positions.size(); ++v) {
      const int k = int(v / per_layer);
      const glm::vec3 p = row->mesh.positions[v];
      const double ex_ = p.x / row->a[k], ez = (p.z - row->centre_z) / row->b[k];
      EXPECT_NEAR(ex_ * ex_ + ez * ez, 1.0, 1e-5) << "vertex " << v << " layer " << k;
      EXPECT_TRUE(p.y == row->Y0 || p.y == row->Y1);
      if (k == 0) front0 = std::max(front0, p.z);
    }
    // The frontmost layer-1 vertex is at the tip's depth up to the chord sagitta.
    const double dth = (row->theta1 - row->theta0) / 96.0;
    EXPECT_LE(front0, 1e-6f);
    EXPECT_GE(front0, -row->b[0] * (1 - std::cos(dth)) - 1e-6);
  }
}

TEST(TeethModel, TextureMappingFrontalProjection) {
  const auto ex = make_extraction();
  im::model::TeethModelOptions opt;
  opt.arch_segments = 37;  // awkward
  const TeethModel m = im::model::build_teeth_model(ex, opt);
  for (const TeethRowModel* row : {&m.upper, &m.lower}) {
    const auto& src = row == &m.upper ? ex.upper : ex.lower;
    const size_t per_layer = 2 * (37 + 1);
    ASSERT_EQ(row->mesh.positions.size(), per_layer * kTeethLayers);
    ASSERT_EQ(row->mesh.uvs.size(), row->mesh.positions.size());
    float umin = 2, umax = -1;
    for (size_t v = 0; v < row->mesh.uvs.size(); ++v) {
      const glm::vec2 uv = row->mesh.uvs[v];
      const glm::vec3 p = row->mesh.positions[v];
      EXPECT_GE(uv.x, 0.0f);
      EXPECT_LE(uv.x, 1.0f);
      EXPECT_GE(uv.y, 0.0f);
      EXPECT_LE(uv.y, 1.0f);
      umin = std::min(umin, uv.x), umax = std::max(umax, uv.x);
      // v linear in height: top of the rectangle v = 0.
      EXPECT_NEAR(uv.y, (row->Y1 - p.y) / (row->Y1 - row->Y0), 1e-6);
      // Same u on every layer for the same arch column.
      const size_t same0 = v % per_layer;
      EXPECT_NEAR(uv.x, row->mesh.uvs[same0].x, 1e-6);
      if (v < per_layer) {
        // Layer 1 seen from the front: u linear in x; the photo pixel of the
        // vertex (x * eye + tip) is the texel column u * width + x0.
        EXPECT_NEAR(uv.x, (p.x - row->X0) / (row->X1 - row->X0), 2e-6);
        const double photo_x = p.x * ex.eye_distance_px + src.tip.x;
        EXPECT_NEAR(uv.x * row->texture.width + src.x0, photo_x, 1e-3);
      }
    }
    // The tooth extent is covered: the widest side reaches its rectangle edge.
    const double half = expected_half_width(src, ex.eye_distance_px);
    const double ulo = std::max(0.0, (-half - row->X0) / (row->X1 - row->X0));
    const double uhi = std::min(1.0, (half - row->X0) / (row->X1 - row->X0));
    EXPECT_NEAR(umin, ulo, 1e-5);
    EXPECT_NEAR(umax, uhi, 1e-5);
    // Texture is the row's.
    EXPECT_EQ(row->texture.width, src.texture.width);
    EXPECT_TRUE(row->texture.px == src.texture.px);
  }
}

TEST(TeethModel, LayerFirstIndexConsistent) {
  const auto ex = make_extraction();
  im::model::TeethModelOptions opt;
  opt.arch_segments = 53;
  const TeethModel m = im::model::build_teeth_model(ex, opt);
  for (const TeethRowModel* row : {&m.upper, &m.lower}) {
    ASSERT_EQ(row->layer_first_index.size(), size_t(kTeethLayers + 1));
    EXPECT_EQ(row->layer_first_index.front(), 0u);
    EXPECT_EQ(row->layer_first_index.back(), row->mesh.indices.size());
    const uint32_t per_layer = uint32_t(row->mesh.positions.size() / kTeethLayers);
    for (int k = 0; k < kTeethLayers; ++k) {
      const uint32_t i0 = row->layer_first_index[k], i1 = row->layer_first_index[k + 1];
      EXPECT_EQ(i1 - i0, 53u * 6u) << k;
      for (uint32_t i = i0; i < i1; ++i) {
        const uint32_t v = row->mesh.indices[i];
        ASSERT_LT(v, row->mesh.positions.size());
        EXPECT_EQ(v / per_layer, uint32_t(k)) << "index " << i << " of layer " << k;
      }
      // Triangles face the viewer (+Z): counter-clockwise in x-y.
      for (uint32_t i = i0; i < i1; i += 3) {
        const glm::vec3 a = row->mesh.positions[row->mesh.indices[i]], b = row->mesh.positions[row->mesh.indices[i + 1]],
                        c = row->mesh.positions[row->mesh.indices[i + 2]];
        EXPECT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0.0f);
      }
    }
  }
}

TEST(TeethModel, MissingRows) {
  auto ex = make_extraction();
  ex.upper.found = false;
  EXPECT_THROW(im::model::build_teeth_model(ex), im::InputError);
  const TeethModel m = im::model::build_teeth_model(make_extraction(false));
  EXPECT_TRUE(m.upper.present);
  EXPECT_FALSE(m.lower.present);
  EXPECT_TRUE(m.lower.mesh.positions.empty());
  EXPECT_TRUE(m.lower.mesh.indices.empty());
  auto bad = make_extraction();
  bad.eye_distance_px = 0;
  EXPECT_THROW(im::model::build_teeth_model(bad), im::InputError);
}

namespace {
bool decode_for_test(tinygltf::Image* image, const int, std::string* err, std::string*, int, int,
                     const unsigned char* bytes, int size, void*) {
  try {
    im::Rgba8Image img = im::decode_image(bytes, size_t(size), "png");
    image->width = img.width;
    image->height = img.height;
    image->component = 4;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image = std::move(img.px);
    return true;
  } catch (const std::exception& e) {
    if (err) *err = e.what();
    return false;
  }
}
}  // namespace

TEST(TeethModel, GlbPassesValidatorAndRoundTrips) {
  im::test::TempDir dir("teeth-glb");
  const auto ex = make_extraction();
  im::model::TeethModelOptions opt;
  opt.arch_segments = 29;
  const TeethModel m = im::model::build_teeth_model(ex, opt);
  const fs::path glb = dir.path() / "teeth.glb";
  const float scale = 0.0625f;
  im::model::write_teeth_gltf(m, glb, scale);
  ASSERT_TRUE(fs::exists(glb));
  // Atomic write: nothing else is left in the directory.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);

  // The Khronos validator.
  std::string out;
  EXPECT_TRUE(im::test::khronos_validate(glb, out, " 0 errors, 0 warnings"));
  std::printf("%s", out.c_str());

  // tinygltf round trip.
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&decode_for_test, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, glb.string())) << err;
  ASSERT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(model.meshes[0].name, "upper_teeth");
  EXPECT_EQ(model.meshes[1].name, "lower_teeth");
  ASSERT_EQ(model.nodes.size(), 2u);
  const TeethRowModel* rows[2] = {&m.upper, &m.lower};
  for (int r = 0; r < 2; ++r) {
    const auto& mesh = model.meshes[size_t(r)];
    ASSERT_EQ(mesh.primitives.size(), size_t(kTeethLayers));
    size_t verts = 0, idx = 0;
    for (int k = 0; k < kTeethLayers; ++k) {
      const auto& prim = mesh.primitives[size_t(k)];
      const auto& pa = model.accessors[size_t(prim.attributes.at("POSITION"))];
      const auto& ta = model.accessors[size_t(prim.attributes.at("TEXCOORD_0"))];
      EXPECT_EQ(pa.count, ta.count);
      verts += pa.count;
      idx += model.accessors[size_t(prim.indices)].count;
      // Positions are the model's, scaled.
      const auto& bv = model.bufferViews[size_t(pa.bufferView)];
      const float* p = reinterpret_cast<const float*>(model.buffers[0].data.data() + bv.byteOffset + pa.byteOffset);
      const glm::vec3 want = rows[r]->mesh.positions[size_t(k) * pa.count] * scale;
      EXPECT_FLOAT_EQ(p[0], want.x);
      EXPECT_FLOAT_EQ(p[1], want.y);
      EXPECT_FLOAT_EQ(p[2], want.z);
      const auto& mat = model.materials[size_t(prim.material)];
      EXPECT_EQ(mat.alphaMode, "MASK");
      EXPECT_TRUE(mat.doubleSided);
      const int tex = mat.pbrMetallicRoughness.baseColorTexture.index;
      ASSERT_GE(tex, 0);
      const auto& img = model.images[size_t(model.textures[size_t(tex)].source)];
      EXPECT_EQ(img.width, rows[r]->texture.width);
      EXPECT_EQ(img.height, rows[r]->texture.height);
      EXPECT_TRUE(img.image == rows[r]->texture.px) << "embedded PNG differs";
    }
    EXPECT_EQ(verts, rows[r]->mesh.positions.size());
    EXPECT_EQ(idx, rows[r]->mesh.indices.size());
  }
  // The lower node sits at the lower tip relative to the upper (eye units, y up).
  const auto& ln = model.nodes[1];
  ASSERT_EQ(ln.translation.size(), 3u);
  EXPECT_NEAR(ln.translation[0], (ex.lower.tip.x - ex.upper.tip.x) / ex.eye_distance_px * scale, 1e-6);
  EXPECT_NEAR(ln.translation[1], -(ex.lower.tip.y - ex.upper.tip.y) / ex.eye_distance_px * scale, 1e-6);

  // Only the upper row: one mesh, still valid.
  const TeethModel up = im::model::build_teeth_model(make_extraction(false), opt);
  const fs::path glb2 = dir.path() / "upper.glb";
  im::model::write_teeth_gltf(up, glb2);
  EXPECT_TRUE(im::test::khronos_validate(glb2, out, " 0 errors"));
  tinygltf::Model m2;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m2, &err, &warn, glb2.string())) << err;
  EXPECT_EQ(m2.meshes.size(), 1u);
}
