// innermouth-bench frame-chain: one frame's mouth through crop -> search ->
// blend -> Poisson -> paste, the device-resident pipeline::FrameChain (one
// read-back) against the host chain (pipeline/host_chain.h: crop,
// Detailer(Vulkan)::run, paste: the frame crosses the host
// four times), side by side in one process on the same rendered frames of
// the synthetic speaker, alternating frame by frame; the bytes are compared
// on every frame.
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "bench.h"
#include "detail/detail.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/frame_chain.h"
#include "pipeline/inputs.h"
#include "pipeline/host_chain.h"
#include "preview/scene.h"
#include "synth/dataset.h"
#include "synth/rng.h"
#include "vk/context.h"

namespace fs = std::filesystem;

namespace im::bench {


void bench_frame_chain(const Options& opt, nlohmann::json& results, int width, int height,
                       const std::vector<int>& noise_dbs) {
  const ScratchDir scratch("chain");
  const fs::path& dir = scratch.path();
  synth::DatasetOptions o;
  o.out = dir / "ds";
  o.mouth_images = 40;
  std::printf("frame-chain: generating the synthetic speaker (40 mouth images) ...\n");
  synth::make_dataset(o);
  const std::unique_ptr<pipeline::SceneInputs> in = pipeline::load_scene_inputs(pipeline::dataset_files(o.out));
  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);

  // The frames: 10 with an open mouth, spread over the animation, rendered once.
  std::vector<preview::SceneFrame> frames;
  {
    preview::Scene scene(ctx, in->anim, in->teeth, in->tongue_db, in->plan, in->wall,
                         in->scene_options(width, height));
    // The frames by mouth opening, widest first; every third of them up to `want`.
    const int n = in->anim.frames(), want = opt.quick ? 3 : 10;
    std::vector<int> order(static_cast<size_t>(n));
    for (int f = 0; f < n; ++f) order[size_t(f)] = f;
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return in->anim.mouth_open_area(a) > in->anim.mouth_open_area(b); });
    for (size_t k = 0; k < order.size() && int(frames.size()) < want; k += 3) {
      preview::SceneFrame sf = scene.render(order[k], preview::View{true, 33, 0});
      if (sf.mask_pixels > 0) frames.push_back(std::move(sf));
    }
  }
  if (frames.empty()) throw std::runtime_error("frame-chain: no rendered frame shows the inner mouth");
  struct Db {
    std::string name;
    MouthDb db;
  };
  std::vector<Db> dbs;
  dbs.push_back({"synthetic N=40", load_mouth_db(o.out / "mouth-db")});
  for (int n : noise_dbs) {
    Db d;
    d.name = "noise N=" + std::to_string(n);
    d.db.width = 241;
    d.db.height = 201;
    d.db.entries.resize(size_t(n));
    d.db.rgba = synth::noise_bytes(size_t(241) * 201 * 4 * size_t(n), 5);
    dbs.push_back(std::move(d));
  }
  for (const Db& d : dbs) {
    pipeline::FrameChain chain(ctx, d.db);
    pipeline::HostChain host(&ctx, d.db);
    DetailOptions dopt;  // seamless, as render's default
    std::vector<double> h_wall, h_gpu, c_wall, c_gpu, c_submits, c_downloads;
    int mismatched = 0;
    auto host_run = [&](const preview::SceneFrame& sf, double* gpu) {
      pipeline::HostChain::Result r = host.run(sf.raster.colour, sf.mask, sf.align, dopt);
      if (gpu) *gpu = r.crop_gpu_ms + r.detail.gpu_ms + r.paste_gpu_ms;
      return std::move(r.pasted);
    };
    host_run(frames[0], nullptr);  // warm-up: first dispatches, buffers
    chain.run(frames[0].raster.colour, frames[0].mask, frames[0].align, dopt);
    for (int rep = 0; rep < opt.reps; ++rep)
      for (const preview::SceneFrame& sf : frames) {
        double g = 0;
        auto t = Clock::now();
        const composite::PasteResult want = host_run(sf, &g);
        h_wall.push_back(ms_since(t));
        h_gpu.push_back(g);
        t = Clock::now();
        const pipeline::FrameChain::Result got = chain.run(sf.raster.colour, sf.mask, sf.align, dopt);
        c_wall.push_back(ms_since(t));
        c_gpu.push_back(got.gpu_ms);
        c_submits.push_back(got.submits);
        c_downloads.push_back(got.downloads);
        if (got.frame.px != want.frame.px || got.alpha != want.alpha) ++mismatched;
      }
    const size_t runs = h_wall.size();
    std::printf(
        "frame-chain %dx%d, %s, %zu frames x %d on %s:\n"
        "  host chain (HostChain: crop + Detailer::run + paste, a submit each): %.1f ms wall, %.1f ms GPU (medians)\n"
        "  FrameChain::run (device-resident):                               %.1f ms wall, %.1f ms GPU (medians), "
        "%.0f submits, %.0f downloads a frame (median); %d of %zu frames differ\n",
        width, height, d.name.c_str(), frames.size(), opt.reps, ctx.device_name().c_str(), median(h_wall),
        median(h_gpu), median(c_wall), median(c_gpu), median(c_submits), median(c_downloads), mismatched, runs);
    results.push_back({{"bench", "frame-chain"},
                       {"width", width},
                       {"height", height},
                       {"database", d.name},
                       {"device", ctx.device_name()},
                       {"frames", runs},
                       {"host_wall_ms_median", median(h_wall)},
                       {"host_gpu_ms_median", median(h_gpu)},
                       {"chain_wall_ms_median", median(c_wall)},
                       {"chain_gpu_ms_median", median(c_gpu)},
                       {"chain_submits_median", median(c_submits)},
                       {"chain_downloads_median", median(c_downloads)},
                       {"frames_differing", mismatched}});

    // Detailization's colour variants (docs/detail.md, issue 14) against the
    // paper's on the same frames, interleaved frame by frame so that the
    // machine's drift falls on all alike: FrameChain::run wall medians.
    struct Variant {
      const char* name;
      DetailOptions o;
    };
    std::vector<Variant> vars(6);
    vars[0].name = "paper";
    vars[1].name = "shifted patches + luma Poisson";
    vars[1].o.shift_patches = vars[1].o.luma_poisson = true;
    vars[2].name = "shifted patches, no Poisson";
    vars[2].o.shift_patches = true;
    vars[2].o.seamless = false;
    vars[3].name = "no Poisson";
    vars[3].o.seamless = false;
    vars[4].name = "keep (the default)";
    vars[4].o = keep_teeth_options();
    vars[5].name = "keep + mean-removed search";
    vars[5].o = keep_teeth_options();
    vars[5].o.mean_removed_search = true;
    std::vector<std::vector<double>> vw(vars.size());
    for (const Variant& v : vars) chain.run(frames[0].raster.colour, frames[0].mask, frames[0].align, v.o);
    for (int rep = 0; rep < opt.reps; ++rep)
      for (const preview::SceneFrame& sf : frames)
        for (size_t k = 0; k < vars.size(); ++k) {
          const auto t = Clock::now();
          chain.run(sf.raster.colour, sf.mask, sf.align, vars[k].o);
          vw[k].push_back(ms_since(t));
        }
    for (size_t k = 0; k < vars.size(); ++k) {
      std::printf("  variant %-32s %.1f ms wall (median), %.2fx the paper's\n", vars[k].name, median(vw[k]),
                  median(vw[k]) / median(vw[0]));
      results.push_back({{"bench", "frame-chain-variant"},
                         {"database", d.name},
                         {"variant", vars[k].name},
                         {"chain_wall_ms_median", median(vw[k])},
                         {"ratio_to_paper", median(vw[k]) / median(vw[0])}});
    }
  }
}

}  // namespace im::bench
