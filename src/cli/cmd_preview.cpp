// `innermouth preview`: the quasi-3D inner mouth rasterised inside the
// animated face, frame by frame (issue 5): colour, inner-mouth mask, object
// ids, depth, and the mouth cropped and aligned to the mouth database's
// frame with its mask (ready for `innermouth detail --input DIR/mouth --mask
// DIR/mouth-mask`), plus frames.json with every frame's transform and pose.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "core/staged_dir.h"
#include "formats/animation.h"
#include "formats/syllables.h"
#include "formats/teeth.h"
#include "model/teeth_model.h"
#include "pack/databases.h"
#include "phonetics/planner.h"
#include "preview/scene.h"
#include "teeth/teeth.h"
#include "tonguedb/tongue_db.h"
#include "vk/context.h"

namespace fs = std::filesystem;

namespace im::cli {

namespace {

// "A-B" (inclusive), "A" or "A-" (to the end).
void parse_frames(const std::string& s, int frames, int& first, int& last) {
  first = 0;
  last = frames - 1;
  if (s.empty()) return;
  auto num = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos || t.size() > 9)
      throw UsageError("--frames: expected A-B with frame numbers, got \"" + s + "\"");
    return std::stoi(t);
  };
  const size_t dash = s.find('-');
  if (dash == std::string::npos) {
    first = last = num(s);
  } else {
    first = num(s.substr(0, dash));
    last = dash + 1 == s.size() ? frames - 1 : num(s.substr(dash + 1));
  }
  if (first > last) throw UsageError("--frames: " + s + " is empty (A > B)");
  if (last >= frames)
    throw UsageError("--frames: " + s + " goes past the animation's last frame " + std::to_string(frames - 1));
}

void parse_view(const std::string& s, preview::View& v) {
  if (s.empty()) return;
  const size_t comma = s.find(',');
  char* end = nullptr;
  const std::string ys = s.substr(0, comma), ps = comma == std::string::npos ? "0" : s.substr(comma + 1);
  const double y = std::strtod(ys.c_str(), &end);
  if (ys.empty() || *end) throw UsageError("--view: expected yaw,pitch in degrees, got \"" + s + "\"");
  const double p = std::strtod(ps.c_str(), &end);
  if (ps.empty() || *end) throw UsageError("--view: expected yaw,pitch in degrees, got \"" + s + "\"");
  if (!std::isfinite(y) || !std::isfinite(p) || std::fabs(y) > 180 || std::fabs(p) > 89)
    throw UsageError("--view: yaw must be within [-180, 180] and pitch within [-89, 89] degrees");
  v.orbit = true;
  v.yaw_deg = float(y);
  v.pitch_deg = float(p);
}

void parse_size(const std::string& s, int& w, int& h) {
  const size_t x = s.find('x');
  auto bad = [&] { return UsageError("--size: expected WxH (16..8192 each), got \"" + s + "\""); };
  if (x == std::string::npos) throw bad();
  const std::string ws = s.substr(0, x), hs = s.substr(x + 1);
  if (ws.empty() || hs.empty() || ws.find_first_not_of("0123456789") != std::string::npos ||
      hs.find_first_not_of("0123456789") != std::string::npos || ws.size() > 5 || hs.size() > 5)
    throw bad();
  w = std::stoi(ws);
  h = std::stoi(hs);
  if (w < 16 || h < 16 || w > 8192 || h > 8192) throw bad();
}

// Object ids as colours for looking at: black none, grey face, white upper
// teeth, light blue lower teeth, red tongue, brown wall.
Rgba8Image ids_image(const raster::Frame& f) {
  static const uint8_t pal[6][3] = {{0, 0, 0}, {110, 110, 110}, {255, 255, 255}, {120, 190, 255}, {230, 40, 40},
                                    {140, 80, 30}};
  Rgba8Image img(f.width, f.height);
  for (size_t i = 0; i < f.ids.size(); ++i) {
    const uint32_t id = f.ids[i] < 6 ? f.ids[i] : 0;
    uint8_t* p = img.px.data() + i * 4;
    p[0] = pal[id][0];
    p[1] = pal[id][1];
    p[2] = pal[id][2];
    p[3] = 255;
  }
  return img;
}

nlohmann::json mat23(const glm::mat3& m) {
  return {{m[0][0], m[1][0], m[2][0]}, {m[0][1], m[1][1], m[2][1]}};
}

std::string tongue_file(const TongueDb& db, int image) {
  for (const TongueDb::Set& s : db.sets) {
    if (image < s.first_image || image >= s.first_image + s.count()) continue;
    int k = image - s.first_image;
    for (TonguePart p : {TonguePart::kIn, TonguePart::kPeak, TonguePart::kOut}) {
      const auto& files = s.part(p);
      if (k < int(files.size())) return files[size_t(k)];
      k -= int(files.size());
    }
  }
  return "";
}

}  // namespace

Runner setup_preview(CLI::App& app) {
  auto a = std::make_shared<PreviewArgs>();
  auto* c = app.add_subcommand(
      "preview", "Rasterise the quasi-3D teeth, tongue and wall inside the animated face (paper 5) and write, per "
                 "frame, DIR/colour/, mask/ (inner mouth between the lips), ids/, depth/ (16-bit), mouth/ and "
                 "mouth-mask/ (cropped and aligned to the mouth database's 241x201 frame) and DIR/frames.json");
  auto* src = c->add_option_group("inputs", "--dataset DIR, or the five inputs one by one");
  src->add_option("--dataset", a->dataset,
                  "A dataset directory (innermouth make-dataset): animation.glb, landmarks.json, teeth.png, "
                  "teeth-landmarks.json, syllables.txt, tongue-db/, wall.png");
  src->add_option("--animation", a->animation, "The speech animation (glTF 2.0, .glb or .gltf)");
  c->add_option("--landmarks", a->landmarks, "Landmark sidecar JSON of the animation (default: the glTF extras)");
  c->add_option("--teeth", a->teeth, "Frontal teeth photo");
  c->add_option("--teeth-landmarks", a->teeth_landmarks, "iBUG-68 landmarks of the teeth photo (default: dlib)");
  c->add_option("--syllables", a->syllables, "Syllable file (\"te: 79\" per line)");
  c->add_option("--tongue-db", a->tongue_db, "Tongue database (directory or pack)");
  c->add_option("--wall", a->wall, "Inner mouth wall texture");
  src->require_option(1);
  c->add_option("--out", a->out, "Output directory (written in full or not at all)")->required();
  c->add_option("--frames", a->frames, "Frames A-B (inclusive; \"A\", \"A-\" too); default: all");
  c->add_option("--view", a->view,
                "yaw,pitch in degrees: orbit the camera about the mouth (default: the glTF camera, else 0,0)");
  c->add_option("--size", a->size, "Frame size WxH")->capture_default_str();
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_flag("--force", a->force, "Replace --out if it exists");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    return run_preview(*a);
  };
}

int run_preview(const PreviewArgs& args) {
  PreviewArgs a = args;  // --dataset fills in the inputs
    if (!a.dataset.empty()) {
      for (const std::string* s : {&a.landmarks, &a.teeth, &a.teeth_landmarks, &a.syllables, &a.tongue_db, &a.wall})
        if (!s->empty()) throw UsageError("--dataset: give either --dataset or the inputs one by one, not both");
      const fs::path d = a.dataset;
      if (!fs::is_directory(d)) throw InputError(where(a.dataset, "", "not a directory"));
      a.animation = (d / "animation.glb").string();
      a.landmarks = (d / "landmarks.json").string();
      a.teeth = (d / "teeth.png").string();
      a.teeth_landmarks = (d / "teeth-landmarks.json").string();
      a.syllables = (d / "syllables.txt").string();
      a.tongue_db = (d / "tongue-db").string();
      a.wall = (d / "wall.png").string();
    } else {
      const std::pair<const char*, std::string*> need[] = {
          {"--teeth", &a.teeth}, {"--syllables", &a.syllables}, {"--tongue-db", &a.tongue_db}, {"--wall", &a.wall}};
      for (const auto& [name, v] : need)
        if (v->empty()) throw UsageError(std::string(name) + ": required with --animation (or give --dataset)");
    }
    int width = 0, height = 0;
    parse_size(a.size, width, height);
    preview::View view;
    parse_view(a.view, view);
    auto say = [&](const char* fmt, auto... args) {
      if (!a.quiet) std::fprintf(stderr, fmt, args...);
    };

    const auto t0 = std::chrono::steady_clock::now();
    const Animation anim = load_animation(a.animation, a.landmarks);
    int first = 0, last = 0;
    parse_frames(a.frames, anim.frames(), first, last);
    StagedDir out(a.out, a.force);
    const TeethInput tin = load_teeth(a.teeth, a.teeth_landmarks);
    const teeth::TeethExtraction ex = teeth::extract_teeth(tin);
    const model::TeethModel teeth = model::build_teeth_model(ex);
    const auto syl = load_syllable_file(a.syllables, anim.frames());
    const TongueDb db = load_tongue_db_any(a.tongue_db);
    const phon::Plan plan = phon::plan_tongue(syl, anim.frames(), phon::shapes_from_db(db));
    const Rgba8Image wall = load_wall(a.wall);
    say("innermouth preview: %d frames of %s, teeth %s (%s), %zu tongue combinations; inputs read in %.1f s\n",
        anim.frames(), a.animation.c_str(), a.teeth.c_str(), ex.lower.found ? "both rows" : "upper row only",
        plan.combinations.size(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

    vk::ContextOptions o;
    o.device = a.device;
    o.validation = std::getenv("INNERMOUTH_VALIDATION") ? vk::Validation::Required : vk::Validation::Off;
    vk::Context ctx(o);
    preview::SceneOptions so;
    so.width = width;
    so.height = height;
    preview::Scene scene(ctx, anim, teeth, db, plan, wall, so);

    fs::create_directories(out / "teeth");
    write_image_atomic(out / "teeth" / "upper.png", ex.upper.texture);
    if (ex.lower.found) write_image_atomic(out / "teeth" / "lower.png", ex.lower.texture);
    write_image_atomic(out / "teeth" / "overlay.png", teeth::draw_overlay(tin.image, ex));
    write_text_atomic(out / "teeth" / "teeth.json", teeth_summary_json(ex, teeth, fs::path(a.teeth).filename().string()));
    for (const char* sub : {"colour", "mask", "ids", "depth", "mouth", "mouth-mask"}) fs::create_directories(out / sub);

    nlohmann::ordered_json fj;
    fj["format"] = "innermouth-preview";
    fj["version"] = 1;
    fj["animation"] = a.animation;
    fj["width"] = width;
    fj["height"] = height;
    fj["camera"] = view.orbit || !anim.has_camera() ? "orbit" : "gltf";
    fj["view"] = {view.yaw_deg, view.pitch_deg};
    fj["device"] = ctx.device_name();
    fj["rig"] = {{"rest_frame", scene.rig().rest_frame()}, {"metres_per_eye_unit", scene.rig().scale()},
                 {"ans_to_upper_tip", scene.rig().ans_distance()}, {"chin_to_lower_tip", scene.rig().chin_distance()}};
    fj["ids"] = {{"0", "none"}, {"1", "face"}, {"2", "upper teeth"}, {"3", "lower teeth"}, {"4", "tongue"}, {"5", "wall"}};
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    double gpu_total = 0;
    const auto tr = std::chrono::steady_clock::now();
    for (int f = first; f <= last; ++f) {
      const preview::SceneFrame sf = scene.render(f, view);
      char name[32];
      std::snprintf(name, sizeof name, "%04d.png", f);
      write_image_atomic(out / "colour" / name, sf.raster.colour);
      write_grey_atomic(out / "mask" / name, width, height, sf.mask.data());
      write_image_atomic(out / "ids" / name, ids_image(sf.raster));
      std::vector<uint16_t> d16(sf.raster.depth.size());
      for (size_t i = 0; i < d16.size(); ++i)
        d16[i] = uint16_t(std::lround(std::clamp(sf.raster.depth[i], 0.0f, 1.0f) * 65535.0f));
      write_grey16_atomic(out / "depth" / name, width, height, d16.data());
      write_image_atomic(out / "mouth" / name, preview::crop_to_db(sf.raster.colour, sf.align));
      const std::vector<uint8_t> mm = preview::crop_mask_to_db(sf.mask, width, height, sf.align);
      write_grey_atomic(out / "mouth-mask" / name, sf.align.db_width, sf.align.db_height, mm.data());
      nlohmann::ordered_json j;
      j["frame"] = f;
      j["file"] = name;
      j["mask_pixels"] = sf.mask_pixels;
      j["to_db"] = mat23(sf.align.to_db);
      j["to_frame"] = mat23(sf.align.to_frame);
      j["upper_tip"] = {sf.upper_tip.x, sf.upper_tip.y, sf.upper_tip.z};
      j["lower_tip"] = {sf.lower_tip.x, sf.lower_tip.y, sf.lower_tip.z};
      if (sf.tongue_image >= 0)
        j["tongue"] = {{"image", tongue_file(db, sf.tongue_image)}, {"curl", sf.curl}, {"z_tip", sf.tongue.z_tip},
                       {"mu", sf.tongue.mu}, {"x_tip", sf.tongue.x_tip}};
      else
        j["tongue"] = nullptr;
      j["gpu_ms"] = sf.raster.gpu_ms;
      frames.push_back(j);
      gpu_total += std::max(0.0, sf.raster.gpu_ms);
      say("[%d/%d] frame %d: mask %d px, tongue %s, GPU %.1f ms\n", f - first + 1, last - first + 1, f,
          sf.mask_pixels, sf.tongue_image >= 0 ? tongue_file(db, sf.tongue_image).c_str() : "none", sf.raster.gpu_ms);
    }
    fj["frames"] = frames;
    write_text_atomic(out / "frames.json", fj.dump(1) + "\n");
    if (ctx.validation_errors() > 0) {
      std::fprintf(stderr, "innermouth: %d Vulkan validation error(s); last: %s\n", ctx.validation_errors(),
                   ctx.last_validation_error().c_str());
      return kExitDevice;
    }
    out.commit();
    const int n = last - first + 1;
    say("innermouth preview: %d frames in %.1f s (GPU %.1f ms a frame) -> %s\n", n,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count(), gpu_total / n,
        out.out().c_str());
    return kExitOk;
}

}  // namespace im::cli
