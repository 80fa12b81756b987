// The fast CPU patch search (CpuPatchSearch) against the naive ground truth
// (patch_search_naive): equal bit for bit, ties included, on every vector path
// this CPU has (forced with IM_PATCH_SEARCH_ISA), with 1 and 3 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/grid.h"
#include "detail/patch_search.h"
#include "mouthdb/mouth_db.h"
#include "test_support.h"

namespace im {
namespace {

using test::Images;

void fill_random(uint8_t* p, size_t bytes, uint32_t seed) {
  std::mt19937 rng(seed);
  for (size_t k = 0; k < bytes; k += 4) {
    const uint32_t v = rng();
    for (size_t j = 0; j < 4 && k + j < bytes; ++j) p[k + j] = uint8_t(v >> (8 * j));
  }
}

std::vector<uint8_t> random_image(int w, int h, uint32_t seed) {
  std::vector<uint8_t> img(size_t(w) * h * 4);
  fill_random(img.data(), img.size(), seed);
  return img;
}

std::vector<PatchPos> all_queries(const Grid& g) { return test::all_patches(g); }

// The four corners, the cells next to them, the middle of each border, the centre.
std::vector<PatchPos> border_queries(const Grid& g) {
  std::vector<PatchPos> q;
  const int cs[] = {0, 1, 2, g.cols / 2, g.cols - 3, g.cols - 2, g.cols - 1};
  const int rs[] = {0, 1, 2, g.rows / 2, g.rows - 3, g.rows - 2, g.rows - 1};
  for (int r : rs)
    for (int c : cs)
      if (c >= 0 && r >= 0 && c < g.cols && r < g.rows) q.push_back({c, r});
  return q;
}

std::vector<PatchPos> random_queries(const Grid& g, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<PatchPos> q;
  for (int k = 0; k < n; ++k) q.push_back({int(rng() % uint32_t(g.cols)), int(rng() % uint32_t(g.rows))});
  return q;
}

// The vector paths to force; one the CPU lacks falls back to a lower one.
const char* const kIsas[] = {"scalar", "avx2", "avxvnni", "avx512vnni"};

struct ScopedIsa {
  explicit ScopedIsa(const char* isa) { setenv("IM_PATCH_SEARCH_ISA", isa, 1); }
  ~ScopedIsa() { unsetenv("IM_PATCH_SEARCH_ISA"); }
};

void expect_same(const std::vector<NnfEntry>& want, const std::vector<NnfEntry>& got, const std::string& what) {
  test::expect_same_nnf(want, got, what);
}

// Naive once; fast for every path and thread count; all must equal naive.
std::vector<NnfEntry> check_all(const MouthDbView& db, const uint8_t* query, const std::vector<PatchPos>& queries,
                                const std::string& what, std::initializer_list<int> threads = {1, 3}) {
  const std::vector<NnfEntry> want = patch_search_naive(db, query, queries);
  for (const char* isa : kIsas) {
    ScopedIsa scoped(isa);
    for (int t : threads) {
      const CpuPatchSearch fast(db, t);
      EXPECT_EQ(fast.width(), db.width);
      EXPECT_EQ(fast.height(), db.height);
      EXPECT_EQ(fast.count(), db.count);
      expect_same(want, fast.search(query, queries), what + " isa=" + isa + " threads=" + std::to_string(t));
    }
  }
  return want;
}

TEST(PatchSearchCpu, GridSizes) {
  EXPECT_EQ(Grid::for_size(241, 201).cols, 79);
  EXPECT_EQ(Grid::for_size(241, 201).rows, 66);
  EXPECT_EQ(Grid::for_size(37, 29).cols, 11);
  EXPECT_EQ(Grid::for_size(37, 29).rows, 8);
}

TEST(PatchSearchCpu, NaiveMatchesHandComputedCosts) {
  // 9 x 6: a grid of 2 x 1 patches. Query: flat (10, 20, 30), alpha 255.
  Images db(9, 6, 2);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 9; ++x) {
      uint8_t* a = db.px(0, x, y);
      a[0] = 13, a[1] = 20, a[2] = 30, a[3] = 0;  // dR = 3 everywhere: cost 36 * 9 = 324
      uint8_t* b = db.px(1, x, y);
      b[0] = 10, b[1] = 20, b[2] = x < 3 ? 32 : 30, b[3] = 77;  // patch 1 exact, patch 0: 18 px dB = 2 -> 72
    }
  std::vector<uint8_t> q(9 * 6 * 4);
  for (size_t p = 0; p < q.size(); p += 4) q[p] = 10, q[p + 1] = 20, q[p + 2] = 30, q[p + 3] = 255;
  const auto nnf = patch_search_naive(db.view(), q.data(), {{0, 0}, {1, 0}});
  ASSERT_EQ(nnf.size(), 2u);
  EXPECT_EQ(nnf[0], (NnfEntry{0, 0, 1, 1, 0, 0}));
  EXPECT_EQ(nnf[1], (NnfEntry{1, 0, 1, 1, 0, 0}));
  const auto one = patch_search_naive({9, 6, 1, db.rgba.data()}, q.data(), {{1, 0}});
  EXPECT_EQ(one[0], (NnfEntry{1, 0, 0, 0, 0, 324}));  // both positions cost 324: lowest col
  Images only1(9, 6, 1);
  std::copy(db.image(1), db.image(1) + db.bytes(), only1.image(0));
  const auto b = patch_search_naive(only1.view(), q.data(), {{0, 0}});
  EXPECT_EQ(b[0], (NnfEntry{0, 0, 0, 1, 0, 0}));
  check_all(db.view(), q.data(), {{0, 0}, {1, 0}}, "hand");
}

TEST(PatchSearchCpu, MaximumCost) {
  Images db(12, 12, 3);  // all black, alpha 0
  std::vector<uint8_t> q(12 * 12 * 4, 255);
  const auto nnf = check_all(db.view(), q.data(), all_queries(Grid::for_size(12, 12)), "max");
  for (const NnfEntry& e : nnf) {
    EXPECT_EQ(e.cost, 7022700u);
    EXPECT_EQ(e.image, 0);
    EXPECT_EQ(e.src_col, std::max(0, e.col - 2));
    EXPECT_EQ(e.src_row, std::max(0, e.row - 2));
  }
}

TEST(PatchSearchCpu, Random37x29N13AllQueries) {
  Images db(37, 29, 13);
  fill_random(db.rgba.data(), db.rgba.size(), 1);
  const auto q = random_image(37, 29, 2);
  check_all(db.view(), q.data(), all_queries(Grid::for_size(37, 29)), "37x29 N=13");
}

TEST(PatchSearchCpu, Random241x201N67) {
  Images db(241, 201, 67);
  fill_random(db.rgba.data(), db.rgba.size(), 3);
  const auto q = random_image(241, 201, 4);
  const Grid g = Grid::for_size(241, 201);
  std::vector<PatchPos> qs = border_queries(g);
  const auto more = random_queries(g, 60, 5);
  qs.insert(qs.end(), more.begin(), more.end());
  check_all(db.view(), q.data(), qs, "241x201 N=67");
}

TEST(PatchSearchCpu, AwkwardSizesAndCounts) {
  struct Case {
    int w, h, n;
  };
  const Case cases[] = {{6, 6, 1},   {6, 6, 17},  {7, 8, 2},   {8, 6, 16},   {9, 9, 15},  {11, 7, 31},
                        {12, 11, 33}, {14, 20, 5}, {20, 14, 48}, {23, 9, 47}, {40, 6, 3}, {6, 40, 20}};
  uint32_t seed = 100;
  for (const Case& c : cases) {
    Images db(c.w, c.h, c.n);
    fill_random(db.rgba.data(), db.rgba.size(), seed++);
    const auto q = random_image(c.w, c.h, seed++);
    check_all(db.view(), q.data(), all_queries(Grid::for_size(c.w, c.h)),
              std::to_string(c.w) + "x" + std::to_string(c.h) + " N=" + std::to_string(c.n), {1, 2, 3});
  }
}

TEST(PatchSearchCpu, QueriesInAnyOrderWithRepeats) {
  Images db(37, 29, 21);
  fill_random(db.rgba.data(), db.rgba.size(), 7);
  const auto q = random_image(37, 29, 8);
  const Grid g = Grid::for_size(37, 29);
  std::vector<PatchPos> qs = random_queries(g, 50, 9);  // unsorted, with repeats
  qs.push_back({g.cols - 1, g.rows - 1});
  qs.push_back({0, 0});
  qs.push_back({g.cols - 1, g.rows - 1});
  check_all(db.view(), q.data(), qs, "unsorted");
}

TEST(PatchSearchCpu, StructuredGradientsAndFlatColours) {
  const int W = 37, H = 29, N = 40;
  Images db(W, H, N);
  for (int i = 0; i < N; ++i)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        uint8_t* p = db.px(i, x, y);
        switch (i % 4) {
          case 0:  // flat colours; several images share one (ties across images)
            p[0] = uint8_t(40 * (i % 3)), p[1] = 128, p[2] = uint8_t(255 - 40 * (i % 3));
            break;
          case 1:  // horizontal gradient: ties between rows
            p[0] = uint8_t(x * 7 + i), p[1] = uint8_t(x * 3), p[2] = 0;
            break;
          case 2:  // vertical gradient: ties between cols
            p[0] = uint8_t(y * 5), p[1] = uint8_t(200 - y * 2 - i), p[2] = uint8_t(y);
            break;
          default:  // diagonal ramp with saturation
            p[0] = uint8_t(std::min(255, (x + y) * 9)), p[1] = uint8_t(std::min(255, x * 11)), p[2] = 255;
        }
        p[3] = uint8_t(i * 13 + x);  // alpha must be ignored
      }
  const Grid g = Grid::for_size(W, H);
  // Queries: a flat colour present in the database, a gradient, and a ramp.
  std::vector<uint8_t> flat(size_t(W) * H * 4), grad(size_t(W) * H * 4), ramp(size_t(W) * H * 4);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      uint8_t* f = &flat[(size_t(y) * W + x) * 4];
      f[0] = 40, f[1] = 128, f[2] = 215, f[3] = 3;
      uint8_t* d = &grad[(size_t(y) * W + x) * 4];
      d[0] = uint8_t(x * 7 + 5), d[1] = uint8_t(x * 3), d[2] = 0, d[3] = 0;
      uint8_t* r = &ramp[(size_t(y) * W + x) * 4];
      r[0] = uint8_t(std::min(255, (x + y) * 9)), r[1] = uint8_t(std::min(255, x * 11)), r[2] = 250, r[3] = 9;
    }
  const auto qs = all_queries(g);
  const auto nf = check_all(db.view(), flat.data(), qs, "flat");
  for (const NnfEntry& e : nf) {  // exact colour first at image 4 (i % 4 == 0, i % 3 == 1); lowest row, col
    EXPECT_EQ(e.cost, 0u);
    EXPECT_EQ(e.image, 4);
    EXPECT_EQ(e.src_row, std::max(0, e.row - 2));
    EXPECT_EQ(e.src_col, std::max(0, e.col - 2));
  }
  check_all(db.view(), grad.data(), qs, "gradient");
  check_all(db.view(), ramp.data(), qs, "ramp");
}

TEST(PatchSearchCpu, DuplicateImagesTieToLowestImage) {
  // 50 copies of one image: every query ties across all images (and across
  // blocks and threads): image 0 must win.
  const int W = 37, H = 29, N = 50;
  Images db(W, H, N);
  const auto base = random_image(W, H, 11);
  for (int i = 0; i < N; ++i) std::copy(base.begin(), base.end(), db.image(i));
  const auto q = random_image(W, H, 12);
  const auto nnf = check_all(db.view(), q.data(), all_queries(Grid::for_size(W, H)), "copies");
  for (const NnfEntry& e : nnf) EXPECT_EQ(e.image, 0);
}

TEST(PatchSearchCpu, QueryPresentTwice) {
  // The query is database images 21 and 38 (different blocks of 16); the rest
  // is noise. Every query patch must find itself in image 21, cost 0.
  const int W = 37, H = 29, N = 45;
  Images db(W, H, N);
  fill_random(db.rgba.data(), db.rgba.size(), 13);
  auto q = random_image(W, H, 14);
  std::copy(q.begin(), q.end(), db.image(21));
  std::copy(q.begin(), q.end(), db.image(38));
  for (size_t p = 3; p < q.size(); p += 4) q[p] = 0;  // different alpha
  const auto nnf = check_all(db.view(), q.data(), all_queries(Grid::for_size(W, H)), "self twice");
  for (const NnfEntry& e : nnf) {
    EXPECT_EQ(e.image, 21);
    EXPECT_EQ(e.cost, 0u);
    EXPECT_EQ(e.src_col, e.col);
    EXPECT_EQ(e.src_row, e.row);
  }
}

TEST(PatchSearchCpu, TiesInsideOneImage) {
  // Periodic image (period 3 pixels in x and y): all 25 window positions of an
  // image have the same cost, so the lowest row, then col must win.
  const int W = 30, H = 27, N = 19;
  Images db(W, H, N);
  std::mt19937 rng(15);
  for (int i = 0; i < N; ++i) {
    uint8_t tile[3][3][3];
    for (auto& a : tile)
      for (auto& b : a)
        for (auto& c : b) c = uint8_t(rng() % 8 + 120);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        uint8_t* p = db.px(i, x, y);
        for (int ch = 0; ch < 3; ++ch) p[ch] = tile[y % 3][x % 3][ch];
        p[3] = uint8_t(rng());
      }
  }
  std::copy(db.image(7), db.image(7) + db.bytes(), db.image(16));  // tie across images too
  const auto q = random_image(W, H, 16);
  const auto nnf = check_all(db.view(), q.data(), all_queries(Grid::for_size(W, H)), "periodic");
  for (const NnfEntry& e : nnf) {
    EXPECT_EQ(e.src_row, std::max(0, e.row - 2));
    EXPECT_EQ(e.src_col, std::max(0, e.col - 2));
  }
}

TEST(PatchSearchCpu, RandomSmallCases) {
  std::mt19937 rng(17);
  for (int it = 0; it < 12; ++it) {
    const int w = 6 + int(rng() % 30), h = 6 + int(rng() % 30), n = 1 + int(rng() % 40);
    Images db(w, h, n);
    // Few distinct values so that ties are frequent.
    for (uint8_t& v : db.rgba) v = uint8_t(rng() % 3 * 100);
    std::vector<uint8_t> q(size_t(w) * h * 4);
    for (uint8_t& v : q) v = uint8_t(rng() % 3 * 100);
    const Grid g = Grid::for_size(w, h);
    check_all(db.view(), q.data(), random_queries(g, 1 + int(rng() % 40), rng()),
              "random " + std::to_string(w) + "x" + std::to_string(h) + " N=" + std::to_string(n),
              {1 + int(rng() % 4)});
  }
}

TEST(PatchSearchCpu, ManyBlocks) {
  // N = 4096 small images: 256 blocks of 16, packed indices, thread merging.
  const int W = 12, H = 12, N = 4096;
  Images db(W, H, N);
  fill_random(db.rgba.data(), db.rgba.size(), 18);
  auto q = random_image(W, H, 19);
  std::copy(q.begin(), q.end(), db.image(4000));
  std::copy(q.begin(), q.end(), db.image(4095));
  const auto qs = all_queries(Grid::for_size(W, H));
  const auto want = patch_search_naive(db.view(), q.data(), qs);
  for (const NnfEntry& e : want) EXPECT_EQ(e.image, 4000);
  for (int t : {1, 3}) {
    const CpuPatchSearch fast(db.view(), t);
    expect_same(want, fast.search(q.data(), qs), "N=4096 threads=" + std::to_string(t));
  }
}

TEST(PatchSearchCpu, ReusedAndMoved) {
  Images db(37, 29, 18);
  fill_random(db.rgba.data(), db.rgba.size(), 20);
  CpuPatchSearch fast(db.view(), 2);
  db.rgba.assign(db.rgba.size(), 0);  // the view need not outlive the constructor
  Images ref(37, 29, 18);
  fill_random(ref.rgba.data(), ref.rgba.size(), 20);
  const Grid g = Grid::for_size(37, 29);
  for (uint32_t s = 0; s < 3; ++s) {
    const auto q = random_image(37, 29, 30 + s);
    const auto qs = random_queries(g, 40, 40 + s);
    expect_same(patch_search_naive(ref.view(), q.data(), qs), fast.search(q.data(), qs), "reuse");
  }
  CpuPatchSearch moved(std::move(fast));
  const auto q = random_image(37, 29, 50);
  EXPECT_EQ(moved.count(), 18);
  expect_same(patch_search_naive(ref.view(), q.data(), all_queries(g)), moved.search(q.data(), all_queries(g)),
              "moved");
  EXPECT_TRUE(moved.search(q.data(), {}).empty());
}

TEST(PatchSearchCpu, RejectsBadInput) {
  Images db(37, 29, 3);
  const auto q = random_image(37, 29, 60);
  const CpuPatchSearch fast(db.view(), 1);
  const std::vector<PatchPos> outside[] = {{{11, 0}}, {{0, 8}}, {{-1, 0}}, {{0, -1}}};
  for (const auto& qs : outside) {
    EXPECT_THROW(patch_search_naive(db.view(), q.data(), qs), std::invalid_argument);
    EXPECT_THROW(fast.search(q.data(), qs), std::invalid_argument);
  }
  EXPECT_THROW(CpuPatchSearch(MouthDbView{5, 29, 1, db.rgba.data()}), std::invalid_argument);
  const CpuPatchSearch empty(MouthDbView{37, 29, 0, nullptr}, 1);
  EXPECT_THROW(empty.search(q.data(), {{0, 0}}), std::invalid_argument);
  EXPECT_THROW(patch_search_naive(MouthDbView{37, 29, 0, nullptr}, q.data(), {{0, 0}}), std::invalid_argument);
}

TEST(PatchSearchCpu, FullSizeN2213) {
  // The production size: 241 x 201, N = 2213. Smooth images with noise plus a
  // few duplicates; 300 queries (corners, borders, spread), naive on all.
  const int W = 241, H = 201, N = 2213;
  Images db(W, H, N);
  std::mt19937 rng(70);
  for (int i = 0; i < N; ++i) {
    const int a = int(rng() % 200), bx = int(rng() % 5), by = int(rng() % 5);
    uint8_t* img = db.image(i);
    uint32_t v = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (((y * W + x) & 3) == 0) v = rng();
        uint8_t* p = img + (size_t(y) * W + x) * 4;
        p[0] = uint8_t(std::min(255, a + ((x * bx + y * by) >> 3) + int(v & 15)));
        p[1] = uint8_t(std::min(255, a / 2 + ((x + y * bx) >> 2) + int((v >> 4) & 15)));
        p[2] = uint8_t(std::min(255, 255 - a + int((v >> 8) & 31)));
        p[3] = 255;
        v >>= 8;
      }
  }
  std::copy(db.image(100), db.image(100) + db.bytes(), db.image(2000));
  std::copy(db.image(100), db.image(100) + db.bytes(), db.image(2212));
  std::vector<uint8_t> q(db.image(2000), db.image(2000) + db.bytes());  // query = images 100, 2000, 2212
  for (int y = 0; y < H / 2; ++y)  // top half: noise, so most queries search for real
    fill_random(q.data() + size_t(y) * W * 4, size_t(W) * 4, 71 + y);
  const Grid g = Grid::for_size(W, H);
  std::vector<PatchPos> qs = border_queries(g);
  const auto more = random_queries(g, 300 - int(qs.size()), 72);
  qs.insert(qs.end(), more.begin(), more.end());
  const auto want = patch_search_naive(db.view(), q.data(), qs);
  for (int t : {2, 3}) {
    const CpuPatchSearch fast(db.view(), t);
    expect_same(want, fast.search(q.data(), qs), "N=2213 threads=" + std::to_string(t));
  }
  int self = 0;
  for (const NnfEntry& e : want)
    if (3 * e.row >= H / 2 && e.cost == 0) {
      ++self;
      EXPECT_EQ(e.image, 100);
    }
  EXPECT_GT(self, 0);
}

}  // namespace
}  // namespace im
