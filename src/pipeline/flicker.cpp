#include "pipeline/flicker.h"

#include <cmath>
#include <stdexcept>

namespace im::pipeline {

namespace {
}  // namespace

FlickerPair flicker_pair(const Rgba8Image& raster_prev, const Rgba8Image& out_prev, const std::vector<uint8_t>& mask_prev,
                         const Rgba8Image& raster, const Rgba8Image& out, const std::vector<uint8_t>& mask) {
  const int w = raster.width, h = raster.height;
  const size_t n = size_t(w) * size_t(h);
  for (const Rgba8Image* im : {&raster_prev, &out_prev, &out})
    if (im->width != w || im->height != h || im->px.size() != n * 4)
      throw std::invalid_argument("flicker: the frames differ in size");
  if (raster.px.size() != n * 4 || mask.size() != n || mask_prev.size() != n)
    throw std::invalid_argument("flicker: a mask or frame does not match the frame size");
  FlickerPair r;
  double so = 0, sr = 0;
  for (size_t i = 0; i < n; ++i) {
    if (mask[i] <= 127 && mask_prev[i] <= 127) continue;
    ++r.pixels;
    so += std::abs(luma601(&out.px[i * 4]) - luma601(&out_prev.px[i * 4]));
    sr += std::abs(luma601(&raster.px[i * 4]) - luma601(&raster_prev.px[i * 4]));
  }
  if (r.pixels > 0) r.output = so / double(r.pixels), r.raster = sr / double(r.pixels);
  return r;
}

FlickerScore flicker_score(const std::vector<FlickerPair>& pairs) {
  FlickerScore s;
  double so = 0, sr = 0;
  for (const FlickerPair& p : pairs) {
    if (p.pixels <= 0) continue;
    ++s.pairs;
    s.pixels += p.pixels;
    so += p.output * double(p.pixels);
    sr += p.raster * double(p.pixels);
  }
  if (s.pixels > 0) s.output = so / double(s.pixels), s.raster = sr / double(s.pixels);
  if (sr > 0) s.score = so / sr;
  return s;
}

}  // namespace im::pipeline
