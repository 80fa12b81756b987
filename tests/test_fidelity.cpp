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

#include "detail/blend.h"
#include "detail/patch_search.h"
#include "detail/poisson.h"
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
  const auto paper = run("paper", "--detail-colour paper");
  const auto shifted = run("shifted", "--detail-colour paper --patch-colour shifted --no-seamless");
  const auto both = run("both", "--detail-colour paper --patch-colour shifted --poisson-colour luma");
  const auto keep = run("keep", "");  // the default: keep_teeth_options
  ASSERT_GT(paper["frames_with_teeth"].get<int>(), 0);
  const double de_paper = paper["median_de76_raster"].get<double>();
  const double de_shift = shifted["median_de76_raster"].get<double>();
  const double de_both = both["median_de76_raster"].get<double>();
  std::printf("  Delta E76 to the raster: paper %.2f, shifted (no Poisson) %.2f, shifted + luma Poisson %.2f\n",
              de_paper, de_shift, de_both);
  EXPECT_LT(de_shift, 0.6 * de_paper);
  EXPECT_LT(de_both, de_paper);
  // The default (shifted, luma, band 2, agree 12) keeps the teeth about as
  // well as dropping the Poisson step does, and better than the luminance-
  // only step alone on the mask's edge.
  const double de_keep = keep["median_de76_raster"].get<double>();
  std::printf("  the default (keep): Delta E76 %.2f, L* %+.2f, a* %+.2f, seam x%.2f\n", de_keep,
              keep["median_dl_raster"].get<double>(), keep["median_da_raster"].get<double>(),
              keep["median_seam_ratio"].get<double>());
  EXPECT_LT(de_keep, de_both);
  EXPECT_LT(de_keep, 0.6 * de_paper);
  EXPECT_LE(keep["median_seam_ratio"].get<double>(), 1.1);
  EXPECT_LT(std::fabs(shifted["median_da_raster"].get<double>()),
            std::fabs(paper["median_da_raster"].get<double>()));  // less pink
}

// Where the colour goes (colour_breakdown, issue 14 point 2), on a small
// synthetic case (awkward size, fixed seeds): a database holding the query
// itself reproduces it at every stage with no Poisson step; a database
// darker than the query shows the darkening in the patch choice, mean-shifted
// patches remove it, and the boundary classes' parts of the Poisson step add
// up to the whole step.
TEST(Fidelity, ColourBreakdownSharesAddUp) {
  const int w = 53, h = 41;
  const size_t n = size_t(w) * h;
  Rgba8Image query(w, h);
  query.px = im::test::random_rgba(n, 5);
  for (size_t i = 0; i < n; ++i) query.px[i * 4 + 3] = 255;
  const std::vector<uint8_t> mask = im::test::ellipse_mask(w, h, 26.5, 20.5, 14, 9, 255);
  // ids: teeth (2) in the mask's upper half, wall (5) in its lower half, face outside.
  std::vector<uint8_t> ids(n, 1);
  for (size_t i = 0; i < n; ++i)
    if (mask[i] > 127) ids[i] = (i / size_t(w)) < 20 ? 2 : 5;
  // Lips dark red outside the mask, bright teeth, dark wall.
  for (size_t i = 0; i < n; ++i) {
    uint8_t* p = &query.px[i * 4];
    const int base[3] = {ids[i] == 1 ? 150 : ids[i] == 2 ? 220 : 60, ids[i] == 1 ? 60 : ids[i] == 2 ? 215 : 40,
                         ids[i] == 1 ? 60 : ids[i] == 2 ? 200 : 40};
    for (int c = 0; c < 3; ++c) p[c] = uint8_t(base[c] + p[c] % 16);
  }
  im::DetailOptions opt;  // the paper's
  const im::Grid g = im::Grid::for_size(w, h);
  const std::vector<im::PatchPos> qs = im::searched_patches(g, mask.data());
  auto breakdown = [&](const std::vector<uint8_t>& db_px, const im::DetailOptions& o) {
    const im::MouthDbView db{w, h, int(db_px.size() / (n * 4)), db_px.data()};
    const std::vector<im::NnfEntry> nnf = im::patch_search_naive(db, query.px.data(), qs);
    std::vector<uint8_t> covered;
    const Rgba8Image blend = im::blend_patches_cpu(query, db, nnf, &covered, o.shift_patches);
    const std::vector<uint8_t> omega = im::detail_region(query, blend, mask, covered, o);
    const Rgba8Image out = im::poisson_to_image(im::poisson_solve_reference(query, blend, omega), query);
    return colour_breakdown(query, mask, ids, db, nnf, out, o);
  };
  {  // The query itself in the database: every stage is the query.
    const ColourBreakdown b = breakdown(query.px, opt);
    EXPECT_GT(b.raster.pixels, 100);
    for (const LabMean* m : {&b.choice, &b.blend, &b.output}) {
      EXPECT_NEAR(m->L, b.raster.L, 1e-9);
      EXPECT_NEAR(m->a, b.raster.a, 1e-9);
    }
    EXPECT_NEAR(b.poisson_dl, 0.0, 1e-9);
    EXPECT_GT(b.boundary[0].pixels, 0);  // tooth class: the mask's upper edge
    EXPECT_GT(b.boundary[2].pixels, 0);  // wall class: its lower edge
  }
  // A darker database: the query scaled by 0.7, and a second image of noise.
  std::vector<uint8_t> dark(n * 8);
  for (size_t i = 0; i < n * 4; ++i) dark[i] = i % 4 == 3 ? 255 : uint8_t(query.px[i] * 7 / 10);
  const std::vector<uint8_t> nz = im::test::random_rgba(n, 9);
  std::copy(nz.begin(), nz.end(), dark.begin() + std::ptrdiff_t(n * 4));
  const ColourBreakdown b = breakdown(dark, opt);
  std::printf("  dark database: raster L* %.1f, choice %.1f, blend %.1f, output %.1f; Poisson parts %.2f + %.2f + %.2f "
              "+ %.2f of %.2f\n",
              b.raster.L, b.choice.L, b.blend.L, b.output.L, b.boundary[0].teeth_dl, b.boundary[1].teeth_dl,
              b.boundary[2].teeth_dl, b.boundary[3].teeth_dl, b.poisson_dl);
  EXPECT_LT(b.choice.L, b.raster.L - 5);             // the patch choice darkens
  EXPECT_NEAR(b.blend.L, b.choice.L, 2.0);           // the blend moves little
  EXPECT_NEAR(b.output.L - b.blend.L, b.poisson_dl, 0.5);  // the CPU reference is the output here
  double sum = 0;
  for (const BoundaryPart& p : b.boundary) sum += p.teeth_dl;
  EXPECT_NEAR(sum, b.poisson_dl, 0.15 * std::fabs(b.poisson_dl) + 0.3);
  EXPECT_GT(std::fabs(b.boundary[0].teeth_dl), std::fabs(b.boundary[2].teeth_dl));  // the teeth meet the lips
  im::DetailOptions shifted = opt;
  shifted.shift_patches = true;
  const ColourBreakdown s = breakdown(dark, shifted);
  EXPECT_LT(std::fabs(s.choice.L - s.raster.L), std::fabs(b.choice.L - b.raster.L) / 2);
}
