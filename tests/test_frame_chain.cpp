// The device-resident frame chain (pipeline/frame_chain.h): byte for byte
// the host chain (pipeline/host_chain.h: crop, Detailer(Vulkan)::run,
// paste, each stage its own submit), on rendered frames of the synthetic
// speaker and on noise of awkward sizes, with and without the seamless
// transition, an empty mask, and how few submits and downloads a frame takes.
// Also the device entry points it is built from (VkPatchSearch::
// record_search / record_blend, VkPoisson::solve_device) against their host
// twins. All with the validation layer on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "composite/mouth_align.h"
#include "composite/mouth_warp.h"
#include "composite/mouth_warp_vk.h"
#include "detail/blend.h"
#include "detail/detail.h"
#include "detail/patch_search_vk.h"
#include "detail/poisson.h"
#include "detail/poisson_vk.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/frame_chain.h"
#include "pipeline/inputs.h"
#include "pipeline/host_chain.h"
#include "preview/scene.h"
#include "synth/dataset.h"
#include "test_support.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace fs = std::filesystem;
using namespace im;
using im::test::ctx;

namespace {

// The synthetic speaker with a 40-image mouth database, for the whole file.
struct World {
  im::test::TempDir tmp{"frame-chain"};
  std::unique_ptr<pipeline::SceneInputs> in;
  MouthDb db;
};

World& world() {
  static World w;
  static const bool made = [] {
    synth::DatasetOptions o;
    o.out = w.tmp.path() / "ds";
    o.mouth_images = 40;
    synth::make_dataset(o);
    w.in = pipeline::load_scene_inputs(pipeline::dataset_files(o.out));
    w.db = load_mouth_db(o.out / "mouth-db");
    return true;
  }();
  (void)made;
  return w;
}

preview::Scene& scene(int w, int h) {
  static std::map<std::pair<int, int>, std::unique_ptr<preview::Scene>> scenes;
  auto& s = scenes[{w, h}];
  if (!s) {
    World& W = world();
    s = std::make_unique<preview::Scene>(ctx(), W.in->anim, W.in->teeth, W.in->tongue_db, W.in->plan, W.in->wall,
                                         W.in->scene_options(w, h));
  }
  return *s;
}

using HostChain = pipeline::HostChain;

size_t count_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) return std::max(a.size(), b.size());
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

// Checks one frame through both chains; returns the chain's result.
pipeline::FrameChain::Result expect_same(pipeline::FrameChain& chain, HostChain& host, const Rgba8Image& raster,
                                         const std::vector<uint8_t>& mask, const composite::MouthAlign& a,
                                         bool seamless, const std::string& what, int variant = 0) {
  // Issue 14's variants: 1 shifted patches, luma, band 2; 2 the same with
  // the agreement band instead (Omega from the pixels: one more submit); 3
  // the default (keep) with the mean-removed search.
  const bool keep_colour = variant != 0;
  SCOPED_TRACE(what + (seamless ? " seamless" : " no seamless") +
               (variant == 1   ? " shifted patches, luma, band 2"
                : variant == 2 ? " shifted patches, luma, agree 16"
                : variant == 3 ? " keep + mean-removed search"
                               : ""));
  DetailOptions opt;
  opt.seamless = seamless;
  opt.shift_patches = opt.luma_poisson = keep_colour;
  if (variant == 1) opt.poisson_band = 2;
  if (variant == 2) opt.poisson_agree = 16;
  if (variant == 3) opt = keep_teeth_options(), opt.seamless = seamless, opt.mean_removed_search = true;
  const int agree_reads = seamless && (variant == 2 || variant == 3) ? 1 : 0;  // the submit that reads the crop and the blend back
  const HostChain::Result want = host.run(raster, mask, a, opt);
  // The host chain's stages are the references (the MouthWarp tests check
  // more): the crop and its mask.
  EXPECT_EQ(count_diff(want.crop.px, composite::crop_ref(raster, a).px), 0u);
  EXPECT_EQ(count_diff(want.crop_mask, composite::crop_mask_ref(mask, raster.width, raster.height, a)), 0u);
  pipeline::FrameChain::Result got = chain.run(raster, mask, a, opt);
  std::printf("  %s%s: searched %zu, |Omega| %d, V-cycles %d, submits %d, downloads %d\n", what.c_str(),
              seamless ? "" : " (no seamless)", got.detail.searched, got.detail.poisson_unknowns,
              got.detail.poisson_iterations, got.submits, got.downloads);
  EXPECT_EQ(got.frame.width, raster.width);
  EXPECT_EQ(got.frame.height, raster.height);
  if (keep_colour) {
    // The luminance-only correction's float dot may round apart between the
    // host's composition (HostChain) and the shader's (FrameChain): one level
    // on a few pixels at most.
    int worst = 0;
    size_t n = 0;
    for (size_t i = 0; i < got.frame.px.size(); ++i) {
      const int d = std::abs(int(got.frame.px[i]) - int(want.pasted.frame.px[i]));
      worst = std::max(worst, d);
      n += d != 0;
    }
    EXPECT_LE(worst, 1);
    EXPECT_LE(n, got.frame.px.size() / 1000) << "bytes differing";
  } else {
    EXPECT_EQ(count_diff(got.frame.px, want.pasted.frame.px), 0u) << "frame bytes differ";
  }
  EXPECT_EQ(count_diff(got.alpha, want.pasted.alpha), 0u) << "alpha bytes differ";
  EXPECT_EQ(got.detail.searched, want.detail.searched);
  EXPECT_EQ(got.detail.poisson_iterations, want.detail.poisson_iterations);
  EXPECT_EQ(got.detail.poisson_unknowns, want.detail.poisson_unknowns);
  EXPECT_EQ(got.detail.poisson_error_estimate, want.detail.poisson_error_estimate);
  const bool any = std::any_of(want.crop_mask.begin(), want.crop_mask.end(), [](uint8_t v) { return v > 127; });
  if (!any) {  // answered on the host
    EXPECT_EQ(got.submits, 0);
    EXPECT_EQ(got.downloads, 0);
  } else if (!seamless) {
    EXPECT_EQ(got.submits, 1);
    EXPECT_EQ(got.downloads, 2 + (got.detail.pruned ? 1 : 0));  // frame + alpha (+ the pruned search's counts)
  } else {
    // One submit per Poisson batch (each reads back its slots) + the last
    // one, which reads back frame + alpha (and a pruned search's counts);
    // an empty Omega has no batch. The agreement band's read-back is one
    // more submit with two downloads.
    const int batches = got.submits - 1 - agree_reads;
    EXPECT_EQ(got.downloads, batches + 2 + 2 * agree_reads + (got.detail.pruned ? 1 : 0));
    if (got.detail.poisson_unknowns == 0) {
      EXPECT_EQ(batches, 0);
    } else {
      EXPECT_GE(batches, 1);
    }
    EXPECT_LE(batches, 3);
  }
  if (any) {
    EXPECT_GT(got.gpu_ms, 0.0);
    EXPECT_GT(got.crop_gpu_ms, 0.0);
    EXPECT_GT(got.paste_gpu_ms, 0.0);
    if (got.detail.searched > 0) {
      EXPECT_GT(got.detail.search_gpu_ms, 0.0);
    }
    EXPECT_GE(got.gpu_ms, got.crop_gpu_ms + got.detail.gpu_ms + got.paste_gpu_ms - 1e-9);
  }
  return got;
}

class FrameChain : public im::test::VkTest {};

}  // namespace

TEST_F(FrameChain, SameBytesAsTheHostChainOnRenderedFrames) {
  World& W = world();
  pipeline::FrameChain chain(ctx(), W.db);
  HostChain host(&ctx(), W.db);
  const Animation& anim = W.in->anim;
  int widest = 0;
  for (int f = 1; f < anim.frames(); ++f)
    if (anim.mouth_open_area(f) > anim.mouth_open_area(widest)) widest = f;
  int closed = 0;
  for (int f = 1; f < anim.frames(); ++f)
    if (anim.mouth_open_area(f) < anim.mouth_open_area(closed)) closed = f;
  int frames_with_mouth = 0, frames_without = 0;
  for (auto [w, h] : {std::pair{320, 180}, std::pair{1280, 720}}) {
    preview::Scene& s = scene(w, h);
    const int n = anim.frames();
    for (int f : {widest, n / 5, 2 * n / 5, 3 * n / 5, 4 * n / 5, closed}) {
      for (preview::View v : {preview::View{true, 33, 0}, preview::View{}}) {
        const preview::SceneFrame sf = s.render(f, v);
        (sf.mask_pixels > 0 ? frames_with_mouth : frames_without)++;
        for (bool seamless : {true, false})
          expect_same(chain, host, sf.raster.colour, sf.mask, sf.align, seamless,
                      std::to_string(w) + "x" + std::to_string(h) + " frame " + std::to_string(f) + " view " +
                          (v.orbit ? "orbit 33" : "default") + " mask " + std::to_string(sf.mask_pixels));
      }
    }
  }
  EXPECT_GE(frames_with_mouth, 8);  // the comparison is not vacuous
}

// The search modes and the database's sources: in memory, a directory and
// a pack streamed (the pack's stored bound tables, or tables built as the
// directory's images stream), all the same bytes.
TEST_F(FrameChain, SearchModesAndStreamedBoundsGiveTheSameBytes) {
  World& W = world();
  im::test::TempDir t("chain-bounds");
  im::write_mouth_db(t.path() / "db", W.db);
  ASSERT_EQ(im::test::run_cli("db pack \"" + (t.path() / "db").string() + "\" --out \"" +
                                  (t.path() / "db.impack").string() + "\"",
                              t.path())
                .code,
            0);
  pipeline::FrameChain brute(ctx(), W.db, im::SearchMode::Exhaustive);
  pipeline::FrameChain pruned(ctx(), W.db, im::SearchMode::Pruned);
  pipeline::FrameChain from_dir(ctx(), t.path() / "db", im::SearchMode::Pruned);
  pipeline::FrameChain from_pack(ctx(), t.path() / "db.impack", im::SearchMode::Pruned);
  preview::Scene& s = scene(320, 180);
  const Animation& anim = W.in->anim;
  int compared = 0;
  for (int f = 0; f < anim.frames(); f += 9) {
    const preview::SceneFrame sf = s.render(f, preview::View{true, 33, 0});
    if (sf.mask_pixels == 0) continue;
    DetailOptions o;
    const auto want = brute.run(sf.raster.colour, sf.mask, sf.align, o);
    EXPECT_FALSE(want.detail.pruned);
    for (pipeline::FrameChain* c : {&pruned, &from_dir, &from_pack}) {
      const auto got = c->run(sf.raster.colour, sf.mask, sf.align, o);
      EXPECT_TRUE(got.frame.px == want.frame.px && got.alpha == want.alpha) << "frame " << f;
      EXPECT_TRUE(got.detail.pruned);
      EXPECT_GT(got.detail.counts.candidates, 0u);
    }
    ++compared;
  }
  EXPECT_GE(compared, 4);
}

TEST_F(FrameChain, SameBytesOnNoiseOfAwkwardSizes) {
  struct Case {
    int fw, fh, dw, dh, n;
    float cx, cy, scale, roll;
    double mx, my, rx, ry;  // the mask ellipse in the frame
  };
  const Case cases[] = {
      {333, 197, 97, 83, 7, 170.3f, 99.6f, 0.45f, 0.3f, 170, 100, 60, 30},
      {61, 47, 67, 53, 5, 30.5f, 23.5f, 1.3f, -0.2f, 30, 24, 20, 12},
      {203, 117, 241, 201, 13, 101.7f, 60.2f, 2.1f, 0.05f, 101, 60, 25, 14},
      // A mask running off the database frame's edge (Omega clipped by the border).
      {256, 160, 97, 83, 9, 128.0f, 80.0f, 0.4f, 0.0f, 128, 80, 200, 70},
  };
  uint64_t seed = 100;
  for (const Case& c : cases) {
    MouthDb db;
    db.width = c.dw;
    db.height = c.dh;
    db.entries.resize(size_t(c.n));
    db.rgba = im::test::random_rgba(size_t(c.dw) * c.dh * size_t(c.n), ++seed);
    pipeline::FrameChain chain(ctx(), db);
    HostChain host(&ctx(), db);
    const MouthFrame fr{c.dw * 0.5f, c.dh * 0.5f, c.dw * 0.25f, ""};
    const composite::MouthAlign a =
        composite::align_mouth({c.cx, c.cy}, fr.half_width / c.scale, c.roll, fr, c.dw, c.dh);
    Rgba8Image raster(c.fw, c.fh);
    raster.px = im::test::random_rgba(size_t(c.fw) * c.fh, ++seed);
    std::vector<uint8_t> mask = im::test::ellipse_mask(c.fw, c.fh, c.mx, c.my, c.rx, c.ry, 200);
    // Values at the threshold: 127 holes inside, 128 specks outside.
    const std::vector<uint8_t> n = im::test::noise(mask.size(), ++seed);
    for (size_t i = 0; i < mask.size(); ++i)
      if (n[i] < 20) mask[i] = mask[i] ? 127 : 128;
    for (bool seamless : {true, false})
      for (int variant : {0, 1, 2, 3})
        expect_same(chain, host, raster, mask, a, seamless,
                    std::to_string(c.fw) + "x" + std::to_string(c.fh) + " db " + std::to_string(c.dw) + "x" +
                        std::to_string(c.dh),
                    variant);
  }
}

TEST_F(FrameChain, EmptyMaskAndMaskOutsideTheCrop) {
  World& W = world();
  pipeline::FrameChain chain(ctx(), W.db);
  HostChain host(&ctx(), W.db);
  const preview::SceneFrame sf = scene(320, 180).render(0, preview::View{true, 33, 0});
  for (bool seamless : {true, false}) {
    const std::vector<uint8_t> empty(sf.mask.size(), 0);
    const auto r = expect_same(chain, host, sf.raster.colour, empty, sf.align, seamless, "empty mask");
    EXPECT_EQ(r.frame.px, sf.raster.colour.px);
    EXPECT_EQ(r.alpha, empty);
    EXPECT_EQ(r.submits, 0);
    EXPECT_EQ(r.downloads, 0);
    // A mask only far from the mouth: nothing of it lands in the crop.
    std::vector<uint8_t> corner(sf.mask.size(), 0);
    corner[0] = corner[1] = 255;
    expect_same(chain, host, sf.raster.colour, corner, sf.align, seamless, "mask outside the crop");
    // One masked pixel in the crop's last column, which no grid patch covers
    // (241 = 3 * 78 + 7): no query, yet the paste still blends there.
    const int col = 240, row = 100;
    const glm::vec3 p = sf.align.to_frame * glm::vec3(col + 0.5f, row + 0.5f, 1.0f);
    std::vector<uint8_t> edge(sf.mask.size(), 0);
    const int fx = int(std::floor(p.x)), fy = int(std::floor(p.y));
    if (fx >= 0 && fy >= 0 && fx < sf.raster.colour.width && fy < sf.raster.colour.height) {
      edge[size_t(fy) * sf.raster.colour.width + size_t(fx)] = 255;
      const auto e = expect_same(chain, host, sf.raster.colour, edge, sf.align, seamless, "edge pixel");
      EXPECT_EQ(e.detail.searched, 0u);
    }
  }
}

TEST_F(FrameChain, RejectsAnotherDatabaseSize) {
  World& W = world();
  pipeline::FrameChain chain(ctx(), W.db);
  const preview::SceneFrame sf = scene(320, 180).render(0, preview::View{});
  composite::MouthAlign a = sf.align;
  a.db_width = 97;
  EXPECT_THROW(chain.run(sf.raster.colour, sf.mask, a, {}), std::invalid_argument);
  EXPECT_THROW(chain.run(sf.raster.colour, std::vector<uint8_t>(7, 0), sf.align, {}), InputError);
}

// The device entry points against their host twins.
class FrameChainParts : public im::test::VkTest {};

TEST_F(FrameChainParts, RecordSearchAndBlendMatchSearchAndBlend) {
  const int W = 113, H = 71, N = 21;
  const std::vector<uint8_t> dbpx = im::test::random_rgba(size_t(W) * H * N, 7);
  const MouthDbView dbv{W, H, N, dbpx.data()};
  VkPatchSearch ps(ctx(), dbv, 4);  // 4 images a slot: several slots, a partial last one
  const Grid g = Grid::for_size(W, H);
  Rgba8Image q(W, H);
  q.px = im::test::random_rgba(size_t(W) * H, 8);
  for (int variant = 0; variant < 3; ++variant) {
    std::vector<PatchPos> queries;
    if (variant == 0) queries = im::test::all_patches(g);
    if (variant == 1) queries = searched_patches(g, im::test::ellipse_mask(W, H, 60, 30, 35, 20).data());
    // variant 2: none
    const std::vector<NnfEntry> want = ps.search(q.px.data(), queries);
    std::vector<uint8_t> covered;
    const Rgba8Image want_blend = ps.blend(q, want, &covered);
    const size_t img = size_t(W) * H * 4;
    vk::Buffer fb(ctx(), img, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    vk::Buffer nnf(ctx(), std::max<size_t>(queries.size(), 1) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    vk::Buffer out(ctx(), img, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    vk::Recorder rec(ctx(), 8);
    rec.upload(fb, q.px.data(), img);
    ps.record_search(rec, fb, queries, nnf);
    ps.record_blend(rec, fb, queries, nnf, out);
    std::vector<int32_t> res(std::max<size_t>(queries.size(), 1) * 4);
    Rgba8Image got_blend(W, H);
    if (!queries.empty()) rec.download(nnf, res.data(), queries.size() * 16);
    rec.download(out, got_blend.px.data(), img);
    rec.submit();
    EXPECT_EQ(rec.submits(), 1);
    for (size_t i = 0; i < queries.size(); ++i) {
      const NnfEntry e{queries[i].col, queries[i].row, res[4 * i], res[4 * i + 1], res[4 * i + 2],
                       uint32_t(res[4 * i + 3])};
      ASSERT_EQ(e, want[i]) << "query " << i;
    }
    EXPECT_EQ(count_diff(got_blend.px, want_blend.px), 0u) << "variant " << variant;
    // `covered` depends on the query positions only.
    std::vector<uint8_t> cov(size_t(W) * H, 0);
    for (const PatchPos& p : queries)
      for (int y = 3 * p.row; y < 3 * p.row + 6; ++y)
        for (int x = 3 * p.col; x < 3 * p.col + 6; ++x) cov[size_t(y) * W + x] = 1;
    EXPECT_EQ(cov, covered);
  }
  // Out of order, duplicates and outside the grid are refused.
  vk::Buffer fb(ctx(), size_t(W) * H * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  vk::Buffer nnf(ctx(), 64, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Recorder rec(ctx(), 0);
  EXPECT_THROW(ps.record_search(rec, fb, {{3, 1}, {2, 1}}, nnf), std::invalid_argument);
  EXPECT_THROW(ps.record_search(rec, fb, {{3, 1}, {3, 1}}, nnf), std::invalid_argument);
  EXPECT_THROW(ps.record_search(rec, fb, {{g.cols, 0}}, nnf), std::invalid_argument);
  EXPECT_THROW(ps.record_blend(rec, fb, {{0, 0}}, nnf, fb), std::invalid_argument);
}

TEST_F(FrameChainParts, PoissonSolveDeviceMatchesSolve) {
  VkPoisson solver(ctx());
  struct Case {
    int w, h;
    double cx, cy, rx, ry;
    VkPoissonOptions::Rule rule;
    int max_cycles;
  };
  const Case cases[] = {
      {241, 201, 120, 93, 70, 35, VkPoissonOptions::Rule::kEstimate, 30},
      {241, 201, 120, 93, 70, 35, VkPoissonOptions::Rule::kCertified, 30},
      {97, 83, 40, 50, 30, 20, VkPoissonOptions::Rule::kEstimate, 30},
      {97, 83, 40, 50, 30, 20, VkPoissonOptions::Rule::kEstimate, 2},  // not converged: the same cycles
      {61, 47, 30, 23, 1.2, 8, VkPoissonOptions::Rule::kEstimate, 30},  // thin: a 1-2 pixel wide Omega
      {61, 47, 30, 23, 0, 0, VkPoissonOptions::Rule::kEstimate, 30},    // empty
  };
  uint64_t seed = 40;
  for (const Case& c : cases) {
    SCOPED_TRACE(std::to_string(c.w) + "x" + std::to_string(c.h) + " rx " + std::to_string(c.rx) + " rule " +
                 std::to_string(int(c.rule)) + " max " + std::to_string(c.max_cycles));
    Rgba8Image frame(c.w, c.h), guide(c.w, c.h);
    frame.px = im::test::random_rgba(size_t(c.w) * c.h, ++seed);
    guide.px = im::test::random_rgba(size_t(c.w) * c.h, ++seed);
    std::vector<uint8_t> omega =
        c.rx > 0 ? im::test::ellipse_mask(c.w, c.h, c.cx, c.cy, c.rx, c.ry, 1) : std::vector<uint8_t>(size_t(c.w) * c.h, 0);
    for (int x = 0; x < c.w; ++x) omega[x] = omega[size_t(c.h - 1) * c.w + x] = 0;
    for (int y = 0; y < c.h; ++y) omega[size_t(y) * c.w] = omega[size_t(y) * c.w + c.w - 1] = 0;
    VkPoissonOptions opt;
    opt.rule = c.rule;
    opt.max_cycles = c.max_cycles;
    VkPoissonStats ws, gs;
    const Rgba8Image want = solver.solve(frame, guide, omega, opt, &ws);
    const size_t img = size_t(c.w) * c.h * 4;
    const auto S = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    vk::Buffer fb(ctx(), img, S), gb(ctx(), img, S), ob(ctx(), img, S);
    vk::Recorder rec(ctx(), 16);
    rec.keep_history(true);
    rec.upload(fb, frame.px.data(), img);
    rec.upload(gb, guide.px.data(), img);
    solver.solve_device(rec, fb, gb, c.w, c.h, omega, ob, opt, &gs);
    Rgba8Image got(c.w, c.h);
    rec.download(ob, got.px.data(), img);
    rec.submit();
    EXPECT_EQ(count_diff(got.px, want.px), 0u);
    EXPECT_EQ(gs.cycles, ws.cycles);
    EXPECT_EQ(gs.submits, ws.submits);
    EXPECT_EQ(gs.converged, ws.converged);
    EXPECT_EQ(gs.unknowns, ws.unknowns);
    EXPECT_EQ(gs.levels, ws.levels);
    EXPECT_EQ(gs.last_update, ws.last_update);
    EXPECT_EQ(gs.error_estimate, ws.error_estimate);
    EXPECT_EQ(gs.residual_max, ws.residual_max);
    if (c.rx > 0) {
      EXPECT_GT(gs.cycles, 0);
      EXPECT_GT(gs.unknowns, 0);
    }
    EXPECT_EQ(rec.submits(), ws.submits + 1);  // the batches, the caller's last
    EXPECT_EQ(rec.downloads(), ws.submits + 1);  // the slots of each batch, the image
    if (ws.unknowns > 0) {
      EXPECT_GT(rec.history_ms("poisson"), 0.0);
      EXPECT_GT(gs.gpu_ms, 0.0);
    }
  }
}

TEST_F(FrameChainParts, PasteFootprintHoldsEveryChangedPixel) {
  struct Case {
    int fw, fh, dw, dh;
    float cx, cy, scale, roll;
  };
  const Case cases[] = {
      {1280, 720, 241, 201, 640.3f, 410.7f, 0.6f, 0.0f},   {1280, 720, 241, 201, 30.2f, 700.1f, 1.7f, -0.3f},
      {333, 197, 97, 83, 300.4f, 20.6f, 0.45f, 0.3f},      {61, 47, 241, 201, 30.5f, 23.5f, 3.3f, 0.3f},
      {333, 197, 241, 201, 166.25f, 98.75f, 1.0f, 0.0f},   {61, 47, 97, 83, 12.0f, 40.0f, 0.9f, -0.3f},
      {320, 180, 97, 83, 160.0f, 90.0f, 0.25f, 1.2f},
  };
  uint64_t seed = 900;
  int regions = 0;
  const composite::VkMouthWarp warp(ctx());
  for (const Case& c : cases) {
    const MouthFrame fr{c.dw * 0.5f, c.dh * 0.5f, c.dw * 0.25f, ""};
    const composite::MouthAlign a =
        composite::align_mouth({c.cx, c.cy}, fr.half_width / c.scale, c.roll, fr, c.dw, c.dh);
    Rgba8Image raster(c.fw, c.fh), db_image(c.dw, c.dh);
    raster.px = im::test::random_rgba(size_t(c.fw) * c.fh, ++seed);
    db_image.px = im::test::random_rgba(size_t(c.dw) * c.dh, ++seed);
    std::vector<std::vector<uint8_t>> masks;
    masks.push_back(im::test::ellipse_mask(c.dw, c.dh, c.dw * 0.5, c.dh * 0.45, c.dw * 0.3, c.dh * 0.2));
    masks.push_back(std::vector<uint8_t>(size_t(c.dw) * c.dh, 255));  // all of it
    for (auto [x, y] : {std::pair{0, 0}, std::pair{c.dw - 1, c.dh - 1}, std::pair{c.dw - 1, 0}}) {
      std::vector<uint8_t> one(size_t(c.dw) * c.dh, 0);
      one[size_t(y) * c.dw + x] = 128;  // one pixel at a corner, at the threshold
      masks.push_back(std::move(one));
    }
    masks.push_back(std::vector<uint8_t>(size_t(c.dw) * c.dh, 127));  // nothing > 127
    for (size_t k = 0; k < masks.size(); ++k) {
      SCOPED_TRACE(std::to_string(c.fw) + "x" + std::to_string(c.fh) + " scale " + std::to_string(c.scale) +
                   " roll " + std::to_string(c.roll) + " mask " + std::to_string(k));
      const composite::PasteResult p = composite::paste_ref(raster, db_image, masks[k], a);
      const composite::PixelBox b = composite::paste_footprint(masks[k], a, c.fw, c.fh);
      size_t changed = 0, outside = 0;
      for (int y = 0; y < c.fh; ++y)
        for (int x = 0; x < c.fw; ++x) {
          const size_t i = size_t(y) * c.fw + x;
          const bool in = x >= b.x && y >= b.y && x < b.x + b.w && y < b.y + b.h;
          if (p.alpha[i] != 0) ++changed;
          if (!in && (p.alpha[i] != 0 || std::memcmp(&p.frame.px[i * 4], &raster.px[i * 4], 4) != 0)) ++outside;
        }
      EXPECT_EQ(outside, 0u) << "box " << b.x << "," << b.y << " " << b.w << "x" << b.h;
      if (k + 1 == masks.size()) {
        EXPECT_TRUE(b.empty());
      }
      if (changed > 0) {
        ASSERT_FALSE(b.empty());
        // The region paste on the device: paste_ref's bytes of the box.
        using W = composite::VkMouthWarp;
        const auto S = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
        vk::Buffer rb(ctx(), W::image_bytes(c.fw, c.fh), S), ib(ctx(), W::image_bytes(c.dw, c.dh), S),
            mb(ctx(), W::mask_bytes(c.dw, c.dh), S), ob(ctx(), W::image_bytes(b.w, b.h), S),
            ab(ctx(), W::mask_bytes(b.w, b.h), S);
        vk::Recorder rec(ctx(), 0);
        rec.upload(rb, raster.px.data(), raster.px.size());
        rec.upload(ib, db_image.px.data(), db_image.px.size());
        rec.upload(mb, masks[k].data(), masks[k].size());
        warp.record_paste_region(rec, rb, c.fw, c.fh, ib, mb, ob, ab, a, b);
        std::vector<uint8_t> px(W::image_bytes(b.w, b.h)), al(W::mask_bytes(b.w, b.h));
        rec.download(ob, px.data(), px.size());
        rec.download(ab, al.data(), al.size());
        rec.submit();
        size_t bad = 0;
        for (int y = 0; y < b.h; ++y)
          for (int x = 0; x < b.w; ++x) {
            const size_t i = size_t(b.y + y) * c.fw + size_t(b.x + x), j = size_t(y) * b.w + x;
            bad += std::memcmp(&p.frame.px[i * 4], &px[j * 4], 4) != 0 || p.alpha[i] != al[j];
          }
        EXPECT_EQ(bad, 0u);
        ++regions;
        for (size_t j = size_t(b.w) * b.h; j < al.size(); ++j) EXPECT_EQ(al[j], 0) << "padding byte " << j;
      }
    }
  }
  EXPECT_GE(regions, 15);  // of 7 alignments x 5 masks (18 when written): many corner pixels land off the frame
  const composite::VkMouthWarp& w = warp;
  const auto S = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  vk::Buffer in(ctx(), 1 << 16, S), out(ctx(), 1 << 16, S), alpha(ctx(), 1 << 16, S);
  vk::Recorder rec(ctx(), 0);
  const composite::MouthAlign a = composite::align_mouth({30, 20}, 10, 0, MouthFrame{}, 97, 83);
  for (composite::PixelBox bad : {composite::PixelBox{60, 0, 2, 1}, composite::PixelBox{0, 0, 0, 1},
                                  composite::PixelBox{-1, 0, 2, 2}, composite::PixelBox{0, 46, 2, 2}})
    EXPECT_THROW(w.record_paste_region(rec, in, 61, 47, in, in, out, alpha, a, bad), std::invalid_argument);
  EXPECT_NO_THROW(w.record_paste_region(rec, in, 61, 47, in, in, out, alpha, a, {60, 46, 1, 1}));
  rec.submit();
}
