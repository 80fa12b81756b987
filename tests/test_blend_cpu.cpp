// Tests of the CPU overlap blending (src/detail/blend.h): weights w(x) w(y),
// w = 1,2,3,3,2,1; out = (sum w v + W/2) / W in integers; alpha and uncovered
// pixels from the input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/image.h"
#include "detail/blend.h"
#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

using namespace im;

namespace {

struct MemDb {
  int w, h;
  std::vector<uint8_t> rgba;
  int count() const { return int(rgba.size() / (size_t(w) * h * 4)); }
  MouthDbView view() const { return {w, h, count(), rgba.data()}; }
};

Rgba8Image random_image(int w, int h, std::mt19937& rng) {
  Rgba8Image img(w, h);
  std::uniform_int_distribution<int> d(0, 255);
  for (auto& b : img.px) b = uint8_t(d(rng));
  return img;
}

// Independent computation straight from the definition: for each pixel, visit
// every NNF entry, weight min(i + 1, 6 - i) * min(j + 1, 6 - j), round the
// real mean half up (equal to the integer rule for integer sums).
Rgba8Image direct_blend(const Rgba8Image& input, const MouthDbView& db, const std::vector<NnfEntry>& nnf,
                        std::vector<uint8_t>& covered) {
  Rgba8Image out = input;
  covered.assign(size_t(input.width) * input.height, 0);
  for (int y = 0; y < input.height; ++y)
    for (int x = 0; x < input.width; ++x) {
      double s[3] = {0, 0, 0}, W = 0;
      for (const NnfEntry& e : nnf) {
        const int i = x - 3 * e.col, j = y - 3 * e.row;
        if (i < 0 || i >= 6 || j < 0 || j >= 6) continue;
        const double wt = double(std::min(i + 1, 6 - i) * std::min(j + 1, 6 - j));
        const uint8_t* v = db.image(e.image) + (size_t(3 * e.src_row + j) * db.width + 3 * e.src_col + i) * 4;
        for (int c = 0; c < 3; ++c) s[c] += wt * v[c];
        W += wt;
      }
      if (W == 0) continue;
      covered[size_t(y) * input.width + x] = 1;
      for (int c = 0; c < 3; ++c) out.at(x, y)[c] = uint8_t(std::floor(s[c] / W + 0.5));
    }
  return out;
}

// A random NNF over the given query patches: random image, source within the
// +-2 search window clipped to the grid.
std::vector<NnfEntry> random_nnf(const Grid& g, const std::vector<PatchPos>& q, int n_images, std::mt19937& rng) {
  std::vector<NnfEntry> nnf;
  std::uniform_int_distribution<int> di(0, n_images - 1), dd(-2, 2);
  for (const PatchPos& p : q) {
    NnfEntry e{};
    e.col = p.col;
    e.row = p.row;
    e.image = di(rng);
    e.src_col = std::clamp(p.col + dd(rng), 0, g.cols - 1);
    e.src_row = std::clamp(p.row + dd(rng), 0, g.rows - 1);
    e.cost = 0;
    nnf.push_back(e);
  }
  return nnf;
}

}  // namespace

TEST(BlendCpu, HandComputedTwoPatches) {
  // 10 x 7: grid 2 x 1 (patches cover x 0..8, y 0..5; column 9 and row 6 are uncovered).
  const int W = 10, H = 7;
  MemDb db{W, H, std::vector<uint8_t>(size_t(W) * H * 4 * 2)};
  for (int p = 0; p < W * H; ++p) {
    uint8_t* a = db.rgba.data() + size_t(p) * 4;
    uint8_t* b = db.rgba.data() + size_t(W * H + p) * 4;
    a[0] = 10, a[1] = 20, a[2] = 30, a[3] = 255;
    b[0] = 200, b[1] = 100, b[2] = 0, b[3] = 255;
  }
  Rgba8Image in(W, H);
  for (int p = 0; p < W * H; ++p) {
    in.px[size_t(p) * 4 + 0] = 1;
    in.px[size_t(p) * 4 + 1] = 2;
    in.px[size_t(p) * 4 + 2] = 3;
    in.px[size_t(p) * 4 + 3] = 77;
  }
  std::vector<NnfEntry> nnf = {{0, 0, 0, 0, 0, 0}, {1, 0, 1, 1, 0, 0}};
  std::vector<uint8_t> cov;
  Rgba8Image out = blend_patches_cpu(in, db.view(), nnf, &cov);
  auto px = [&](int x, int y) {
    const uint8_t* p = out.at(x, y);
    return std::vector<int>{p[0], p[1], p[2], p[3]};
  };
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 3; ++x) EXPECT_EQ(px(x, y), (std::vector<int>{10, 20, 30, 77})) << x << "," << y;
    // x = 3: weights 3 (patch 0, i = 3) and 1 (patch 1, i = 0), times w(y):
    // R (3*10 + 200 + 2) / 4 = 58, G (60 + 100 + 2) / 4 = 40 (40.5 floored), B 92 / 4 = 23.
    EXPECT_EQ(px(3, y), (std::vector<int>{58, 40, 23, 77})) << y;
    // x = 4: weights 2 and 2: R (20 + 400 + 2) / 4 = 105, G 242 / 4 = 60, B 62 / 4 = 15.
    EXPECT_EQ(px(4, y), (std::vector<int>{105, 60, 15, 77})) << y;
    // x = 5: weights 1 and 3: R (10 + 600 + 2) / 4 = 153, G 322 / 4 = 80, B 32 / 4 = 8.
    EXPECT_EQ(px(5, y), (std::vector<int>{153, 80, 8, 77})) << y;
    for (int x = 6; x < 9; ++x) EXPECT_EQ(px(x, y), (std::vector<int>{200, 100, 0, 77})) << x << "," << y;
    EXPECT_EQ(px(9, y), (std::vector<int>{1, 2, 3, 77}));
  }
  for (int x = 0; x < W; ++x) EXPECT_EQ(px(x, 6), (std::vector<int>{1, 2, 3, 77}));
  ASSERT_EQ(cov.size(), size_t(W * H));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) EXPECT_EQ(cov[size_t(y) * W + x], (x < 9 && y < 6) ? 1 : 0) << x << "," << y;
}

TEST(BlendCpu, HandComputedRounding) {
  // One patch alone: W = w(x) w(y) and every pixel is the source pixel itself
  // (sum = W v, (W v + W/2) / W = v), whatever the weight.
  const int W = 6, H = 6;
  std::mt19937 rng(7);
  Rgba8Image src = random_image(W, H, rng);
  MemDb db{W, H, src.px};
  Rgba8Image in = random_image(W, H, rng);
  Rgba8Image out = blend_patches_cpu(in, db.view(), {{0, 0, 0, 0, 0, 0}});
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(out.at(x, y)[c], src.at(x, y)[c]);
      EXPECT_EQ(out.at(x, y)[3], in.at(x, y)[3]);
    }
  // Two patches of values 0 and 1 overlapping with equal weights: 1/2 rounds up.
  const int W2 = 9;
  MemDb db2{W2, H, std::vector<uint8_t>(size_t(W2) * H * 4 * 2, 0)};
  for (int p = 0; p < W2 * H; ++p)
    for (int c = 0; c < 3; ++c) db2.rgba[size_t(W2 * H + p) * 4 + c] = 1;
  Rgba8Image in2(W2, H);
  Rgba8Image out2 = blend_patches_cpu(in2, db2.view(), {{0, 0, 0, 0, 0, 0}, {1, 0, 1, 1, 0, 0}});
  EXPECT_EQ(out2.at(3, 0)[0], 0);  // (0*3 + 1*1 + 2) / 4 = 0
  EXPECT_EQ(out2.at(4, 0)[0], 1);  // (0*2 + 1*2 + 2) / 4 = 1 (0.5 rounds up)
  EXPECT_EQ(out2.at(5, 0)[0], 1);  // (0*1 + 1*3 + 2) / 4 = 1
}

TEST(BlendCpu, UncoveredPixelsKeepInputExactly) {
  const int W = 241, H = 201;
  std::mt19937 rng(12345);
  MemDb db{W, H, {}};
  for (int i = 0; i < 3; ++i) {
    Rgba8Image im = random_image(W, H, rng);
    db.rgba.insert(db.rgba.end(), im.px.begin(), im.px.end());
  }
  Rgba8Image in = random_image(W, H, rng);
  // An elliptic mouth mask.
  std::vector<uint8_t> mask(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double u = (x - 120.0) / 75.0, v = (y - 100.0) / 35.0;
      if (u * u + v * v <= 1.0) mask[size_t(y) * W + x] = 255;
    }
  const Grid g = Grid::for_size(W, H);
  const std::vector<PatchPos> q = searched_patches(g, mask.data());
  ASSERT_FALSE(q.empty());
  const std::vector<NnfEntry> nnf = random_nnf(g, q, db.count(), rng);
  std::vector<uint8_t> cov;
  const Rgba8Image out = blend_patches_cpu(in, db.view(), nnf, &cov);
  // The covered set is exactly the union of the searched patches.
  std::vector<uint8_t> uni(size_t(W) * H, 0);
  for (const PatchPos& p : q)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) uni[size_t(3 * p.row + j) * W + 3 * p.col + i] = 1;
  EXPECT_EQ(cov, uni);
  size_t uncovered = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      for (int c = 0; c < 3; ++c)
        if (!cov[size_t(y) * W + x]) {
          ASSERT_EQ(out.at(x, y)[c], in.at(x, y)[c]) << x << "," << y;
        }
      ASSERT_EQ(out.at(x, y)[3], in.at(x, y)[3]);
      uncovered += !cov[size_t(y) * W + x];
    }
  EXPECT_GT(uncovered, size_t(W * H / 2));
  // No patches at all: the input, and nothing covered.
  std::vector<uint8_t> cov0;
  const Rgba8Image out0 = blend_patches_cpu(in, db.view(), {}, &cov0);
  EXPECT_EQ(out0.px, in.px);
  EXPECT_EQ(cov0, std::vector<uint8_t>(size_t(W) * H, 0));
}

TEST(BlendCpu, RandomMatchesDirectComputation) {
  const int W = 61, H = 47;
  std::mt19937 rng(20240611);
  MemDb db{W, H, {}};
  for (int i = 0; i < 5; ++i) {
    Rgba8Image im = random_image(W, H, rng);
    db.rgba.insert(db.rgba.end(), im.px.begin(), im.px.end());
  }
  const Rgba8Image in = random_image(W, H, rng);
  const Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> q;
  std::bernoulli_distribution coin(0.6);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (coin(rng)) q.push_back({c, r});
  const std::vector<NnfEntry> nnf = random_nnf(g, q, db.count(), rng);
  std::vector<uint8_t> cov, cov_ref;
  const Rgba8Image out = blend_patches_cpu(in, db.view(), nnf, &cov);
  const Rgba8Image ref = direct_blend(in, db.view(), nnf, cov_ref);
  EXPECT_EQ(cov, cov_ref);
  EXPECT_EQ(out.px, ref.px);
}

TEST(BlendCpu, AwkwardSize37x29) {
  // cols = 11 (x 0..35 covered, x = 36 not), rows = 8 (y 0..26 covered, 27..28 not).
  const int W = 37, H = 29;
  const Grid g = Grid::for_size(W, H);
  ASSERT_EQ(g.cols, 11);
  ASSERT_EQ(g.rows, 8);
  std::mt19937 rng(99);
  MemDb db{W, H, {}};
  for (int i = 0; i < 2; ++i) {
    Rgba8Image im = random_image(W, H, rng);
    db.rgba.insert(db.rgba.end(), im.px.begin(), im.px.end());
  }
  const Rgba8Image in = random_image(W, H, rng);
  std::vector<PatchPos> q;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) q.push_back({c, r});
  const std::vector<NnfEntry> nnf = random_nnf(g, q, db.count(), rng);
  std::vector<uint8_t> cov, cov_ref;
  const Rgba8Image out = blend_patches_cpu(in, db.view(), nnf, &cov);
  const Rgba8Image ref = direct_blend(in, db.view(), nnf, cov_ref);
  EXPECT_EQ(out.px, ref.px);
  EXPECT_EQ(cov, cov_ref);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool inside = x < 36 && y < 27;
      EXPECT_EQ(cov[size_t(y) * W + x], inside ? 1 : 0) << x << "," << y;
      if (!inside) {
        for (int c = 0; c < 4; ++c) EXPECT_EQ(out.at(x, y)[c], in.at(x, y)[c]);
      }
    }
}

TEST(BlendCpu, RejectsBadEntries) {
  const int W = 12, H = 12;
  MemDb db{W, H, std::vector<uint8_t>(size_t(W) * H * 4, 0)};
  Rgba8Image in(W, H);
  EXPECT_THROW(blend_patches_cpu(in, db.view(), {{0, 0, 1, 0, 0, 0}}), std::invalid_argument);  // image 1 of 1
  EXPECT_THROW(blend_patches_cpu(in, db.view(), {{3, 0, 0, 0, 0, 0}}), std::invalid_argument);  // col 3 of 3
  EXPECT_THROW(blend_patches_cpu(in, db.view(), {{0, 0, 0, 0, -1, 0}}), std::invalid_argument);
  Rgba8Image small(W - 1, H);
  EXPECT_THROW(blend_patches_cpu(small, db.view(), {{0, 0, 0, 0, 0, 0}}), std::invalid_argument);
}
