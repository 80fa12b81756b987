// innermouth-bench: throughput of the Detailization kernels, side by side with
// the CPU reference and OpenCV on the same work, in one run.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <thread>

#include "bench.h"
#include "core/error.h"
#include "core/image.h"

using namespace im;

int main(int argc, char** argv) {
  CLI::App app{"innermouth-bench: patch-search and Poisson throughput, synthetic dataset and database loading, the raster pass (medians of --reps runs after a warm-up)"};
  app.require_subcommand(1);
  bench::Options opt;
  std::string json_path;
  auto common = [&](CLI::App* s) {
    s->add_option("--json", json_path, "Also write the results as JSON to FILE");
    s->add_option("--reps", opt.reps, "Timed runs per figure (median is reported)")->capture_default_str();
    s->add_option("--device", opt.device, "Vulkan device: name substring or index");
    s->add_flag("--quick", opt.quick, "Smaller sizes (smoke test)");
  };
  auto* ps = app.add_subcommand("patch-search", "Exact 6x6 patch search: Vulkan vs CPU reference vs OpenCV matchTemplate "
                                               "on random data, then brute force vs the pruned search on real queries");
  common(ps);
  std::string ps_dataset, ps_example;
  int ps_frames = 0;
  bool ps_no_random = false, ps_no_real = false;
  ps->add_option("--dataset", ps_dataset, "make-dataset directory of the speaker workload (default: generate the full one)");
  ps->add_option("--example", ps_example, "innermouth example directory of the real-photo workload (default: build it)");
  ps->add_option("--frames", ps_frames, "At most this many speaker frames (0: every frame that shows the mouth)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  ps->add_flag("--no-random", ps_no_random, "Skip the random-data table");
  ps->add_flag("--no-real", ps_no_real, "Skip the real workloads");
  ps->add_option("--dense-cpu", opt.dense_cpu, "Pruned CPU search: brute-force a query whose window exceeds this "
                                               "fraction of its candidates (default 0.02; 1: never)");
  ps->add_option("--dense-vk", opt.dense_vk, "Pruned Vulkan search: the same (default 0.02; 1: never)");
  auto* po = app.add_subcommand("poisson", "Poisson seamless transition of the 241x201 mouth region: Vulkan vs OpenCV seamlessClone");
  common(po);
  auto* ds = app.add_subcommand("dataset", "Synthetic dataset: make-dataset (full default), db check, db pack, and the "
                                          "packed vs PNG mouth database onto the Vulkan device");
  common(ds);
  std::string ds_dir;
  ds->add_option("--dir", ds_dir, "Generate here and keep it (default: a temporary directory)");
  auto* dl = app.add_subcommand("db-load", "A packed mouth database onto the Vulkan device (optionally vs its PNG directory)");
  common(dl);
  std::string dl_pack, dl_dir;
  dl->add_option("pack", dl_pack, "Pack file (innermouth db pack)")->required();
  dl->add_option("--dir", dl_dir, "The same database as a directory, timed side by side");
  auto* pl = app.add_subcommand("plan", "Tongue planner: a 10-minute script (9,000 syllables) planned");
  common(pl);
  auto* ra = app.add_subcommand("raster", "Inner-mouth raster pass (face, teeth, tongue, wall; colour + ids + depth "
                                          "read back) on the synthetic speaker, every frame, two viewpoints");
  common(ra);
  int ra_w = 1280, ra_h = 720;
  ra->add_option("--width", ra_w, "Frame width")->capture_default_str()->check(CLI::Range(16, 8192));
  ra->add_option("--height", ra_h, "Frame height")->capture_default_str()->check(CLI::Range(16, 8192));
  auto* rn = app.add_subcommand("render", "innermouth render end to end on the synthetic speaker (every frame, "
                                          "1280x720, view 33,0; a child process), beside the raster-only render: "
                                          "frames/s, stage shares, host overhead, peak RSS against the database");
  common(rn);
  std::string rn_dataset;
  int rn_w = 1280, rn_h = 720;
  rn->add_option("--dataset", rn_dataset, "A make-dataset directory to render (default: generate the full one)");
  rn->add_option("--width", rn_w, "Frame width")->capture_default_str()->check(CLI::Range(16, 8192));
  rn->add_option("--height", rn_h, "Frame height")->capture_default_str()->check(CLI::Range(16, 8192));
  auto* fc = app.add_subcommand("frame-chain", "Crop -> search -> blend -> Poisson -> paste of rendered frames: the "
                                              "device-resident FrameChain vs the host chain render runs");
  common(fc);
  int fc_w = 1280, fc_h = 720;
  std::vector<int> fc_noise = {500};
  fc->add_option("--width", fc_w, "Frame width")->capture_default_str()->check(CLI::Range(16, 8192));
  fc->add_option("--height", fc_h, "Frame height")->capture_default_str()->check(CLI::Range(16, 8192));
  fc->add_option("--noise-db", fc_noise, "Also noise databases of these sizes (241x201)")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::fprintf(stderr, "innermouth-bench: %s (see --help)\n", msg.c_str());
    return kExitUsage;
  }
  if (opt.reps < 1) {
    std::fprintf(stderr, "innermouth-bench: --reps: must be at least 1 (see --help)\n");
    return kExitUsage;
  }
  try {
    nlohmann::json doc;
    int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    std::string isa;
    double peak = bench::measure_fma_peak_gflops(threads, &isa);
    doc["machine"] = {{"fma_peak_gflops", peak}, {"threads", threads}, {"peak_isa", isa}};
    std::printf("machine: %d hardware threads, measured FP32 FMA peak %.1f GFLOP/s (%s)\n", threads, peak, isa.c_str());
    doc["results"] = nlohmann::json::array();
    if (*ps && !ps_no_random) bench::bench_patch_search(opt, doc["results"], peak);
    if (*ps && !ps_no_real)
      bench::bench_search_workloads(opt, doc["results"], peak, ps_dataset, ps_example, ps_frames);
    if (*po) bench::bench_poisson(opt, doc["results"]);
    if (*ds) bench::bench_dataset(opt, doc["results"], ds_dir);
    if (*pl) bench::bench_plan(opt, doc["results"]);
    if (*dl) bench::bench_db_load(opt, doc["results"], dl_pack, dl_dir);
    if (*ra) bench::bench_raster(opt, doc["results"], ra_w, ra_h);
    if (*rn) bench::bench_render(opt, doc["results"], rn_dataset, rn_w, rn_h);
    if (*fc) bench::bench_frame_chain(opt, doc["results"], fc_w, fc_h, fc_noise);
    if (!json_path.empty()) write_text_atomic(json_path, doc.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "innermouth-bench: %s\n", e.what());
    return kExitInput;
  }
  return 0;
}
