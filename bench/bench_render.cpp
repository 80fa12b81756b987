// innermouth-bench render: `innermouth render` of the synthetic speaker end
// to end (issue 11), run as users run it (the CLI, a child process, so its
// peak resident memory is its own), beside the raster-only render of the same
// frames. Per-stage device times come from the run's render.json (Vulkan
// timestamps). Targets: host overhead (wall time a frame over the sum of the
// stages' device times) at most 10 %; peak RSS at most 1.5x the mouth
// database's RGBA size.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench.h"
#include "synth/dataset.h"

namespace fs = std::filesystem;

namespace im::bench {

namespace {

struct Child {
  int code = -1;
  double seconds = 0;
  double max_rss_mb = 0;
};

// Runs `argv` (stdout/stderr to `log`), waits, and reads its rusage.
Child run_child(const std::vector<std::string>& args, const fs::path& log) {
  Child c;
  const auto t = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* f = std::fopen(log.c_str(), "w");
    if (f) {
      ::dup2(::fileno(f), 1);
      ::dup2(::fileno(f), 2);
    }
    std::vector<char*> v;
    for (const auto& a : args) v.push_back(const_cast<char*>(a.c_str()));
    v.push_back(nullptr);
    ::execv(v[0], v.data());
    ::_exit(127);
  }
  int st = 0;
  struct rusage ru {};
  ::wait4(pid, &st, 0, &ru);
  c.seconds = ms_since(t) / 1000.0;
  c.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  c.max_rss_mb = double(ru.ru_maxrss) / 1024.0;  // kilobytes on Linux
  return c;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

std::string tail(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  return s.size() > 600 ? s.substr(s.size() - 600) : s;
}

}  // namespace

void bench_render(const Options& opt, nlohmann::json& results, const std::string& dataset_dir, int width, int height) {
  const ScratchDir scratch("render");
  const fs::path& tmp = scratch.path();
  fs::path ds = dataset_dir;
  if (ds.empty()) {
    synth::DatasetOptions o;
    o.out = tmp / "ds";
    if (opt.quick) o.mouth_images = 200;
    std::printf("render: generating the synthetic speaker (N = %d) ...\n", o.mouth_images);
    synth::make_dataset(o);
    ds = o.out;
  }
  const fs::path cli = fs::canonical("/proc/self/exe").parent_path() / "innermouth";
  const std::string frames = opt.quick ? "40-51" : "";
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  auto args = [&](const fs::path& out, bool detail, bool exhaustive = false) {
    std::vector<std::string> a = {cli.string(), "render", "--dataset", ds.string(), "--view", "33,0", "--size", size,
                                  "--out", out.string(), "-q"};
    if (!frames.empty()) a.insert(a.end(), {"--frames", frames});
    if (!detail) a.push_back("--no-detail");
    if (exhaustive) a.push_back("--exhaustive");
    if (!opt.device.empty()) a.insert(a.end(), {"--device", opt.device});
    return a;
  };

  // The mouth database's RGBA size, from its manifest.
  const nlohmann::json man = read_json(ds / "mouth-db" / "manifest.json");
  const int N = int(man["images"].size()), dw = man.value("width", 241), dh = man.value("height", 201);
  const double db_mb = double(N) * dw * dh * 4 / (1024.0 * 1024.0);

  for (int rep = 0; rep < opt.reps; ++rep) {
    const fs::path full = tmp / ("full-" + std::to_string(rep)), raster = tmp / ("raster-" + std::to_string(rep));
    const Child e = run_child(args(full, true), tmp / "full.log");
    if (e.code != 0) throw std::runtime_error("render failed (exit " + std::to_string(e.code) + "): " + tail(tmp / "full.log"));
    const Child r = run_child(args(raster, false), tmp / "raster.log");
    if (r.code != 0) throw std::runtime_error("render --no-detail failed: " + tail(tmp / "raster.log"));
    // The same render with the brute-force search on every frame (issue 12:
    // the default search's gain, same run conditions).
    const fs::path brute = tmp / ("exhaustive-" + std::to_string(rep));
    const Child x = run_child(args(brute, true, true), tmp / "exhaustive.log");
    if (x.code != 0) throw std::runtime_error("render --exhaustive failed: " + tail(tmp / "exhaustive.log"));
    const nlohmann::json xj = read_json(brute / "render.json");
    const double brute_fps = double(xj["frames"].size()) / xj["this_run"]["seconds"].get<double>();
    const nlohmann::json fj = read_json(full / "render.json"), rj = read_json(raster / "render.json");
    int pruned_frames = 0;
    for (const auto& f : fj["frames"]) pruned_frames += f["stats"].value("search", "") == "pruned";

    // Per-stage device time (medians over frames) and the frame loop's wall time.
    const char* stages[] = {"raster_gpu_ms", "chain_gpu_ms", "crop_gpu_ms", "search_gpu_ms", "blend_gpu_ms",
                            "poisson_gpu_ms", "paste_gpu_ms"};
    // The same stages' wall times (the host waits for each submit, so a
    // stage's wall time is its device time plus its own uploads, downloads
    // and set-up).
    // With Vulkan the chain crop -> paste is one submit: its wall time is
    // chain_ms, and only the raster has a wall time of its own.
    const char* walls[] = {"raster_ms", "chain_ms", "crop_ms", "search_ms", "blend_ms", "poisson_ms", "paste_ms"};
    std::map<std::string, std::vector<double>> per;
    std::vector<double> device_sum, wall_sum, detail_ms, searched;
    for (const auto& f : fj["frames"]) {
      double sum = 0, ws = 0;
      for (const char* s : stages) {
        const double v = f["stats"].value(s, 0.0);
        per[s].push_back(v);
        if (std::string(s) != "chain_gpu_ms") sum += v;  // the chain's is the sum of the five after it
      }
      for (const char* s : walls) {
        const double v = f["stats"].value(s, 0.0);
        per[s].push_back(v);
        ws += v;
      }
      device_sum.push_back(sum);
      wall_sum.push_back(ws);
      // Detailization alone: the chain crop -> paste (Vulkan), or Detailer::run (--cpu).
      detail_ms.push_back(f["stats"].value("chain_ms", f["stats"].value("detail_ms", 0.0)));
      searched.push_back(f["stats"].value("searched_patches", 0.0));
    }
    const int n = int(fj["frames"].size());
    const double loop_s = fj["this_run"]["seconds"].get<double>();
    const double wall_ms = 1000.0 * loop_s / std::max(1, n);
    double dev_total = 0, stage_wall_total = 0;
    for (double v : device_sum) dev_total += v;
    for (double v : wall_sum) stage_wall_total += v;
    const double dev_ms = dev_total / std::max(1, n), stage_wall_ms = stage_wall_total / std::max(1, n);
    const double raster_fps = rj["this_run"]["fps"].get<double>();
    std::printf("render %s, N = %d, %d frames on %s (rep %d):\n", size.c_str(), N, n,
                fj["device"]["name"].get<std::string>().c_str(), rep + 1);
    std::printf("  end to end: %.2f frames/s (frame loop %.1f s; process %.1f s incl. loading), %.0f ms a frame wall, "
                "%.0f ms device (sum of stage timestamps, mean): host overhead %.1f %%\n",
                n / loop_s, loop_s, e.seconds, wall_ms, dev_ms, 100.0 * (wall_ms / dev_ms - 1));
    std::printf("  stages' wall time %.0f ms a frame (mean): the frame loop's own host work (queues, bookkeeping) "
                "adds %.1f %%\n",
                stage_wall_ms, 100.0 * (wall_ms / stage_wall_ms - 1));
    std::printf("  stage shares of wall time (median ms a frame; device timestamps in brackets):");
    nlohmann::json share;
    for (size_t i = 0; i < 7; ++i) {
      const char* s = walls[i];
      const double m = median(per[s]);
      double tot = 0;
      for (double v : per[s]) tot += v;
      // Stages without a wall time of their own (inside the chain's submit)
      // are left out: lavapipe's compute timestamps inside one submit are
      // shifted between labels (docs/perf.md), only their sum holds.
      if (tot > 0)
        std::printf(" %s %.1f (%.0f %%) [%.1f]", std::string(s).substr(0, std::string(s).size() - 3).c_str(), m,
                    100.0 * tot / std::max(1e-9, stage_wall_total), median(per[stages[i]]));
      share[s] = {{"median_ms", m}, {"share", tot / std::max(1e-9, stage_wall_total)},
                  {"timestamp_median_ms", median(per[stages[i]])}};
    }
    std::printf("\n  raster only (--no-detail, same frames): %.2f frames/s; Detailization only (crop to paste, median "
                "%.0f ms): %.2f frames/s; %.0f patches searched a frame (median)\n",
                raster_fps, median(detail_ms), 1000.0 / std::max(1e-9, median(detail_ms)), median(searched));
    std::printf("  peak RSS %.0f MB = %.2fx the database's RGBA size (%.0f MB); raster-only run %.0f MB\n", e.max_rss_mb,
                e.max_rss_mb / db_mb, db_mb, r.max_rss_mb);
    std::printf("  search: default (auto; %d of %d frames pruned) %.2f frames/s, --exhaustive %.2f frames/s (%.2fx); "
                "peak RSS %.0f MB with --exhaustive\n",
                pruned_frames, n, n / loop_s, brute_fps, (n / loop_s) / brute_fps, x.max_rss_mb);
    // Fidelity to the speaker's teeth (issue 14; render.json's medians, docs/quality.md).
    nlohmann::json fid = fj.contains("fidelity") ? fj["fidelity"] : nlohmann::json(nullptr);
    if (fid.is_object() && fid.value("frames_with_teeth", 0) > 0)
      std::printf("  teeth (%d frames; patches %s, transition %s, band %d, agree %d): Delta E76 %.1f to the raster, "
                  "L* %+.1f, a* %+.1f; seam x%.2f\n",
                  fid["frames_with_teeth"].get<int>(), fj["options"].value("patch_colour", "?").c_str(),
                  fj["options"].value("poisson_colour", "?").c_str(), fj["options"].value("poisson_band", 0),
                  fj["options"].value("poisson_agree", -1),
                  fid["median_de76_raster"].get<double>(), fid["median_dl_raster"].get<double>(),
                  fid["median_da_raster"].get<double>(), fid["median_seam_ratio"].get<double>());
    results.push_back({{"bench", "render"},
                       {"fidelity", fid},
                       {"size", size},
                       {"N", N},
                       {"frames", n},
                       {"device", fj["device"]["name"]},
                       {"fps_end_to_end", n / loop_s},
                       {"wall_ms_per_frame", wall_ms},
                       {"device_ms_per_frame", dev_ms},
                       {"host_overhead", wall_ms / dev_ms - 1},
                       {"stage_wall_ms_per_frame", stage_wall_ms},
                       {"loop_over_stage_walls", wall_ms / stage_wall_ms - 1},
                       {"stages", share},
                       {"fps_raster_only", raster_fps},
                       {"detail_ms_median", median(detail_ms)},
                       {"process_seconds", e.seconds},
                       {"peak_rss_mb", e.max_rss_mb},
                       {"db_rgba_mb", db_mb},
                       {"peak_rss_over_db", e.max_rss_mb / db_mb},
                       {"raster_only_peak_rss_mb", r.max_rss_mb},
                       {"fps_exhaustive", brute_fps},
                       {"pruned_frames", pruned_frames},
                       {"exhaustive_peak_rss_mb", x.max_rss_mb}});
  }
}

}  // namespace im::bench
