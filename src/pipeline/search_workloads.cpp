// The patch-search benchmark's real workloads (search_workloads.h).
#include "pipeline/search_workloads.h"

#include <memory>
#include <stdexcept>

#include "composite/mouth_warp.h"
#include "example/dlib_example.h"
#include "pipeline/inputs.h"
#include "preview/scene.h"
#include "vk/context.h"

namespace fs = std::filesystem;

namespace im::pipeline {

SearchWorkload speaker_workload(const vk::Context& ctx, const fs::path& dataset, int width, int height,
                                int max_frames) {
  SearchWorkload w;
  const std::unique_ptr<SceneInputs> in = load_scene_inputs(dataset_files(dataset));
  w.db = load_mouth_db(dataset / "mouth-db");
  w.name = "speaker N=" + std::to_string(w.db.count());
  const Grid g = Grid::for_size(w.db.width, w.db.height);
  preview::Scene scene(ctx, in->anim, in->teeth, in->tongue_db, in->plan, in->wall, in->scene_options(width, height));
  for (int f = 0; f < in->anim.frames(); ++f) {
    if (max_frames > 0 && int(w.frames.size()) >= max_frames) break;
    preview::SceneFrame sf = scene.render(f, preview::View{true, 33, 0});
    if (sf.mask_pixels == 0) continue;
    SearchFrame q;
    q.frame = f;
    q.crop = composite::crop_ref(sf.raster.colour, sf.align);
    const std::vector<uint8_t> m = composite::crop_mask_ref(sf.mask, sf.raster.colour.width, sf.raster.colour.height, sf.align);
    q.queries = searched_patches(g, m.data());
    if (q.queries.empty()) continue;
    w.frames.push_back(std::move(q));
  }
  if (w.frames.empty()) throw std::runtime_error("speaker workload: no frame of " + dataset.string() + " shows the inner mouth");
  return w;
}

SearchWorkload example_workload(const fs::path& dir) {
  if (!fs::exists(dir / "query.png")) make_dlib_example(dir);
  SearchWorkload w;
  w.db = load_mouth_db(dir / "mouth-db");
  w.name = "real photos N=" + std::to_string(w.db.count());
  SearchFrame q;
  q.crop = read_image(dir / "query.png");
  const std::vector<uint8_t> m = read_mask(dir / "mask.png", w.db.width, w.db.height);
  q.queries = searched_patches(Grid::for_size(w.db.width, w.db.height), m.data());
  w.frames.push_back(std::move(q));
  return w;
}

}  // namespace im::pipeline
