// innermouth-bench raster: the inner-mouth raster pass of issue 5 (face
// morphed and skinned in the vertex shader, ten-layer teeth, displaced
// tongue, wall; colour + ids + depth read back) on the synthetic speaker,
// frame after frame. Target: 1280x720 at >= 20 frames/s on lavapipe on the
// 2-core machine, with the per-frame GPU time from timestamps.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "bench.h"
#include "pipeline/inputs.h"
#include "preview/scene.h"
#include "synth/dataset.h"
#include "vk/context.h"

namespace fs = std::filesystem;

namespace im::bench {

void bench_raster(const Options& opt, nlohmann::json& results, int width, int height) {
  const ScratchDir scratch("raster");
  const fs::path& dir = scratch.path();
  synth::DatasetOptions o;
  o.out = dir / "ds";
  o.mouth_images = 11;  // the mouth database is not used here
  std::printf("raster: generating the synthetic speaker ...\n");
  synth::make_dataset(o);
  const std::unique_ptr<pipeline::SceneInputs> in = pipeline::load_scene_inputs(pipeline::dataset_files(o.out));
  const Animation& anim = in->anim;
  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);
  const auto t_setup = Clock::now();
  preview::Scene scene(ctx, anim, in->teeth, in->tongue_db, in->plan, in->wall, in->scene_options(width, height));
  const double setup_ms = ms_since(t_setup);
  const preview::View views[2] = {{}, {true, 30, 12}};
  const char* view_names[2] = {"0,0", "30,12"};
  const int frames = opt.quick ? 20 : anim.frames();
  scene.render(frames / 2, views[0]);  // warm-up: the tongue pipeline, first uploads
  for (int v = 0; v < 2; ++v) {
    std::vector<double> gpu, pass, wall_ms, setup;
    for (int rep = 0; rep < opt.reps; ++rep)
      for (int f = 0; f < frames; ++f) {
        const auto t = Clock::now();
        const preview::SceneFrame sf = scene.render(f, views[v]);
        wall_ms.push_back(ms_since(t));
        gpu.push_back(sf.raster.gpu_ms);
        pass.push_back(sf.raster.pass_ms);
        setup.push_back(sf.cpu_ms);
      }
    const double g = median(gpu), w = median(wall_ms);
    std::sort(wall_ms.begin(), wall_ms.end());
    const double p90 = wall_ms[size_t(0.9 * double(wall_ms.size() - 1))];
    std::printf(
        "raster %dx%d view %s on %s: %d frames x %d: GPU %.1f ms a frame (median, timestamps: render pass %.1f + "
        "read-back copies), %.1f ms wall (median; p90 %.1f) = %.1f frames/s; host setup %.2f ms; scene setup %.0f "
        "ms\n",
        width, height, view_names[v], ctx.device_name().c_str(), frames, opt.reps, g, median(pass), w, p90, 1000.0 / w,
        median(setup), setup_ms);
    results.push_back({{"bench", "raster"},
                       {"width", width},
                       {"height", height},
                       {"view", view_names[v]},
                       {"device", ctx.device_name()},
                       {"frames", frames * opt.reps},
                       {"gpu_ms_median", g},
                       {"render_pass_ms_median", median(pass)},
                       {"wall_ms_median", w},
                       {"wall_ms_p90", p90},
                       {"fps", 1000.0 / w},
                       {"host_setup_ms_median", median(setup)},
                       {"scene_setup_ms", setup_ms}});
  }
}

}  // namespace im::bench
