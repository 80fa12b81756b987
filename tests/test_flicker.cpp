// The flicker figures of a rendered sequence (pipeline/flicker.h; issue 13,
// point 4), against hand-computed values.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "pipeline/flicker.h"

namespace im::pipeline {
namespace {

Rgba8Image flat(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  Rgba8Image im(w, h);
  for (size_t i = 0; i < size_t(w) * size_t(h); ++i) im.px[i * 4] = r, im.px[i * 4 + 1] = g, im.px[i * 4 + 2] = b;
  return im;
}

TEST(Flicker, MeansOverTheUnionOfTheMasksInRec601Luma) {
  const int w = 7, h = 5;
  std::vector<uint8_t> m0(size_t(w) * h, 0), m1(size_t(w) * h, 0);
  m0[3] = 255;             // only in frame 0's mask
  m1[10] = 200, m1[3] = 128;  // frame 1's (128 counts: > 127)
  m1[20] = 127;            // not inside (<= 127)
  const Rgba8Image r0 = flat(w, h, 100, 100, 100), r1 = flat(w, h, 110, 100, 100);  // dY = 0.299 * 10
  Rgba8Image o0 = r0, o1 = r0;
  o1.px[10 * 4 + 1] = 150;  // one pixel of the output: dY = 0.587 * 50
  const FlickerPair p = flicker_pair(r0, o0, m0, r1, o1, m1);
  EXPECT_EQ(p.pixels, 2);  // pixels 3 and 10
  EXPECT_NEAR(p.raster, 2.99, 1e-9);
  EXPECT_NEAR(p.output, 0.587 * 50 / 2, 1e-9);
  // No mask anywhere: nothing to measure.
  const std::vector<uint8_t> none(size_t(w) * h, 0);
  EXPECT_EQ(flicker_pair(r0, o0, none, r1, o1, none).pixels, 0);
  EXPECT_THROW(flicker_pair(r0, o0, m0, flat(3, 3, 0, 0, 0), o1, m1), std::invalid_argument);
}

TEST(Flicker, ScoreIsPixelWeighted) {
  const FlickerScore s = flicker_score({{2.0, 4.0, 10}, {6.0, 4.0, 30}, {9.0, 9.0, 0}});
  EXPECT_EQ(s.pairs, 2);
  EXPECT_EQ(s.pixels, 40);
  EXPECT_NEAR(s.output, (2.0 * 10 + 6.0 * 30) / 40, 1e-12);
  EXPECT_NEAR(s.raster, 4.0, 1e-12);
  EXPECT_NEAR(s.score, 200.0 / 160.0, 1e-12);
  EXPECT_EQ(flicker_score({}).score, 0.0);
  // Output equal to the raster: 1.
  EXPECT_NEAR(flicker_score({{3.0, 3.0, 5}, {1.0, 1.0, 7}}).score, 1.0, 1e-12);
}

}  // namespace
}  // namespace im::pipeline
