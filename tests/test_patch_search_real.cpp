// The pruned exact search on real queries (issue 12): every frame of the
// synthetic speaker's render (the test dataset, 40 mouth images) and the
// real-photo example (dlib's labelled faces), each frame searched with the
// previous frame's field as the guess, CPU and Vulkan, equal to brute force
// entry for entry (image, position and cost).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "detail/patch_search.h"
#include "detail/patch_search_pruned.h"
#include "detail/patch_search_vk.h"
#include "pipeline/search_workloads.h"
#include "test_support.h"

namespace im {
namespace {

void check_sequence(const pipeline::SearchWorkload& w, int min_frames) {
  ASSERT_GE(int(w.frames.size()), min_frames) << w.name;
  const MouthDbView v = view(w.db);
  const CpuPatchSearch brute(v);
  PrunedOptions walk;
  walk.dense_fraction = 1.0;
  const PrunedPatchSearch cpu_walk(v, walk), cpu(v);
  VkPatchSearch gpu(test::ctx(), v);
  gpu.use_bounds(cpu.bounds());
  std::vector<NnfEntry> prev_walk, prev;
  PrunedStats sw, sd;
  uint64_t vk_eval = 0, vk_cands = 0, vk_dense = 0;
  for (const pipeline::SearchFrame& f : w.frames) {
    const std::string what = w.name + " frame " + std::to_string(f.frame);
    const std::vector<NnfEntry> want = brute.search(f.crop.px.data(), f.queries);
    std::vector<NnfEntry> a = cpu_walk.search(f.crop.px.data(), f.queries, prev_walk.empty() ? nullptr : &prev_walk, &sw);
    test::expect_same_nnf(want, a, what + " CPU walk");
    std::vector<NnfEntry> b = cpu.search(f.crop.px.data(), f.queries, prev.empty() ? nullptr : &prev, &sd);
    test::expect_same_nnf(want, b, what + " CPU default");
    VkSearchTiming t;
    test::expect_same_nnf(want, gpu.search(f.crop.px.data(), f.queries, &t), what + " Vulkan");
    EXPECT_TRUE(t.pruned);
    vk_eval += t.counts.evaluated, vk_cands += t.counts.candidates, vk_dense += t.counts.dense_queries;
    // Without the previous field, the first frame's way.
    if (&f == &w.frames[w.frames.size() / 2]) {
      test::expect_same_nnf(want, cpu_walk.search(f.crop.px.data(), f.queries), what + " CPU walk, no previous");
      gpu.forget_previous();
      test::expect_same_nnf(want, gpu.search(f.crop.px.data(), f.queries), what + " Vulkan, no previous");
    }
    prev_walk = std::move(a);
    prev = std::move(b);
  }
  std::printf("%s, %zu frames: CPU walk evaluated %.4f, CPU default %.4f (%.1f %% brute-forced), Vulkan %.4f "
              "(%.1f %% brute-forced)\n",
              w.name.c_str(), w.frames.size(), sw.fraction(), sd.fraction(),
              100.0 * double(sd.dense_queries) / double(sd.queries), double(vk_eval) / double(vk_cands),
              100.0 * double(vk_dense) / double(sd.queries));
  EXPECT_EQ(vk_cands, sd.candidates);
  EXPECT_LT(sw.fraction(), 1.0) << "the bounds rule out candidates on real queries";
}

TEST(PatchSearchPrunedReal, EveryFrameOfTheSpeakersRender) {
  check_sequence(pipeline::speaker_workload(test::ctx(), test::render_dataset(), 320, 180, 0), 20);
}

TEST(PatchSearchPrunedReal, RealPhotoExample) {
  test::TempDir tmp("pruned-example");
  check_sequence(pipeline::example_workload(tmp.path()), 1);
}

}  // namespace
}  // namespace im
