// innermouth-bench dataset: the issue-3 figures in one run, side by side:
// generating the full default synthetic dataset, `db check` of its mouth
// database, packing it, and getting it onto the Vulkan device from the pack
// versus from the PNG directory.
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "bench.h"
#include "core/image.h"
#include "core/manifest_util.h"
#include "core/parallel.h"
#include "core/problems.h"
#include "detail/patch_search_vk.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/databases.h"
#include "synth/dataset.h"
#include "vk/context.h"

namespace im::bench {
namespace fs = std::filesystem;

void bench_db_load(const Options& opt, nlohmann::json& results, const std::string& pack, const std::string& dir) {
  auto t = Clock::now();
  const int n = load_mouth_db(pack).count();
  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);
  // Warm the search kernel's pipeline once so JIT time is not counted.
  {
    MouthDb db = load_mouth_db(pack);
    VkPatchSearch s(ctx, view(db));
  }
  std::vector<double> from_pack, from_pack_map, from_dir, upload;
  for (int r = 0; r < opt.reps; ++r) {
    t = Clock::now();
    MouthDb db = load_mouth_db(pack);
    from_pack_map.push_back(ms_since(t));
    VkPatchSearch s(ctx, view(db));
    from_pack.push_back(ms_since(t));
    upload.push_back(s.upload_ms());
  }
  for (int r = 0; !dir.empty() && r < std::min(opt.reps, 2); ++r) {
    t = Clock::now();
    MouthDb db = load_mouth_db(dir);
    VkPatchSearch s(ctx, view(db));
    from_dir.push_back(ms_since(t));
  }
  // The header pass a directory load makes before it allocates the pixels
  // (issue 15: every PNG's structure walked, its size checked), alone, on
  // the same threads as the load: its share of the directory's time.
  std::vector<double> headers;
  std::vector<fs::path> files;
  if (!dir.empty())
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".png") files.push_back(e.path());
  for (int r = 0; !files.empty() && r < std::min(opt.reps, 2); ++r) {
    t = Clock::now();
    parallel_for(int(files.size()), int(io_threads(files.size())), [&](int k) { (void)read_image_size(files[size_t(k)]); });
    headers.push_back(ms_since(t));
  }
  std::printf("mouth-db (%d images) on the device (%s), page cache warm: from the pack median %.3f s (map + verify "
              "%.3f s, device upload + |d|^2 table %.3f s; target <= 1 s)\n",
              n, ctx.device_name().c_str(), median(from_pack) / 1e3, median(from_pack_map) / 1e3, median(upload) / 1e3);
  if (!from_dir.empty())
    std::printf("  from the PNG directory: median %.2f s, %.1fx the pack's time\n", median(from_dir) / 1e3,
                median(from_dir) / median(from_pack));
  if (!headers.empty())
    std::printf("  of which the header pass (%zu PNGs walked before the pixels are allocated): median %.3f s, %.1f%%\n",
                files.size(), median(headers) / 1e3, 100.0 * median(headers) / median(from_dir));
  results.push_back({{"bench", "db-load-to-device"}, {"device", ctx.device_name()}, {"mouth_images", n},
                     {"pack_median_s", median(from_pack) / 1e3}, {"pack_map_verify_median_s", median(from_pack_map) / 1e3},
                     {"dir_median_s", from_dir.empty() ? 0.0 : median(from_dir) / 1e3}, {"upload_median_s", median(upload) / 1e3},
                     {"dir_header_pass_median_s", headers.empty() ? 0.0 : median(headers) / 1e3}, {"target_s", 1}});
}

void bench_dataset(const Options& opt, nlohmann::json& results, const std::string& dir_opt) {
  const int n = opt.quick ? 200 : 2213;
  const fs::path root = dir_opt.empty() ? fs::temp_directory_path() / ("im-bench-dataset-" + std::to_string(::getpid()))
                                        : fs::path(dir_opt);
  const fs::path ds = root / "dataset";
  std::error_code ec;
  fs::create_directories(root, ec);

  std::vector<double> gen;
  for (int r = 0; r < opt.reps; ++r) {
    synth::DatasetOptions o;
    o.out = ds;
    o.mouth_images = n;
    o.force = true;
    const auto t = Clock::now();
    const auto rep = synth::make_dataset(o);
    gen.push_back(ms_since(t));
    std::printf("  make-dataset run %d: %.1f s (animation %.2f, teeth %.2f, wall %.2f, tongue-db %.1f, mouth-db %.1f, "
                "contact %.2f)\n",
                r + 1, gen.back() / 1e3, rep.seconds_animation, rep.seconds_teeth, rep.seconds_wall,
                rep.seconds_tongue, rep.seconds_mouth, rep.seconds_contact);
  }
  std::printf("make-dataset (N = %d): median %.1f s over %d runs (target <= 60 s)\n", n, median(gen) / 1e3, opt.reps);
  results.push_back({{"bench", "make-dataset"}, {"mouth_images", n}, {"median_s", median(gen) / 1e3},
                     {"runs_s", gen}, {"target_s", 60}});

  std::vector<double> check;
  for (int r = 0; r < opt.reps; ++r) {
    Problems p(Problems::Mode::kCollectAll);
    const auto t = Clock::now();
    check_db(ds / "mouth-db", p);
    check.push_back(ms_since(t));
    if (!p.empty()) throw std::runtime_error("db check found problems: " + p.lines()[0]);
  }
  std::printf("db check mouth-db (%d images): median %.2f s (target <= 5 s)\n", n, median(check) / 1e3);
  results.push_back({{"bench", "db-check"}, {"mouth_images", n}, {"median_s", median(check) / 1e3},
                     {"runs_s", check}, {"target_s", 5}});

  const fs::path pack = root / "mouth-db.impack";
  auto t = Clock::now();
  pack_db(ds / "mouth-db", pack);
  const double pack_ms = ms_since(t);
  std::printf("db pack: %.2f s, %.0f MB\n", pack_ms / 1e3, double(fs::file_size(pack)) / 1e6);
  results.push_back({{"bench", "db-pack"}, {"mouth_images", n}, {"seconds", pack_ms / 1e3},
                     {"bytes", fs::file_size(pack)}});

  bench_db_load(opt, results, pack.string(), (ds / "mouth-db").string());
  if (dir_opt.empty()) fs::remove_all(root, ec);
}

}  // namespace im::bench
