// The pruned exact patch search (PrunedPatchSearch) against the ground truth
// (patch_search_naive, or CpuPatchSearch where naive would be slow): equal
// entry for entry, ties included, whatever the guesses hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/detail.h"
#include "detail/grid.h"
#include "detail/patch_search.h"
#include "detail/patch_search_pruned.h"
#include "detail/patch_search_vk.h"
#include "mouthdb/mouth_db.h"
#include "test_support.h"

namespace im {
namespace {

using test::Images;

void fill_random(uint8_t* p, size_t bytes, uint32_t seed) {
  std::mt19937 rng(seed);
  for (size_t k = 0; k < bytes; ++k) p[k] = uint8_t(rng() >> 24);
}

// Smooth: a sum of two low-frequency waves per channel plus a little noise.
void fill_smooth(uint8_t* img, int w, int h, uint32_t seed, int noise = 2) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double a[3][2][4];
  for (auto& ch : a)
    for (auto& wave : ch) wave[0] = 0.01 + 0.05 * u(rng), wave[1] = 0.01 + 0.05 * u(rng), wave[2] = 6.28 * u(rng),
                                  wave[3] = 20 + 40 * u(rng);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int ch = 0; ch < 3; ++ch) {
        double v = 128;
        for (const auto& wave : a[ch]) v += wave[3] * std::sin(wave[0] * x + wave[1] * y + wave[2]);
        if (noise > 0) v += int(rng() % uint32_t(2 * noise + 1)) - noise;
        img[(size_t(y) * w + x) * 4 + ch] = uint8_t(std::clamp(std::lround(v), 0L, 255L));
        img[(size_t(y) * w + x) * 4 + 3] = 255;
      }
}

void expect_same(const std::vector<NnfEntry>& want, const std::vector<NnfEntry>& got, const std::string& what) {
  test::expect_same_nnf(want, got, what);
}

// Guesses that are in range but wrong: another image, another position in the window.
std::vector<NnfEntry> wrong_guesses(const std::vector<NnfEntry>& want, int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<NnfEntry> g = want;
  for (NnfEntry& e : g) {
    e.image = int(rng() % uint32_t(count));
    e.src_col = e.col + int(rng() % 5) - 2;
    e.src_row = e.row + int(rng() % 5) - 2;
    e.cost = 0;  // a lie: the cost of a guess must never be trusted
  }
  return g;
}

// Garbage: images and positions out of range, shorter than the query list.
std::vector<NnfEntry> garbage_guesses(const std::vector<NnfEntry>& want, int count) {
  std::vector<NnfEntry> g;
  for (size_t k = 0; k + 1 < want.size(); ++k) {
    NnfEntry e = want[k];
    switch (k % 5) {
      case 0: e.image = -1; break;
      case 1: e.image = count; break;
      case 2: e.src_col = e.col + 3; break;
      case 3: e.src_row = -1000000; break;
      default: e.image = INT32_MAX, e.src_col = INT32_MIN; break;
    }
    e.cost = 0;
    g.push_back(e);
  }
  return g;
}

bool unique_positions(const std::vector<PatchPos>& q) {
  std::vector<std::pair<int, int>> v;
  for (const PatchPos& p : q) v.emplace_back(p.row, p.col);
  std::sort(v.begin(), v.end());
  return std::adjacent_find(v.begin(), v.end()) == v.end();
}

// The pruned search against `want`: on the CPU walking every query (no
// brute-force fallback) and with the default fallback, each without a
// previous field and with a correct, a wrong, a garbage and an empty one;
// then the Vulkan kernel (walking every query, then its default), without
// and with the device's previous field, whose counts must equal the CPU's
// walk given the same previous field (the kernel runs the same steps).
// Returns the stats of the CPU walk without a previous field.
PrunedStats check_pruned(const MouthDbView& db, const uint8_t* query, const std::vector<PatchPos>& queries,
                         const std::vector<NnfEntry>& want, const std::string& what, bool vulkan = true) {
  PrunedOptions walk_all;
  walk_all.dense_fraction = 1.0;
  const PrunedPatchSearch all(db, walk_all);
  PrunedStats st;
  expect_same(want, all.search(query, queries, nullptr, &st), what + " walk every query");
  EXPECT_EQ(st.candidates, [&] {
    const Grid g = Grid::for_size(db.width, db.height);
    uint64_t n = 0;
    for (const PatchPos& q : queries)
      n += uint64_t(std::min(g.rows - 1, q.row + 2) - std::max(0, q.row - 2) + 1) *
           uint64_t(std::min(g.cols - 1, q.col + 2) - std::max(0, q.col - 2) + 1) * uint64_t(db.count);
    return n;
  }()) << what;
  EXPECT_EQ(st.dense_queries, 0u) << what;
  EXPECT_LE(st.evaluated, st.candidates + 13 * queries.size()) << what;
  const auto wrong = wrong_guesses(want, db.count, 7);
  const auto garbage = garbage_guesses(want, db.count);
  const std::vector<NnfEntry> empty;
  PrunedStats st_prev;
  expect_same(want, all.search(query, queries, &want, &st_prev), what + " walk, correct previous");
  expect_same(want, all.search(query, queries, &wrong), what + " walk, wrong previous");
  expect_same(want, all.search(query, queries, &garbage), what + " walk, garbage previous");
  expect_same(want, all.search(query, queries, &empty), what + " walk, empty previous");
  // The default: queries whose window is wide go to brute force.
  const PrunedPatchSearch pruned(db);
  PrunedStats sd;
  expect_same(want, pruned.search(query, queries, nullptr, &sd), what + " default");
  expect_same(want, pruned.search(query, queries, &want), what + " default, correct previous");
  expect_same(want, pruned.search(query, queries, &garbage), what + " default, garbage previous");
  EXPECT_EQ(sd.candidates, st.candidates) << what;

  if (!vulkan) return st;
  // Vulkan, the same bound table.
  VkPatchSearch gpu(test::ctx(), db);
  const bool same_counts = unique_positions(queries);  // the device searches each position once
  for (double dense : {1.0, kVkDenseFraction}) {
    gpu.use_bounds(all.bounds(), dense);
    PrunedOptions o;
    o.dense_fraction = dense;
    const PrunedPatchSearch cpu(db, all.bounds().clone(), o);
    const std::string w = what + " Vulkan (dense " + std::to_string(dense) + ")";
    VkSearchTiming t0, t1;
    expect_same(want, gpu.search(query, queries, &t0), w + " no previous");
    expect_same(want, gpu.search(query, queries, &t1), w + " previous field");  // field: the call before
    gpu.set_exhaustive(true);
    VkSearchTiming tb;
    expect_same(want, gpu.search(query, queries, &tb), w + " exhaustive");
    EXPECT_FALSE(tb.pruned) << w;
    gpu.set_exhaustive(false);
    gpu.forget_previous();
    EXPECT_TRUE(t0.pruned && t1.pruned) << w;
    if (same_counts) {
      PrunedStats c0, c1;
      cpu.search(query, queries, nullptr, &c0);
      cpu.search(query, queries, &want, &c1);
      EXPECT_EQ(t0.counts.candidates, c0.candidates) << w;
      EXPECT_EQ(t0.counts.evaluated, c0.evaluated) << w << ": exact costs, no previous";
      EXPECT_EQ(t0.counts.dense_queries, c0.dense_queries) << w;
      EXPECT_EQ(t1.counts.evaluated, c1.evaluated) << w << ": exact costs, previous field";
      EXPECT_EQ(t1.counts.dense_queries, c1.dense_queries) << w;
    }
  }
  return st;
}

PrunedStats check_naive(const MouthDbView& db, const uint8_t* query, const std::vector<PatchPos>& queries,
                        const std::string& what, bool vulkan = true) {
  return check_pruned(db, query, queries, patch_search_naive(db, query, queries), what, vulkan);
}

double fraction(const PrunedStats& s) { return double(s.evaluated) / double(std::max<uint64_t>(1, s.candidates)); }

TEST(PatchSearchPruned, Random37x29N13) {
  Images db(37, 29, 13);
  fill_random(db.rgba.data(), db.rgba.size(), 1);
  std::vector<uint8_t> q(db.bytes());
  fill_random(q.data(), q.size(), 2);
  const auto queries = test::all_patches(Grid::for_size(37, 29));
  check_naive(db.view(), q.data(), queries, "random 37x29");
  // The query is one of the images: exact matches at cost 0.
  const auto st = check_naive(db.view(), db.image(5), queries, "random 37x29 query = image 5");
  std::printf("random 37x29 N=13, query in db: evaluated %.4f of candidates\n", fraction(st));
}

TEST(PatchSearchPruned, AwkwardSizesAndQueryOrder) {
  const int sizes[][3] = {{6, 6, 1}, {8, 7, 3}, {12, 6, 2}, {6, 20, 5}, {17, 11, 17}, {40, 13, 33}};
  uint32_t seed = 10;
  for (const auto& s : sizes) {
    Images db(s[0], s[1], s[2]);
    fill_random(db.rgba.data(), db.rgba.size(), seed++);
    std::vector<uint8_t> q(db.bytes());
    fill_random(q.data(), q.size(), seed++);
    auto queries = test::all_patches(Grid::for_size(s[0], s[1]));
    std::reverse(queries.begin(), queries.end());
    queries.push_back(queries.front());  // a repeat
    // Vulkan on every other size (each builds its pipelines: seconds on lavapipe).
    check_naive(db.view(), q.data(), queries, std::to_string(s[0]) + "x" + std::to_string(s[1]), seed % 4 == 2);
  }
}

TEST(PatchSearchPruned, ConstantImagesTieRule) {
  // Every image one flat colour; several images equal. Every bound ties.
  Images db(25, 22, 9);
  const uint8_t colours[9] = {90, 40, 40, 200, 40, 90, 0, 255, 40};
  for (int i = 0; i < 9; ++i) std::fill(db.image(i), db.image(i) + db.bytes(), colours[i]);
  const auto queries = test::all_patches(Grid::for_size(25, 22));
  for (uint8_t v : {uint8_t(40), uint8_t(90), uint8_t(60), uint8_t(0), uint8_t(255), uint8_t(128)}) {
    std::vector<uint8_t> q(db.bytes(), v);
    const auto want = patch_search_naive(db.view(), q.data(), queries);
    // Lowest image of the nearest colour, then the lowest row and col of the window.
    for (const NnfEntry& e : want) {
      EXPECT_EQ(e.src_row, std::max(0, e.row - 2));
      EXPECT_EQ(e.src_col, std::max(0, e.col - 2));
    }
    check_pruned(db.view(), q.data(), queries, want, "constant " + std::to_string(v), v == 40 || v == 60);
  }
  // All images identical and flat, query identical: everything ties at 0.
  Images same(19, 19, 6);
  std::fill(same.rgba.begin(), same.rgba.end(), uint8_t(77));
  std::vector<uint8_t> q(same.bytes(), 77);
  const auto st = check_naive(same.view(), q.data(), test::all_patches(Grid::for_size(19, 19)), "all equal");
  (void)st;
}

TEST(PatchSearchPruned, PeriodicImagesManyTies) {
  const int w = 31, h = 28, n = 8;
  Images db(w, h, n);
  for (int i = 0; i < n; ++i)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        uint8_t* p = db.px(i, x, y);
        int v = 0;
        switch (i % 4) {
          case 0: v = (x % 2) * 255; break;                // 1-pixel stripes
          case 1: v = ((x + y) % 2) * 200; break;          // checkerboard
          case 2: v = ((x / 3 + y / 3) % 2) * 255; break;  // cell checkerboard: grid-periodic
          default: v = (y % 3) * 100; break;               // stripes of period 3: every col ties
        }
        p[0] = uint8_t(v), p[1] = uint8_t(i < 4 ? v : 255 - v), p[2] = uint8_t(v / 2), p[3] = 255;
      }
  const auto queries = test::all_patches(Grid::for_size(w, h));
  for (int k = 0; k < n; ++k)
    check_naive(db.view(), db.image(k), queries, "periodic query = image " + std::to_string(k), k == 2 || k == 7);
  std::vector<uint8_t> q(db.bytes());
  fill_random(q.data(), q.size(), 99);
  check_naive(db.view(), q.data(), queries, "periodic, random query");
  // A mixed query: stripes left, checkerboard right.
  std::vector<uint8_t> mix(db.image(0), db.image(0) + db.bytes());
  for (int y = 0; y < h; ++y) std::copy(db.px(2, w / 2, y), db.px(2, w, y), mix.data() + (size_t(y) * w + w / 2) * 4);
  check_naive(db.view(), mix.data(), queries, "periodic, mixed query");
}

TEST(PatchSearchPruned, SmoothGradientsPlantedMatch) {
  const int w = 61, h = 52, n = 24;
  Images db(w, h, n);
  for (int i = 0; i < n; ++i)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        uint8_t* p = db.px(i, x, y);
        p[0] = uint8_t((x * (i + 1) + 3 * y) % 256), p[1] = uint8_t((2 * y + 5 * i) % 256), p[2] = uint8_t(x + y + i);
        p[3] = 255;
      }
  // Query: image 17 shifted by one patch (3 px) right, with a tiny perturbation
  // elsewhere; the planted patches have exact matches (cost 0) one col to the left.
  std::vector<uint8_t> q(db.bytes());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int ch = 0; ch < 4; ++ch) q[(size_t(y) * w + x) * 4 + ch] = db.px(17, std::max(0, x - 3), y)[ch];
  const Grid g = Grid::for_size(w, h);
  const auto queries = test::all_patches(g);
  const auto want = patch_search_naive(db.view(), q.data(), queries);
  int exact = 0;
  for (const NnfEntry& e : want)
    if (e.col >= 1) {
      EXPECT_EQ(e.cost, 0u) << test::describe(e);
      exact += e.cost == 0 && e.image == 17 && e.src_col == e.col - 1 && e.src_row == e.row;
    }
  EXPECT_GT(exact, int(queries.size()) / 2);
  const auto st = check_pruned(db.view(), q.data(), queries, want, "gradients");
  std::printf("gradients 61x52 N=24, planted match: evaluated %.4f of candidates\n", fraction(st));
  EXPECT_LT(fraction(st), 0.1);  // the walk, no fallback

  // Smooth waves, query an unseen smooth image.
  Images sm(61, 52, 30);
  for (int i = 0; i < 30; ++i) fill_smooth(sm.image(i), 61, 52, 100 + uint32_t(i));
  std::vector<uint8_t> q2(sm.bytes());
  fill_smooth(q2.data(), 61, 52, 5000);
  const auto st2 = check_naive(sm.view(), q2.data(), queries, "smooth");
  std::printf("smooth 61x52 N=30, unseen query: evaluated %.4f of candidates\n", fraction(st2));
  EXPECT_LT(fraction(st2), 0.25);  // the walk, no fallback
}

TEST(PatchSearchPruned, FullSize241x201N200MouthQueries) {
  const int w = 241, h = 201, n = 200;
  Images db(w, h, n);
  for (int i = 0; i < n; ++i) fill_smooth(db.image(i), w, h, 1000 + uint32_t(i));
  // Query: an unseen smooth image, with image 42's pixels planted in a box.
  std::vector<uint8_t> q(db.bytes());
  fill_smooth(q.data(), w, h, 77777);
  for (int y = 90; y < 120; ++y)
    std::copy(db.px(42, 100, y), db.px(42, 150, y), q.data() + (size_t(y) * w + 100) * 4);
  const Grid g = Grid::for_size(w, h);
  const auto mask = test::ellipse_mask(w, h, 120.5, 110, 70, 40);
  const auto queries = searched_patches(g, mask.data());
  ASSERT_GT(queries.size(), 500u);
  const CpuPatchSearch cpu(db.view());
  const auto want = cpu.search(q.data(), queries);
  const auto st = check_pruned(db.view(), q.data(), queries, want, "241x201 N=200 mouth");
  std::printf("241x201 N=200 smooth, %zu mouth queries: evaluated %.4f of candidates\n", queries.size(),
              fraction(st));
  EXPECT_LT(fraction(st), 0.1);  // the walk, no fallback
  // The same with a random (unstructured) database part: still exact.
  Images rnd(w, h, 20);
  fill_random(rnd.rgba.data(), rnd.rgba.size(), 4242);
  const CpuPatchSearch cpu2(rnd.view());
  check_pruned(rnd.view(), q.data(), queries, cpu2.search(q.data(), queries), "241x201 N=20 random");
}

TEST(PatchSearchPruned, PreviousFrameGuessAndStats) {
  const int w = 73, h = 61, n = 40;
  Images db(w, h, n);
  for (int i = 0; i < n; ++i) fill_smooth(db.image(i), w, h, 300 + uint32_t(i));
  std::vector<uint8_t> f0(db.bytes()), f1(db.bytes());
  fill_smooth(f0.data(), w, h, 9000, 0);
  fill_smooth(f1.data(), w, h, 9000, 3);  // "next frame": same waves, other noise
  const auto queries = test::all_patches(Grid::for_size(w, h));
  const PrunedPatchSearch pruned(db.view());
  const auto prev = pruned.search(f0.data(), queries);
  expect_same(patch_search_naive(db.view(), f0.data(), queries), prev, "frame 0");
  PrunedStats with, without;
  const auto a = pruned.search(f1.data(), queries, &prev, &with);
  const auto b = pruned.search(f1.data(), queries, nullptr, &without);
  expect_same(patch_search_naive(db.view(), f1.data(), queries), a, "frame 1 with previous");
  expect_same(a, b, "frame 1 without");
  EXPECT_EQ(with.candidates, without.candidates);
  std::printf("previous-frame guess: evaluated %.4f (with) vs %.4f (without)\n", fraction(with), fraction(without));
  // Stats add up across calls.
  PrunedStats twice;
  pruned.search(f1.data(), queries, nullptr, &twice);
  pruned.search(f1.data(), queries, nullptr, &twice);
  EXPECT_EQ(twice.candidates, 2 * without.candidates);
  EXPECT_EQ(twice.evaluated, 2 * without.evaluated);
}

TEST(PatchSearchPruned, BoundBytesAndBadInput) {
  Images db(241, 201, 3);
  const PrunedPatchSearch p(db.view());
  EXPECT_EQ(p.bound_bytes(), size_t(79) * 66 * 3 * 4 + size_t(80) * 67 * 3 * 4);  // order + cells, 4 bytes each
  EXPECT_THROW(PrunedPatchSearch(MouthDbView{5, 10, 1, db.rgba.data()}), std::invalid_argument);
  EXPECT_THROW(PrunedPatchSearch(MouthDbView{10, 10, -1, db.rgba.data()}), std::invalid_argument);
  EXPECT_THROW(PrunedPatchSearch(MouthDbView{10, 10, 1, nullptr}), std::invalid_argument);
  const PrunedPatchSearch empty(MouthDbView{10, 10, 0, nullptr});
  std::vector<uint8_t> q(db.bytes());
  EXPECT_THROW(empty.search(q.data(), {{0, 0}}), std::invalid_argument);
  EXPECT_THROW(p.search(q.data(), {{79, 0}}), std::invalid_argument);
  EXPECT_THROW(p.search(q.data(), {{0, -1}}), std::invalid_argument);
  EXPECT_THROW(p.search(nullptr, {{0, 0}}), std::invalid_argument);
  EXPECT_TRUE(p.search(q.data(), {}).empty());
}

}  // namespace
}  // namespace im

namespace im {
namespace {

// A database beyond the bound tables' 65,535 images: auto searches by brute
// force (the same answer), pruned refuses with the reason.
TEST(PatchSearchPruned, BeyondTheTablesAutoFallsBackPrunedRefuses) {
  MouthDb db;
  db.width = 6;
  db.height = 6;
  const int n = kPatchBoundsMaxImages + 1;
  db.entries.resize(size_t(n));
  db.rgba = test::noise(size_t(n) * db.image_bytes(), 31);
  Rgba8Image frame(6, 6);
  std::copy(db.image(40000), db.image(40000) + db.image_bytes(), frame.px.begin());
  const std::vector<uint8_t> mask(36, 255);
  DetailOptions o;
  o.seamless = false;
  std::vector<NnfEntry> nnf;
  Detailer det(nullptr, db, Backend::Cpu, SearchMode::Auto);
  DetailStats st;
  det.run(frame, mask, o, &nnf, &st);
  ASSERT_EQ(nnf.size(), 1u);
  EXPECT_EQ(nnf[0].image, 40000);
  EXPECT_EQ(nnf[0].cost, 0u);
  EXPECT_FALSE(st.pruned);
  EXPECT_THROW(Detailer(nullptr, db, Backend::Cpu, SearchMode::Pruned), std::invalid_argument);
}

}  // namespace
}  // namespace im
