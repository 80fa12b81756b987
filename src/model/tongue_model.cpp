// The tongue model (see tongue_model.h).
#include "model/tongue_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.h"
#include "tonguedb/tongue_db.h"  // tongue_image_stats: the tongue pixels and their luma

namespace im::model {

TongueShape tongue_shape(const TeethModel& teeth) {
  // The lower row's layer 10; the upper row's when the photo shows no lower
  // teeth (both rows' arches have the same shape rule).
  const TeethRowModel& r = teeth.lower.present ? teeth.lower : teeth.upper;
  if (!r.present) throw InputError(where("teeth", "upper", "the teeth model has no row"));
  const int L = kTeethLayers - 1;
  TongueShape s;
  s.a_t = r.a[L] * kTongueScale;
  s.b_t = r.b[L] * kTongueScale;
  s.z_posterior = r.centre_z;
  s.z_anterior = r.centre_z + r.b[L] - kTipLineMargin;
  s.y_floor = -kTongueFloorDrop * s.a_t;
  return s;
}

TongueParams pose_tongue(const TongueShape& shape, const uint8_t* rgba, int width, int height, double darkest,
                         double brightest, bool curl, glm::vec3 alveolar) {
  if (width < 1 || height < 1) throw std::invalid_argument("pose_tongue: empty image");
  TongueParams p{};
  p.a_t = shape.a_t;
  p.b_t = shape.b_t;
  p.sigma = kTongueSigma;
  p.k_disp = kTongueDisplacement;
  p.k_curl = kTongueCurl;
  p.width = width;
  p.height = height;
  p.px_scale = 2.0f * shape.a_t / float(width);
  p.y_floor = shape.y_floor;
  const TongueImageStats st = tongue_image_stats(rgba, width, height);
  p.mean_luma = float(st.mean_luma);
  double t = 0;
  if (brightest > darkest) t = std::clamp((st.mean_luma - darkest) / (brightest - darkest), 0.0, 1.0);
  else if (st.mean_luma >= brightest) t = 1;
  p.z_tip = float(double(shape.z_posterior) + t * (double(shape.z_anterior) - double(shape.z_posterior)));
  // The tip at the brightest pixel's texel centre (the image centre when there
  // is no tongue pixel), with the grid's own float operations.
  const int bx = st.pixels > 0 ? st.bx : width / 2, by = st.pixels > 0 ? st.by : height / 2;
  p.x_tip = (float(bx) + 0.5f - float(width) * 0.5f) * p.px_scale;
  p.mu = p.y_floor + (float(height - by) - 0.5f) * p.px_scale;
  p.curl = curl ? 1 : 0;
  if (curl) {
    p.mu = alveolar.y;
    p.z_tip = alveolar.z;
  }
  return p;
}

glm::vec3 tongue_point(const TongueParams& p, int i, int j, float luma) {
  const float s = p.px_scale;
  const float x = (float(i) + 0.5f - float(p.width) * 0.5f) * s;
  const float y = p.y_floor + (float(p.height - j) - 0.5f) * s;
  const float dx = (x - p.x_tip) / p.a_t;
  const float e = std::sqrt(std::max(0.0f, 1.0f - dx * dx));
  const float dy = y - p.mu;
  const float g = std::exp(-(dy * dy) / (2.0f * p.sigma * p.sigma));
  float z = (p.z_tip - p.b_t) + p.b_t * e * g + p.k_disp * (luma - p.mean_luma) / 255.0f;
  if (p.curl != 0) {
    const float c = std::max(0.0f, dy);
    z -= p.k_curl * (c * c) / p.sigma;
  }
  return {x, y, z};
}

float tongue_luma(const uint8_t* rgb) {
  return 0.299f * float(rgb[0]) + 0.587f * float(rgb[1]) + 0.114f * float(rgb[2]);
}

std::vector<glm::vec3> tongue_positions(const TongueParams& p, const uint8_t* rgba) {
  std::vector<glm::vec3> out(size_t(std::max(0, p.width)) * size_t(std::max(0, p.height)));
  for (int j = 0; j < p.height; ++j)
    for (int i = 0; i < p.width; ++i) {
      const size_t k = size_t(j) * p.width + i;
      out[k] = tongue_point(p, i, j, tongue_luma(rgba + 4 * k));
    }
  return out;
}

Mesh tongue_grid(int width, int height) {
  Mesh m;
  if (width < 1 || height < 1) return m;
  m.positions.assign(size_t(width) * height, glm::vec3(0));
  m.uvs.resize(m.positions.size());
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i)
      m.uvs[size_t(j) * width + i] = {(float(i) + 0.5f) / float(width), (float(j) + 0.5f) / float(height)};
  m.indices.reserve(size_t(std::max(0, width - 1)) * std::max(0, height - 1) * 6);
  for (int j = 0; j + 1 < height; ++j)
    for (int i = 0; i + 1 < width; ++i) {
      const uint32_t a = uint32_t(j * width + i), b = a + 1, c = a + uint32_t(width), d = c + 1;
      // Row j is above row j + 1 (y decreases with j): a top-left, c
      // bottom-left; counter-clockwise seen from the front (+Z).
      m.indices.insert(m.indices.end(), {a, c, d, a, d, b});
    }
  return m;
}

}  // namespace im::model
