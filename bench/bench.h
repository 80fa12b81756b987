// Shared pieces of innermouth-bench.
#pragma once
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <unistd.h>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace im::bench {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
// A scratch directory under the system temp dir (im-bench-TAG-PID),
// removed with everything in it at the end of the scope.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() / ("im-bench-" + tag + "-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// Measured FP32 FMA peak of this machine, all hardware threads (GFLOP/s,
// one FMA = 2 flops): AVX2+FMA when the CPU has it, else SSE mul+add.
double measure_fma_peak_gflops(int threads, std::string* isa);

struct Options {
  int reps = 3;
  bool quick = false;
  std::string device;
  // patch-search: the pruned search's brute-force fallback fractions
  // (PrunedOptions::dense_fraction, VkPatchSearch::use_bounds); < 0: defaults.
  double dense_cpu = -1, dense_vk = -1;
};

// Each appends its result rows to `results`.
void bench_patch_search(const Options& opt, nlohmann::json& results, double peak_gflops);
// Issue 12: real queries (the synthetic speaker's rendered mouth crops in
// `dataset`, generated when empty; the real-photo example in `example`,
// built when empty or missing), brute force beside the pruned search.
void bench_search_workloads(const Options& opt, nlohmann::json& results, double peak_gflops,
                            const std::string& dataset, const std::string& example, int max_frames);
void bench_poisson(const Options& opt, nlohmann::json& results);
// Issue 3: make-dataset, db check, db pack, mouth database to the device.
// `dir`: where to generate (empty: a temporary directory, removed after).
void bench_dataset(const Options& opt, nlohmann::json& results, const std::string& dir);
// Issue 4: the tongue planner on a 10-minute script.
void bench_plan(const Options& opt, nlohmann::json& results);
// A packed mouth database onto the device (and, when `dir` is given, the
// same database from its PNG directory, side by side).
void bench_db_load(const Options& opt, nlohmann::json& results, const std::string& pack, const std::string& dir);

// Issue 5: the inner-mouth raster pass on the synthetic speaker, every frame.
void bench_raster(const Options& opt, nlohmann::json& results, int width, int height);

// Issue 11: `innermouth render` end to end (a child process) beside the
// raster-only render; `dataset`: a make-dataset directory (empty: generate
// the full default one, N = 2,213).
void bench_render(const Options& opt, nlohmann::json& results, const std::string& dataset, int width, int height);
// The frame chain crop -> search -> blend -> Poisson -> paste: the
// device-resident pipeline::FrameChain against the host chain render runs,
// on rendered frames, with the synthetic 40-image database and noise
// databases of the sizes in `noise_dbs`.
void bench_frame_chain(const Options& opt, nlohmann::json& results, int width, int height,
                       const std::vector<int>& noise_dbs);

}  // namespace im::bench
