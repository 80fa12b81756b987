// Fidelity to the speaker's teeth (issue 14, pipeline/fidelity.h): Lab means
// and the seam score on known images, and on the synthetic speaker's render
// the colour-keeping variants (mean-shifted patches, the luminance-only
// Poisson correction) against the paper's behaviour.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/fidelity.h"
#include "test_support.h"

namespace fs = std::filesystem;
using im::Rgba8Image;
using namespace im::pipeline;

TEST(Fidelity, LabMeansOfKnownColours) {
  Rgba8Image img(4, 2);
  for (int i = 0; i < 8; ++i) {
    const uint8_t v = i < 4 ? 255 : 128;
    img.px[size_t(i) * 4] = img.px[size_t(i) * 4 + 1] = img.px[size_t(i) * 4 + 2] = v;
    img.px[size_t(i) * 4 + 3] = 255;
  }
  std::vector<uint8_t> white(8, 0), grey(8, 0);
  for (int i = 0; i < 4; ++i) white[size_t(i)] = 255, grey[size_t(i) + 4] = 255;
  const LabMean w = mean_lab(img, &white), g = mean_lab(img, &grey);
  EXPECT_EQ(w.pixels, 4);
  EXPECT_NEAR(w.L, 100.0, 0.5);
  EXPECT_NEAR(w.a, 0.0, 1.0);
  EXPECT_NEAR(w.b, 0.0, 1.0);
  EXPECT_NEAR(g.L, 53.6, 0.5);  // sRGB 128: L* 53.59
  EXPECT_NEAR(delta_e76(w, g), w.L - g.L, 1.0);
  // Alpha selects when no mask is given.
  img.px[3] = 0;
  EXPECT_EQ(mean_lab(img, nullptr).pixels, 7);
}

TEST(Fidelity, SeamScoreSeesAHardEdgeAndNotASoftOne) {
  const int W = 40, H = 30;
  std::vector<uint8_t> mask(size_t(W) * H, 0);
  for (int y = 10; y < 20; ++y)
    for (int x = 10; x < 30; ++x) mask[size_t(y) * W + x] = 255;
  Rgba8Image hard(W, H), soft(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool in = mask[size_t(y) * W + x] > 127;
      uint8_t* h = hard.at(x, y);
      h[0] = h[1] = h[2] = in ? 220 : 60;
      uint8_t* s = soft.at(x, y);
      s[0] = s[1] = s[2] = 100;
      h[3] = s[3] = 255;
    }
  const Seam a = seam_gradient(hard, mask), b = seam_gradient(soft, mask);
  EXPECT_GT(a.pixels, 0);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_GT(a.gradient, 30.0);
  EXPECT_EQ(b.gradient, 0.0);
  std::vector<uint32_t> ids(size_t(W) * H, 2);  // all teeth
  const Fidelity f = fidelity(hard, soft, ids, mask, LabMean{});
  EXPECT_EQ(f.seam_ratio, 0.0);
  EXPECT_GT(f.de_raster, 20.0);
  EXPECT_LT(f.dl_raster, -20.0);  // the soft image is darker inside
  EXPECT_EQ(f.de_photo, -1.0);    // no photo given
}

// The synthetic speaker's render (320x180, frames with teeth): the
// colour-keeping variants keep the teeth nearer the raster's colour than the
// paper's blend + Poisson, which makes them darker and pinker (issue 14).
TEST(Fidelity, ShiftedPatchesKeepTheSpeakersTeethColourInARender) {
  im::test::TempDir dir("fidelity");
  const fs::path ds = im::test::render_dataset();
  auto run = [&](const std::string& name, const std::string& opts) {
    const fs::path out = dir.path() / name;
    const auto r = im::test::run_cli("render -q --dataset \"" + ds.string() +
                                         "\" --size 320x180 --view 33,0 --frames 30-45x5 " + opts + " --out \"" +
                                         out.string() + "\"",
                                     dir.path());
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(im::test::slurp(out / "render.json"))["fidelity"];
  };
  const auto paper = run("paper", "");
  const auto shifted = run("shifted", "--patch-colour shifted --no-seamless");
  const auto both = run("both", "--patch-colour shifted --poisson-colour luma");
  ASSERT_GT(paper["frames_with_teeth"].get<int>(), 0);
  const double de_paper = paper["median_de76_raster"].get<double>();
  const double de_shift = shifted["median_de76_raster"].get<double>();
  const double de_both = both["median_de76_raster"].get<double>();
  std::printf("  Delta E76 to the raster: paper %.2f, shifted (no Poisson) %.2f, shifted + luma Poisson %.2f\n",
              de_paper, de_shift, de_both);
  EXPECT_LT(de_shift, 0.6 * de_paper);
  EXPECT_LT(de_both, de_paper);
  EXPECT_LT(std::fabs(shifted["median_da_raster"].get<double>()),
            std::fabs(paper["median_da_raster"].get<double>()));  // less pink
}
