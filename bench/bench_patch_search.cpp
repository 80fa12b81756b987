// patch-search: the same frame searched by the Vulkan kernel, the CPU
// reference and OpenCV matchTemplate (TM_SQDIFF, on a subset of the queries),
// reporting candidates/s (one candidate = one 6x6 RGB comparison), effective
// GFLOP/s (216 flops a candidate: 108 subtract-square-accumulate pairs counted
// as multiply-add) and the fraction of the measured FMA peak.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "bench.h"
#include "detail/grid.h"
#include "detail/patch_search.h"
#include "detail/patch_search_pruned.h"
#include "detail/patch_search_vk.h"
#include "pipeline/search_workloads.h"
#include "synth/dataset.h"
#include "vk/context.h"

namespace im::bench {
namespace {

constexpr double kFlopsPerCandidate = 216;

std::vector<uint8_t> noise(size_t bytes, uint64_t seed) {
  std::vector<uint8_t> v(bytes);
  uint64_t s = seed * 0x9E3779B97F4A7C15ull + 1;
  for (size_t i = 0; i + 8 <= bytes; i += 8) {
    s ^= s >> 12; s ^= s << 25; s ^= s >> 27;
    uint64_t r = s * 2685821657736338717ull;
    std::memcpy(v.data() + i, &r, 8);
  }
  return v;
}

double candidates(const Grid& g, const std::vector<PatchPos>& qs, int n) {
  double c = 0;
  for (const PatchPos& p : qs) c += double(window_candidates(g, p, n));
  return c;
}

// A mouth-shaped (elliptic) mask whose searched patches number about `target`.
std::vector<PatchPos> ellipse_queries(const Grid& g, int target) {
  if (target >= g.cols * g.rows) {
    std::vector<PatchPos> all;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) all.push_back({c, r});
    return all;
  }
  std::vector<PatchPos> best;
  for (double s = 0.05; s < 1.5; s += 0.01) {
    std::vector<uint8_t> mask(size_t(g.width) * g.height, 0);
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        double dx = (x - g.width / 2.0) / (g.width * 0.5 * s), dy = (y - g.height / 2.0) / (g.height * 0.3 * s);
        if (dx * dx + dy * dy <= 1) mask[size_t(y) * g.width + x] = 255;
      }
    auto q = searched_patches(g, mask.data());
    best = q;
    if (int(q.size()) >= target) break;
  }
  return best;
}

nlohmann::json row(const std::string& impl, const std::string& device, int n, size_t q, double cands, double ms,
                   double peak) {
  double cps = cands / (ms * 1e-3);
  return {{"bench", "patch-search"},
          {"impl", impl},
          {"device", device},
          {"n_images", n},
          {"queries", q},
          {"candidates", cands},
          {"candidates_per_s", cps},
          {"gflops", cps * kFlopsPerCandidate * 1e-9},
          {"fraction_of_peak", cps * kFlopsPerCandidate * 1e-9 / peak},
          {"ms_per_frame", ms}};
}

void print(const nlohmann::json& r, const char* extra = "") {
  std::printf("  %-7s N=%-5d Q=%-5d %9.3g cand/s  %7.1f GFLOP/s  %5.1f %% of peak  %9.1f ms/frame%s\n",
              r["impl"].get<std::string>().c_str(), r["n_images"].get<int>(), r["queries"].get<int>(),
              r["candidates_per_s"].get<double>(), r["gflops"].get<double>(), 100 * r["fraction_of_peak"].get<double>(),
              r["ms_per_frame"].get<double>(), extra);
  std::fflush(stdout);
}

// One real workload: every frame searched by brute force and by the pruned
// search (with the previous frame's field as its guess), CPU and Vulkan,
// frame by frame alternating, results compared on every frame.
void bench_workload(const Options& opt, vk::Context& ctx, const pipeline::SearchWorkload& w, nlohmann::json& results,
                    double peak) {
  const MouthDbView v = view(w.db);
  const Grid g = Grid::for_size(v.width, v.height);
  auto t0 = Clock::now();
  PrunedOptions po;
  if (opt.dense_cpu >= 0) po.dense_fraction = opt.dense_cpu;
  const PrunedPatchSearch pruned(v, po);
  const double build_ms = ms_since(t0);
  const CpuPatchSearch cpu(v);
  VkPatchSearch gpu(ctx, v);
  gpu.use_bounds(pruned.bounds(), opt.dense_vk >= 0 ? opt.dense_vk : kVkDenseFraction);
  size_t queries = 0;
  double cands = 0;
  for (const pipeline::SearchFrame& f : w.frames) queries += f.queries.size(), cands += candidates(g, f.queries, v.count);
  const double q_per_frame = double(queries) / double(w.frames.size());
  std::printf("  %s, %zu frames, %.0f queries a frame (bound table: %.1f MB, built in %.0f ms)\n", w.name.c_str(),
              w.frames.size(), q_per_frame, pruned.bound_bytes() / 1e6, build_ms);
  gpu.search(w.frames[0].crop.px.data(), w.frames[0].queries);  // warm-up (JIT compiles)
  gpu.set_exhaustive(true);
  gpu.search(w.frames[0].crop.px.data(), w.frames[0].queries);
  std::vector<double> bf_ms, pr_ms, vk_ms, vkp_ms;  // per frame
  double bf_total = 0, pr_total = 0, vk_total = 0, vkp_total = 0;
  PrunedStats st, vst;
  for (int r = 0; r < opt.reps; ++r) {
    std::vector<NnfEntry> prev;
    gpu.forget_previous();
    for (const pipeline::SearchFrame& f : w.frames) {
      auto t = Clock::now();
      const auto want = cpu.search(f.crop.px.data(), f.queries);
      bf_ms.push_back(ms_since(t));
      t = Clock::now();
      auto got = pruned.search(f.crop.px.data(), f.queries, prev.empty() ? nullptr : &prev, r == 0 ? &st : nullptr);
      pr_ms.push_back(ms_since(t));
      // Pruned first: its previous field is the previous frame's (the
      // brute-force call after it also leaves its answer in the field).
      t = Clock::now();
      gpu.set_exhaustive(false);
      VkSearchTiming vt;
      const auto vpgot = gpu.search(f.crop.px.data(), f.queries, &vt);
      vkp_ms.push_back(ms_since(t));
      t = Clock::now();
      gpu.set_exhaustive(true);
      const auto vgot = gpu.search(f.crop.px.data(), f.queries);
      vk_ms.push_back(ms_since(t));
      if (r == 0) {
        vst += vt.counts;
        vkp_total += vkp_ms.back();
      }
      if (!(got == want) || !(vgot == want) || !(vpgot == want))
        throw std::runtime_error("patch-search: " + w.name + " frame " + std::to_string(f.frame) +
                                 ": pruned, Vulkan and brute-force results differ");
      if (r == 0) bf_total += bf_ms.back(), pr_total += pr_ms.back(), vk_total += vk_ms.back();
      prev = std::move(got);
    }
  }
  auto emit = [&](const char* impl, const char* device, const std::vector<double>& ms, double total, double brute_total,
                  const PrunedStats* s) {
    nlohmann::json j = row(impl, device, v.count, size_t(q_per_frame + 0.5), cands / double(w.frames.size()),
                           median(ms), peak);
    j["workload"] = w.name;
    j["frames"] = w.frames.size();
    // Effective candidates/s over the whole sequence (first round).
    j["candidates_per_s_total"] = cands / (total * 1e-3);
    char extra[160] = "";
    if (s != nullptr) {
      j["evaluated_fraction"] = s->fraction();
      j["dense_queries_fraction"] = double(s->dense_queries) / double(std::max<uint64_t>(1, s->queries));
      j["vs_brute_force_total"] = brute_total / total;
      std::snprintf(extra, sizeof extra, "  (%.4f evaluated, %.1f %% queries brute-forced, %.2fx brute force)",
                    s->fraction(), 100.0 * double(s->dense_queries) / double(std::max<uint64_t>(1, s->queries)),
                    brute_total / total);
    }
    print(j, extra);
    if (s != nullptr && s->scanned) std::printf("      scanned %.4f of candidates\n", double(s->scanned) / double(s->candidates));
    results.push_back(j);
  };
  emit("vulkan", ctx.device_name().c_str(), vk_ms, vk_total, 0, nullptr);
  emit("vulkan-pruned", ctx.device_name().c_str(), vkp_ms, vkp_total, vk_total, &vst);
  emit("cpu", "CPU reference", bf_ms, bf_total, 0, nullptr);
  emit("cpu-pruned", "CPU pruned", pr_ms, pr_total, bf_total, &st);
}

}  // namespace

void bench_search_workloads(const Options& opt, nlohmann::json& results, double peak, const std::string& dataset,
                            const std::string& example, int max_frames) {
  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);
  const ScratchDir scratch("search");
  std::filesystem::path ds = dataset;
  if (ds.empty()) {
    synth::DatasetOptions o;
    o.out = scratch.path() / "ds";
    if (opt.quick) o.mouth_images = 200;
    std::printf("patch-search: generating the synthetic speaker (N = %d) ...\n", o.mouth_images);
    synth::make_dataset(o);
    ds = o.out;
  }
  std::printf("patch-search on real queries (Vulkan device: %s):\n", ctx.device_name().c_str());
  const pipeline::SearchWorkload sp = pipeline::speaker_workload(ctx, ds, 1280, 720, opt.quick ? 4 : max_frames);
  bench_workload(opt, ctx, sp, results, peak);
  const std::filesystem::path ex = example.empty() ? scratch.path() / "example" : std::filesystem::path(example);
  bench_workload(opt, ctx, pipeline::example_workload(ex), results, peak);
}

void bench_patch_search(const Options& opt, nlohmann::json& results, double peak) {
  const int W = 241, H = 201;
  Grid g = Grid::for_size(W, H);
  std::vector<int> ns = opt.quick ? std::vector<int>{64} : std::vector<int>{256, 1024, 2213};
  std::vector<int> qtargets = opt.quick ? std::vector<int>{200} : std::vector<int>{2000, g.cols * g.rows};
  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);
  std::printf("patch-search: %dx%d, random RGBA database and query (exact search costs the same on any data)\n"
              "  Vulkan device: %s\n", W, H, ctx.device_name().c_str());
  auto query = noise(size_t(W) * H * 4, 99);
  for (int n : ns) {
    auto db = noise(size_t(n) * W * H * 4, 1000 + n);
    MouthDbView v{W, H, n, db.data()};
    VkPatchSearch gpu(ctx, v);
    CpuPatchSearch cpu(v);
    PrunedPatchSearch pruned(v);
    gpu.use_bounds(pruned.bounds());  // once per database; set_exhaustive picks the kernel below
    gpu.set_exhaustive(true);
    // OpenCV works on BGR Mats; converted once, outside the timing.
    std::vector<cv::Mat> mats(n);
    for (int i = 0; i < n; ++i) {
      cv::Mat rgba(H, W, CV_8UC4, const_cast<uint8_t*>(v.image(i)));
      cv::cvtColor(rgba, mats[i], cv::COLOR_RGBA2BGR);
    }
    cv::Mat qrgba(H, W, CV_8UC4, query.data()), qbgr;
    cv::cvtColor(qrgba, qbgr, cv::COLOR_RGBA2BGR);

    for (int qt : qtargets) {
      auto qs = ellipse_queries(g, qt);
      double cands = candidates(g, qs, n);
      // Warm-up (JIT compile of the pipelines), then timed runs.
      VkSearchTiming t;
      auto ref = gpu.search(query.data(), qs, &t);
      std::vector<double> gpu_ms, wall_ms, cpu_ms;
      for (int r = 0; r < opt.reps; ++r) {
        gpu.search(query.data(), qs, &t);
        gpu_ms.push_back(t.gpu_ms);
        wall_ms.push_back(t.wall_ms);
        auto t0 = Clock::now();
        auto c = cpu.search(query.data(), qs);
        cpu_ms.push_back(ms_since(t0));
        if (r == 0 && !(c == ref)) throw std::runtime_error("patch-search: Vulkan and CPU results differ");
      }
      auto rv = row("vulkan", ctx.device_name(), n, qs.size(), cands, median(wall_ms), peak);
      rv["gpu_ms"] = median(gpu_ms);
      rv["wall_ms"] = median(wall_ms);
      rv["candidates_per_s_gpu_time"] = cands / (median(gpu_ms) * 1e-3);
      char extra[128];
      std::snprintf(extra, sizeof extra, "  (GPU timestamps %.1f ms: %.3g cand/s)", median(gpu_ms),
                    rv["candidates_per_s_gpu_time"].get<double>());
      print(rv, extra);
      results.push_back(rv);
      auto rc = row("cpu", "CPU reference", n, qs.size(), cands, median(cpu_ms), peak);
      print(rc);
      results.push_back(rc);
      // The pruned search on the same random work: its worst case (the
      // bounds prune nothing; most queries fall back to brute force).
      {
        // Brute force and pruned alternately in one loop (the machine is
        // noisy: a ratio is only worth something side by side).
        std::vector<double> pr_ms, cb_ms;
        PrunedStats st;
        for (int r = 0; r < opt.reps; ++r) {
          auto t0 = Clock::now();
          cpu.search(query.data(), qs);
          cb_ms.push_back(ms_since(t0));
          t0 = Clock::now();
          auto c = pruned.search(query.data(), qs, nullptr, r == 0 ? &st : nullptr);
          pr_ms.push_back(ms_since(t0));
          if (r == 0 && !(c == ref)) throw std::runtime_error("patch-search: pruned and brute-force results differ");
        }
        auto rp = row("cpu-pruned", "CPU pruned", n, qs.size(), cands, median(pr_ms), peak);
        rp["evaluated_fraction"] = st.fraction();
        rp["dense_queries"] = st.dense_queries;
        rp["brute_force_ms_same_run"] = median(cb_ms);
        rp["vs_brute_force"] = median(cb_ms) / median(pr_ms);
        std::snprintf(extra, sizeof extra, "  (%.3f evaluated, %.2fx brute force: %.1f ms in this loop)", st.fraction(),
                      median(cb_ms) / median(pr_ms), median(cb_ms));
        print(rp, extra);
        results.push_back(rp);
        // The same on Vulkan: the pruned kernel, then brute force for the
        // queries it leaves, beside the brute-force kernel alone.
        gpu.search(query.data(), qs);  // warm-up (JIT compiles)
        std::vector<double> vb_ms, vp_ms;
        VkSearchTiming vt;
        for (int r = 0; r < opt.reps; ++r) {
          gpu.set_exhaustive(true);
          auto t0 = Clock::now();
          gpu.search(query.data(), qs);
          vb_ms.push_back(ms_since(t0));
          gpu.set_exhaustive(false);
          gpu.forget_previous();
          t0 = Clock::now();
          auto c = gpu.search(query.data(), qs, &vt);
          vp_ms.push_back(ms_since(t0));
          if (r == 0 && !(c == ref)) throw std::runtime_error("patch-search: Vulkan pruned and brute-force results differ");
        }
        auto rvp = row("vulkan-pruned", ctx.device_name(), n, qs.size(), cands, median(vp_ms), peak);
        rvp["evaluated_fraction"] = vt.counts.fraction();
        rvp["dense_queries"] = vt.counts.dense_queries;
        rvp["brute_force_ms_same_run"] = median(vb_ms);
        rvp["vs_brute_force"] = median(vb_ms) / median(vp_ms);
        std::snprintf(extra, sizeof extra, "  (%.3f evaluated, %.2fx brute force: %.1f ms in this loop)",
                      vt.counts.fraction(), median(vb_ms) / median(vp_ms),
                      median(vb_ms));
        print(rvp, extra);
        results.push_back(rvp);
        gpu.set_exhaustive(true);
      }

      // OpenCV: matchTemplate of each query patch over its 18x18 window in
      // every image (169 positions computed, the 25 grid ones used), on a
      // subset of the queries; ms_per_frame is scaled to all of them.
      size_t sub = std::min<size_t>(qs.size(), opt.quick ? 16 : std::max(8, 40000 / n));
      std::vector<PatchPos> qsub(qs.begin(), qs.begin() + sub);
      double sub_cands = candidates(g, qsub, n);
      std::vector<double> cv_ms;
      for (int r = 0; r < std::min(opt.reps, 2); ++r) {
        auto t0 = Clock::now();
        double sink = 0;
        cv::Mat res;
        for (const PatchPos& p : qsub) {
          cv::Mat templ = qbgr(cv::Rect(3 * p.col, 3 * p.row, 6, 6));
          int x0 = 3 * std::max(0, p.col - 2), y0 = 3 * std::max(0, p.row - 2);
          int x1 = 3 * std::min(g.cols - 1, p.col + 2) + 6, y1 = 3 * std::min(g.rows - 1, p.row + 2) + 6;
          for (int i = 0; i < n; ++i) {
            cv::matchTemplate(mats[i](cv::Rect(x0, y0, x1 - x0, y1 - y0)), templ, res, cv::TM_SQDIFF);
            sink += res.at<float>(0, 0);
          }
        }
        cv_ms.push_back(ms_since(t0));
        if (sink < 0) std::printf("?");
      }
      double cv_cps = sub_cands / (median(cv_ms) * 1e-3);
      auto ro = row("opencv", "CPU (cv::matchTemplate TM_SQDIFF)", n, qs.size(), cands, cands / cv_cps * 1e3, peak);
      ro["subset_queries"] = sub;
      std::snprintf(extra, sizeof extra, "  (measured on %zu queries, scaled)", sub);
      print(ro, extra);
      results.push_back(ro);
    }
  }
}

}  // namespace im::bench
