// Temporal coherence of a rendered sequence (issue 13, point 4): how much
// the synthesis adds to the frame-to-frame change inside the inner mouth.
//
// For consecutive frames f-1, f: over the pixels inside the inner-mouth mask
// of either frame (mask > 127), the mean absolute change of luminance (Rec.
// 601 on the 8-bit sRGB values, Y = 0.299 R + 0.587 G + 0.114 B) of the
// output, and the same of the raster the output was made from. The
// sequence's flicker score is the pixel-weighted mean of the output's change
// over the pixel-weighted mean of the raster's: 1.0 = the synthesis adds no
// flicker to what the animation itself moves.
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"

namespace im::pipeline {

struct FlickerPair {
  double output = 0;  // mean |dY| of the output inside the region
  double raster = 0;  // mean |dY| of the raster inside the region
  int64_t pixels = 0; // the region's size (0: neither frame shows the inner mouth)
};

// All four images and both masks must have one size (std::invalid_argument).
FlickerPair flicker_pair(const Rgba8Image& raster_prev, const Rgba8Image& out_prev, const std::vector<uint8_t>& mask_prev,
                         const Rgba8Image& raster, const Rgba8Image& out, const std::vector<uint8_t>& mask);

// Pixel-weighted: sum(output * pixels) / sum(raster * pixels); 0 when no pair
// has pixels or the raster never changes.
struct FlickerScore {
  double score = 0, output = 0, raster = 0;
  int pairs = 0;
  int64_t pixels = 0;
};
FlickerScore flicker_score(const std::vector<FlickerPair>& pairs);

}  // namespace im::pipeline
