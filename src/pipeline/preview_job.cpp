#include "pipeline/preview_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "composite/mouth_align.h"
#include "core/error.h"
#include "core/frame_range.h"
#include "core/staged_dir.h"
#include "pipeline/device.h"
#include "pipeline/teeth_job.h"
#include "vk/context.h"

namespace im::pipeline {

namespace fs = std::filesystem;

namespace {

nlohmann::json mat23(const glm::mat3& m) { return {{m[0][0], m[1][0], m[2][0]}, {m[0][1], m[1][1], m[2][1]}}; }

// frames.json's header (docs/formats.md "Preview").
nlohmann::ordered_json frames_json(const PreviewJob& job, const SceneInputs& in, const vk::Context& ctx,
                                   const preview::Scene& scene) {
  nlohmann::ordered_json fj;
  fj["format"] = "innermouth-preview";
  fj["version"] = 1;
  fj["animation"] = job.inputs.animation.string();
  fj["width"] = job.width;
  fj["height"] = job.height;
  fj["camera"] = job.view.orbit || !in.anim.has_camera() ? "orbit" : "gltf";
  fj["view"] = {job.view.yaw_deg, job.view.pitch_deg};
  fj["device"] = ctx.device_name();
  fj["rig"] = {{"rest_frame", scene.rig().rest_frame()}, {"metres_per_eye_unit", scene.rig().scale()},
               {"ans_to_upper_tip", scene.rig().ans_distance()}, {"chin_to_lower_tip", scene.rig().chin_distance()}};
  fj["ids"] = {{"0", "none"}, {"1", "face"}, {"2", "upper teeth"}, {"3", "lower teeth"}, {"4", "tongue"}, {"5", "wall"}};
  return fj;
}

// One frame's entry of frames.json.
// `tongue`: the tongue image's file ("" when none is shown).
nlohmann::ordered_json frame_json(const preview::SceneFrame& sf, const std::string& file, const std::string& tongue) {
  nlohmann::ordered_json j;
  j["frame"] = sf.frame;
  j["file"] = file;
  j["mask_pixels"] = sf.mask_pixels;
  j["to_db"] = mat23(sf.align.to_db);
  j["to_frame"] = mat23(sf.align.to_frame);
  j["upper_tip"] = {sf.upper_tip.x, sf.upper_tip.y, sf.upper_tip.z};
  j["lower_tip"] = {sf.lower_tip.x, sf.lower_tip.y, sf.lower_tip.z};
  if (sf.tongue_image >= 0)
    j["tongue"] = {{"image", tongue}, {"curl", sf.curl}, {"z_tip", sf.tongue.z_tip},
                   {"mu", sf.tongue.mu}, {"x_tip", sf.tongue.x_tip}};
  else
    j["tongue"] = nullptr;
  j["gpu_ms"] = sf.raster.gpu_ms;
  return j;
}

}  // namespace

namespace {
constexpr uint8_t kIdPalette[6][3] = {{0, 0, 0},       {110, 110, 110}, {255, 255, 255},
                                      {120, 190, 255}, {230, 40, 40},   {140, 80, 30}};
}  // namespace

Rgba8Image ids_palette_image(const std::vector<uint8_t>& ids, int width, int height) {
  Rgba8Image img(width, height);
  for (size_t i = 0; i < ids.size() && i < size_t(width) * height; ++i) {
    const uint32_t id = ids[i] < 6 ? ids[i] : 0;
    uint8_t* p = img.px.data() + i * 4;
    p[0] = kIdPalette[id][0];
    p[1] = kIdPalette[id][1];
    p[2] = kIdPalette[id][2];
    p[3] = 255;
  }
  return img;
}

Rgba8Image ids_image(const raster::Frame& f) {
  std::vector<uint8_t> ids(f.ids.size());
  for (size_t i = 0; i < f.ids.size(); ++i) ids[i] = f.ids[i] < 6 ? uint8_t(f.ids[i]) : 0;
  return ids_palette_image(ids, f.width, f.height);
}

std::vector<uint8_t> read_ids_image(const std::filesystem::path& path, int width, int height) {
  const Rgba8Image img = read_image(path);
  if (img.width != width || img.height != height)
    throw InputError(where(path.string(), "size",
                           "expected " + std::to_string(width) + "x" + std::to_string(height) + ", got " +
                               std::to_string(img.width) + "x" + std::to_string(img.height)));
  std::vector<uint8_t> ids(size_t(width) * height);
  for (size_t i = 0; i < ids.size(); ++i) {
    const uint8_t* p = &img.px[i * 4];
    int id = -1;
    for (int k = 0; k < 6 && id < 0; ++k)
      if (p[0] == kIdPalette[k][0] && p[1] == kIdPalette[k][1] && p[2] == kIdPalette[k][2]) id = k;
    if (id < 0)
      throw InputError(where(path.string(), "pixel (" + std::to_string(i % size_t(width)) + "," +
                                                std::to_string(i / size_t(width)) + ")",
                             "not a colour of the object-id palette (docs/formats.md)"));
    ids[i] = uint8_t(id);
  }
  return ids;
}

std::vector<uint16_t> depth16(const std::vector<float>& depth) {
  std::vector<uint16_t> d16(depth.size());
  for (size_t i = 0; i < d16.size(); ++i) d16[i] = uint16_t(std::lround(std::clamp(depth[i], 0.0f, 1.0f) * 65535.0f));
  return d16;
}

void run_preview(const PreviewJob& job, const Say& say) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::unique_ptr<SceneInputs> in = load_scene_inputs(job.inputs);
  const std::vector<int> frames = parse_frame_range(job.frames, in->anim.frames());
  StagedDir out(job.out, job.force);
  const teeth::TeethExtraction& ex = in->extraction;
  tell(say, format("innermouth preview: %d frames of %s, teeth %s (%s), %zu tongue combinations; inputs read in %.1f s",
             in->anim.frames(), job.inputs.animation.c_str(), job.inputs.teeth.c_str(),
             ex.lower.found ? "both rows" : "upper row only", in->plan.combinations.size(),
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));

  vk::Context ctx(context_options(job.device));
  preview::Scene scene(ctx, in->anim, in->teeth, in->tongue_db, in->plan, in->wall,
                       in->scene_options(job.width, job.height));

  write_teeth_outputs(out / "teeth", in->teeth_in, ex, in->teeth, job.inputs.teeth.filename().string(),
                      /*with_gltf=*/false);
  for (const char* sub : {"colour", "mask", "ids", "depth", "mouth", "mouth-mask", "mouth-ids"})
    fs::create_directories(out / sub);

  nlohmann::ordered_json fj = frames_json(job, *in, ctx, scene);
  nlohmann::ordered_json entries = nlohmann::ordered_json::array();
  double gpu_total = 0;
  const auto tr = std::chrono::steady_clock::now();
  for (size_t k = 0; k < frames.size(); ++k) {
    const int f = frames[k];
    const preview::SceneFrame sf = scene.render(f, job.view);
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", f);
    write_image_atomic(out / "colour" / name, sf.raster.colour);
    write_grey_atomic(out / "mask" / name, job.width, job.height, sf.mask.data());
    write_image_atomic(out / "ids" / name, ids_image(sf.raster));
    write_grey16_atomic(out / "depth" / name, job.width, job.height, depth16(sf.raster.depth).data());
    write_image_atomic(out / "mouth" / name, composite::crop_to_db(sf.raster.colour, sf.align));
    const std::vector<uint8_t> mm = composite::crop_mask_to_db(sf.mask, job.width, job.height, sf.align);
    write_grey_atomic(out / "mouth-mask" / name, sf.align.db_width, sf.align.db_height, mm.data());
    {
      std::vector<uint8_t> ids8(sf.raster.ids.size());
      for (size_t i = 0; i < ids8.size(); ++i) ids8[i] = sf.raster.ids[i] < 6 ? uint8_t(sf.raster.ids[i]) : 0;
      write_image_atomic(out / "mouth-ids" / name,
                         ids_palette_image(composite::crop_mask_to_db(ids8, job.width, job.height, sf.align),
                                           sf.align.db_width, sf.align.db_height));
    }
    const std::string tongue = sf.tongue_image >= 0 ? tongue_image_file(in->tongue_db, sf.tongue_image) : "";
    entries.push_back(frame_json(sf, name, tongue));
    gpu_total += std::max(0.0, sf.raster.gpu_ms);
    tell(say, format("[%zu/%zu] frame %d: mask %d px, tongue %s, GPU %.1f ms", k + 1, frames.size(), f, sf.mask_pixels,
               sf.tongue_image >= 0 ? tongue.c_str() : "none",
               sf.raster.gpu_ms));
  }
  fj["frames"] = entries;
  write_text_atomic(out / "frames.json", fj.dump(1) + "\n");
  check_validation(ctx);
  out.commit();
  tell(say, format("innermouth preview: %zu frames in %.1f s (GPU %.1f ms a frame) -> %s", frames.size(),
             std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count(),
             gpu_total / double(frames.size()), out.out().c_str()));
}

}  // namespace im::pipeline
