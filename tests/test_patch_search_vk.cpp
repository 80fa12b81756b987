// The Vulkan patch search and blending against the CPU references, at
// awkward and full sizes, with ties; validation layer on (VkTest).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "detail/blend.h"
#include "detail/patch_search.h"
#include "detail/patch_search_vk.h"
#include "test_support.h"

namespace im {
namespace {

using test::ctx;

using test::all_patches;
using test::noise;

void expect_same(const std::vector<NnfEntry>& got, const std::vector<NnfEntry>& want) {
  ASSERT_EQ(got.size(), want.size());
  int bad = 0;
  for (size_t i = 0; i < got.size(); ++i)
    if (!(got[i] == want[i]) && bad++ < 5)
      ADD_FAILURE() << "query (" << want[i].col << "," << want[i].row << "): got image " << got[i].image << " ("
                    << got[i].src_col << "," << got[i].src_row << ") cost " << got[i].cost << ", want image "
                    << want[i].image << " (" << want[i].src_col << "," << want[i].src_row << ") cost "
                    << want[i].cost;
  EXPECT_EQ(bad, 0);
}

class VkPatchSearchTest : public test::VkTest {};

TEST_F(VkPatchSearchTest, RandomAwkwardSizeAllPatchesEqualsNaive) {
  const int W = 37, H = 29, N = 13;
  auto db = noise(size_t(N) * W * H * 4, 1);
  auto q = noise(size_t(W) * H * 4, 2);
  MouthDbView v{W, H, N, db.data()};
  auto queries = all_patches(Grid::for_size(W, H));
  for (int ips : {1, 4, 16}) {
    VkPatchSearch s(ctx(), v, ips);
    expect_same(s.search(q.data(), queries), patch_search_naive(v, q.data(), queries));
  }
}

// A database delivered in batches gives the same answers as one given
// whole; batches out of order, of another size or too few are refused.
TEST_F(VkPatchSearchTest, StreamedInBatchesEqualsWhole) {
  const int W = 37, H = 29, N = 23;
  auto db = noise(size_t(N) * W * H * 4, 5);
  auto q = noise(size_t(W) * H * 4, 6);
  MouthDbView v{W, H, N, db.data()};
  auto queries = all_patches(Grid::for_size(W, H));
  VkPatchSearch whole(ctx(), v, 4);
  VkPatchSearch streamed(ctx(), W, H, N, [&](const VkPatchSearch::ImageSink& sink) {
    for (int first = 0; first < N; first += 5) sink(first, MouthDbView{W, H, std::min(5, N - first), v.image(first)});
  }, 4);
  expect_same(streamed.search(q.data(), queries), whole.search(q.data(), queries));
  EXPECT_THROW(VkPatchSearch(ctx(), W, H, N, [&](const VkPatchSearch::ImageSink& sink) { sink(3, v); }),
               std::invalid_argument);
  EXPECT_THROW(VkPatchSearch(ctx(), W, H, N, [&](const VkPatchSearch::ImageSink& sink) {
                 sink(0, MouthDbView{W, H, N - 1, v.rgba});
               }),
               std::invalid_argument);
  EXPECT_THROW(VkPatchSearch(ctx(), W, H, N, [&](const VkPatchSearch::ImageSink& sink) {
                 sink(0, MouthDbView{W + 1, H, N, v.rgba});
               }),
               std::invalid_argument);
}

TEST_F(VkPatchSearchTest, ImagesNarrowerThanARun) {
  // Grids narrower than one run of query patches (and a single patch).
  for (auto [W, H, N] : {std::tuple{6, 6, 3}, std::tuple{8, 7, 5}, std::tuple{20, 11, 7}, std::tuple{29, 200, 4}}) {
    auto db = noise(size_t(N) * W * H * 4, 3 + W);
    auto q = noise(size_t(W) * H * 4, 4 + W);
    MouthDbView v{W, H, N, db.data()};
    auto queries = all_patches(Grid::for_size(W, H));
    VkPatchSearch s(ctx(), v, 2);
    expect_same(s.search(q.data(), queries), patch_search_naive(v, q.data(), queries));
  }
}

TEST_F(VkPatchSearchTest, TiesGoToLowestImageRowCol) {
  // Database of flat colours and duplicates: many exact ties, including cost 0.
  const int W = 44, H = 23, N = 9;
  std::vector<uint8_t> db(size_t(N) * W * H * 4);
  auto base = noise(size_t(W) * H * 4, 7);
  for (int i = 0; i < N; ++i) {
    uint8_t* im = db.data() + size_t(i) * W * H * 4;
    if (i % 3 == 0) std::memset(im, 90, size_t(W) * H * 4);    // flat: every position ties
    else std::memcpy(im, base.data(), base.size());            // duplicates of one image
  }
  MouthDbView v{W, H, N, db.data()};
  auto queries = all_patches(Grid::for_size(W, H));
  VkPatchSearch s(ctx(), v, 2);
  auto flat = std::vector<uint8_t>(size_t(W) * H * 4, 90);
  auto a = s.search(flat.data(), queries);
  expect_same(a, patch_search_naive(v, flat.data(), queries));
  for (const NnfEntry& e : a) {  // cost 0 at image 0, the lowest valid row and col of the window
    EXPECT_EQ(e.cost, 0u);
    EXPECT_EQ(e.image, 0);
    EXPECT_EQ(e.src_row, std::max(0, e.row - 2));
    EXPECT_EQ(e.src_col, std::max(0, e.col - 2));
  }
  auto b = s.search(base.data(), queries);  // the query is database images 1, 2, 4, ...
  expect_same(b, patch_search_naive(v, base.data(), queries));
  for (const NnfEntry& e : b) EXPECT_EQ(e.cost, 0u);
}

TEST_F(VkPatchSearchTest, StructuredGradientsAndDuplicateQueries) {
  const int W = 61, H = 47, N = 21;
  std::vector<uint8_t> db(size_t(N) * W * H * 4);
  for (int i = 0; i < N; ++i)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        uint8_t* p = db.data() + ((size_t(i) * H + y) * W + x) * 4;
        p[0] = uint8_t(x * 4 + i);
        p[1] = uint8_t(y * 5 + 3 * i);
        p[2] = uint8_t((x + y) * (i % 4));
        p[3] = uint8_t(i * 17);
      }
  std::vector<uint8_t> q(db.begin() + size_t(5) * W * H * 4, db.begin() + size_t(6) * W * H * 4);
  for (size_t k = 0; k < q.size(); k += 4) q[k] = uint8_t(q[k] + 3);
  MouthDbView v{W, H, N, db.data()};
  Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> queries = {{0, 0}, {g.cols - 1, g.rows - 1}, {5, 5}, {5, 5}, {g.cols - 1, 0}, {0, g.rows - 1},
                                   {6, 5}, {7, 5}, {9, 5}, {1, 3}};
  VkPatchSearch s(ctx(), v, 3);
  expect_same(s.search(q.data(), queries), patch_search_naive(v, q.data(), queries));
}

TEST_F(VkPatchSearchTest, FullSize2213EqualsCpuReference) {
  const int W = 241, H = 201, N = 2213;
  auto db = noise(size_t(N) * W * H * 4, 11);
  // Duplicate some images so ties across images happen at full size.
  for (int i : {100, 1500, 2212}) std::memcpy(db.data() + size_t(i) * W * H * 4, db.data() + size_t(40) * W * H * 4, size_t(W) * H * 4);
  std::vector<uint8_t> q(db.begin() + size_t(40) * W * H * 4, db.begin() + size_t(41) * W * H * 4);
  auto nq = noise(size_t(W) * H * 4, 12);
  for (size_t k = 0; k < q.size() / 2; ++k) q[k] = nq[k];  // top half noise, bottom half = image 40 exactly
  MouthDbView v{W, H, N, db.data()};
  Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> queries;
  for (int r = 0; r < g.rows; r += 3)
    for (int c = (r % 2); c < g.cols; c += 4) queries.push_back({c, r});
  VkPatchSearch s(ctx(), v);
  auto got = s.search(q.data(), queries);
  CpuPatchSearch cpu(v);
  expect_same(got, cpu.search(q.data(), queries));
  // And the plain definition on a subset (it is slow).
  std::vector<PatchPos> few(queries.begin(), queries.begin() + 12);
  few.push_back({g.cols - 1, g.rows - 1});
  auto got_few = s.search(q.data(), few);
  expect_same(got_few, patch_search_naive(v, q.data(), few));
  int zero = 0;
  for (const NnfEntry& e : got)
    if (e.row >= g.rows / 2 + 2) {
      EXPECT_EQ(e.cost, 0u);
      EXPECT_EQ(e.image, 40);  // lowest of the four identical images
      ++zero;
    }
  EXPECT_GT(zero, 50);
}

TEST_F(VkPatchSearchTest, N4096SpansSeveralChunks) {
  const int W = 241, H = 201, N = 4096;  // 794 MB of RGBA8: over one texel-buffer view on lavapipe
  auto db = noise(size_t(N) * W * H * 4, 21);
  auto q = noise(size_t(W) * H * 4, 22);
  std::memcpy(db.data() + size_t(4000) * W * H * 4, q.data(), q.size());  // exact match far in the last chunk
  MouthDbView v{W, H, N, db.data()};
  Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> queries = {{0, 0}, {40, 30}, {41, 30}, {g.cols - 1, g.rows - 1}, {77, 2}};
  // Delivered in batches of 37 images (as a streamed database is), so
  // batches straddle the chunk boundary.
  VkPatchSearch s(ctx(), W, H, N, [&](const VkPatchSearch::ImageSink& sink) {
    for (int first = 0; first < N; first += 37)
      sink(first, MouthDbView{W, H, std::min(37, N - first), v.image(first)});
  });
  if (ctx().props().limits.maxTexelBufferElements < size_t(N) * W * H) {
    EXPECT_GT(s.chunks(), 1);
  }
  auto got = s.search(q.data(), queries);
  CpuPatchSearch cpu(v);
  expect_same(got, cpu.search(q.data(), queries));
  for (const NnfEntry& e : got) {
    EXPECT_EQ(e.image, 4000);
    EXPECT_EQ(e.cost, 0u);
    EXPECT_EQ(e.src_col, e.col);
    EXPECT_EQ(e.src_row, e.row);
  }
}

TEST_F(VkPatchSearchTest, BlendEqualsCpuReference) {
  for (auto [W, H, N] : {std::tuple{37, 29, 5}, std::tuple{241, 201, 40}}) {
    auto db = noise(size_t(N) * W * H * 4, 31 + W);
    auto qv = noise(size_t(W) * H * 4, 32 + W);
    Rgba8Image input(W, H);
    input.px = qv;
    MouthDbView v{W, H, N, db.data()};
    Grid g = Grid::for_size(W, H);
    // A mask blob: searched patches are those touching it.
    std::vector<uint8_t> mask = test::ellipse_mask(W, H, W * 0.45, H * 0.5, W * 0.3, H * 0.25);
    auto queries = searched_patches(g, mask.data());
    ASSERT_FALSE(queries.empty());
    VkPatchSearch s(ctx(), v);
    auto nnf = s.search(input.px.data(), queries);
    std::vector<uint8_t> cov_gpu, cov_cpu;
    Rgba8Image a = s.blend(input, nnf, &cov_gpu);
    Rgba8Image b = blend_patches_cpu(input, v, nnf, &cov_cpu);
    EXPECT_EQ(cov_gpu, cov_cpu);
    ASSERT_EQ(a.px.size(), b.px.size());
    int maxd = 0;
    for (size_t i = 0; i < a.px.size(); ++i) maxd = std::max(maxd, std::abs(int(a.px[i]) - int(b.px[i])));
    EXPECT_LE(maxd, 1) << W << "x" << H;
    EXPECT_TRUE(a.px == b.px) << "integer blending should be bit-equal";
    for (size_t i = 0; i < cov_gpu.size(); ++i)
      if (!cov_gpu[i]) {
        ASSERT_EQ(std::memcmp(a.px.data() + 4 * i, input.px.data() + 4 * i, 4), 0);
      }
  }
}

TEST_F(VkPatchSearchTest, ShiftedBlendEqualsCpuReferenceAndTakesTheQuerysColour) {
  for (auto [W, H, N] : {std::tuple{37, 29, 5}, std::tuple{97, 61, 9}, std::tuple{241, 201, 40}}) {
    auto db = noise(size_t(N) * W * H * 4, 41 + W);
    Rgba8Image input(W, H);
    input.px = noise(size_t(W) * H * 4, 42 + W);
    for (size_t i = 0; i < input.px.size(); i += 4) input.px[i] = uint8_t(input.px[i] / 4 + 180);  // a red query
    MouthDbView v{W, H, N, db.data()};
    Grid g = Grid::for_size(W, H);
    std::vector<uint8_t> mask = test::ellipse_mask(W, H, W * 0.45, H * 0.5, W * 0.3, H * 0.25);
    auto queries = searched_patches(g, mask.data());
    VkPatchSearch s(ctx(), v);
    auto nnf = s.search(input.px.data(), queries);
    std::vector<uint8_t> cov_gpu, cov_cpu;
    const Rgba8Image a = s.blend(input, nnf, &cov_gpu, nullptr, true);
    const Rgba8Image b = blend_patches_cpu(input, v, nnf, &cov_cpu, true);
    EXPECT_EQ(cov_gpu, cov_cpu);
    EXPECT_TRUE(a.px == b.px) << W << "x" << H << ": integer blending should be bit-equal";
    // The database is grey noise, the query red: shifted patches carry the red.
    const Rgba8Image plain = blend_patches_cpu(input, v, nnf, nullptr, false);
    double red_shift = 0, red_plain = 0, red_in = 0;
    int n = 0;
    for (size_t i = 0; i < cov_cpu.size(); ++i)
      if (cov_cpu[i]) red_shift += b.px[4 * i], red_plain += plain.px[4 * i], red_in += input.px[4 * i], ++n;
    ASSERT_GT(n, 0);
    // (Not exactly the query's: a patch's shift is its mean's, clamped at 255.)
    EXPECT_GT(std::fabs(red_plain - red_in) / n, 20.0) << W << "x" << H;
    EXPECT_LT(std::fabs(red_shift - red_in), 0.25 * std::fabs(red_plain - red_in)) << W << "x" << H;
  }
}

}  // namespace
}  // namespace im

namespace im {
namespace {

// The search in a colour-normalised space (issue 14, mean_removed_search):
// the naive loops, the multi-threaded CPU search and the Vulkan kernel agree
// bit for bit (ties included), at an awkward size with every patch, and at
// the full 241 x 201 frame. A database image that is the query plus a
// constant colour is a perfect match (cost 0) there, where the plain SSD
// prefers the query's noisy twin.
std::vector<uint8_t> offset_copy(const std::vector<uint8_t>& img, int dr, int dg, int db) {
  std::vector<uint8_t> o = img;
  for (size_t i = 0; i < o.size(); i += 4) {
    const int d[3] = {dr, dg, db};
    for (int c = 0; c < 3; ++c) o[i + c] = uint8_t(std::clamp(int(o[i + c]) + d[c], 0, 255));
  }
  return o;
}

TEST(MeanRemovedSearch, ThreadedEqualsNaiveAndFindsAColourShiftedCopy) {
  const int W = 47, H = 38, N = 9;
  auto q = noise(size_t(W) * H * 4, 31);
  for (size_t i = 0; i < q.size(); ++i) q[i] = uint8_t(40 + q[i] % 160);  // room for an offset
  auto db = noise(size_t(N) * W * H * 4, 32);
  const size_t img = size_t(W) * H * 4;
  const auto shifted = offset_copy(q, 30, -25, 12);
  std::copy(shifted.begin(), shifted.end(), db.begin() + std::ptrdiff_t(5 * img));  // image 5: q + colour
  std::copy(shifted.begin(), shifted.end(), db.begin() + std::ptrdiff_t(7 * img));  // image 7: the same (a tie)
  const auto jitter = noise(img, 33);
  for (size_t i = 0; i < img; ++i) db[2 * img + i] = uint8_t(int(q[i]) + int(jitter[i] % 7) - 3);  // image 2: q + noise
  MouthDbView v{W, H, N, db.data()};
  const auto queries = all_patches(Grid::for_size(W, H));
  const auto want = patch_search_mean_removed_naive(v, q.data(), queries);
  for (int threads : {1, 2, 3}) expect_same(patch_search_mean_removed(v, q.data(), queries, threads), want);
  for (const NnfEntry& e : want) {
    EXPECT_EQ(e.cost, 0u);
    EXPECT_EQ(e.image, 5);
    EXPECT_EQ(e.src_col, e.col);
    EXPECT_EQ(e.src_row, e.row);
  }
  // The definition, checked on one candidate against a hand computation:
  // cost = 36 |(q - mean q) - (d - mean d)|^2.
  const NnfEntry& e = want[7];
  double sq[3] = {0, 0, 0}, sd[3] = {0, 0, 0};
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 6; ++x)
      for (int c = 0; c < 3; ++c) {
        sq[c] += q[(size_t(3 * e.row + y) * W + 3 * e.col + x) * 4 + c];
        sd[c] += db[(size_t(3 * e.row + y) * W + 3 * e.col + x) * 4 + c];  // image 0
      }
  double ssd = 0;
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 6; ++x)
      for (int c = 0; c < 3; ++c) {
        const double a = q[(size_t(3 * e.row + y) * W + 3 * e.col + x) * 4 + c] - sq[c] / 36;
        const double b = db[(size_t(3 * e.row + y) * W + 3 * e.col + x) * 4 + c] - sd[c] / 36;
        ssd += (a - b) * (a - b);
      }
  EXPECT_NEAR(double(mean_removed_cost(q.data(), db.data(), W, 3 * e.col, 3 * e.row, 3 * e.col, 3 * e.row)), 36 * ssd,
              1e-6 * 36 * ssd);
  // The plain SSD prefers the noisy twin to the colour-shifted copy.
  for (const NnfEntry& p : patch_search_naive(v, q.data(), queries)) EXPECT_EQ(p.image, 2);
}

TEST_F(VkPatchSearchTest, MeanRemovedEqualsCpuAtAwkwardAndFullSize) {
  {
    const int W = 37, H = 29, N = 13;
    auto db = noise(size_t(N) * W * H * 4, 41);
    auto q = noise(size_t(W) * H * 4, 42);
    // Flat and near-flat images: many exact ties (every flat patch has cost
    // 36 |q - mean q|^2 against any flat candidate).
    for (int i : {3, 4}) std::fill_n(db.begin() + std::ptrdiff_t(size_t(i) * W * H * 4), size_t(W) * H * 4, uint8_t(i * 50));
    MouthDbView v{W, H, N, db.data()};
    const auto queries = all_patches(Grid::for_size(W, H));
    for (int ips : {1, 4}) {
      VkPatchSearch s(ctx(), v, ips);
      s.set_mean_removed(true);
      expect_same(s.search(q.data(), queries), patch_search_mean_removed_naive(v, q.data(), queries));
      s.set_mean_removed(false);  // and back to the plain SSD
      expect_same(s.search(q.data(), queries), patch_search_naive(v, q.data(), queries));
    }
  }
  const int W = 241, H = 201, N = 300;
  auto db = noise(size_t(N) * W * H * 4, 43);
  auto q = noise(size_t(W) * H * 4, 44);
  for (size_t i = 0; i < q.size(); ++i) q[i] = uint8_t(30 + q[i] % 190);
  const auto shifted = offset_copy(q, -20, 15, 25);
  std::copy(shifted.begin() + std::ptrdiff_t(shifted.size() / 2), shifted.end(),
            db.begin() + std::ptrdiff_t(size_t(250) * W * H * 4 + shifted.size() / 2));  // bottom half of image 250
  MouthDbView v{W, H, N, db.data()};
  Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> queries;
  for (int r = 0; r < g.rows; r += 2)
    for (int c = (r % 3); c < g.cols; c += 3) queries.push_back({c, r});
  VkPatchSearch s(ctx(), v);
  s.set_mean_removed(true);
  const auto got = s.search(q.data(), queries);
  expect_same(got, patch_search_mean_removed(v, q.data(), queries));
  int zero = 0;
  for (const NnfEntry& e : got)
    if (e.row >= g.rows / 2 + 2) {
      EXPECT_EQ(e.cost, 0u);
      EXPECT_EQ(e.image, 250);
      ++zero;
    }
  EXPECT_GT(zero, 100);
}

}  // namespace
}  // namespace im
