// `innermouth preview`: parses the arguments into a pipeline::PreviewJob
// (src/pipeline/preview_job.h does the work): the quasi-3D inner mouth
// rasterised inside the animated face, frame by frame (issue 5).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "pipeline/inputs.h"
#include "pipeline/preview_job.h"

namespace im::cli {

namespace {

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

}  // namespace

Runner setup_preview(CLI::App& app) {
  struct Args {
    std::string dataset, animation, landmarks, teeth, teeth_landmarks, syllables, tongue_db, wall, mouth_db, out,
        frames, view, size = "1280x720", device;
    bool force = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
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
  c->add_option("--mouth-db", a->mouth_db,
                "Mouth database (directory or pack) whose frame the mouth crops are aligned to (its manifest only; "
                "default: the dataset's mouth-db/, else 241x201 with version 1's frame)");
  src->require_option(1);
  c->add_option("--out", a->out, "Output directory (written in full or not at all)")->required();
  c->add_option("--frames", a->frames,
                "Frames, OpenImageIO's sequence syntax: 7, 10-59, 1-100x5, 3,7,20-30, or A- (to the end); default: all");
  c->add_option("--view", a->view,
                "yaw,pitch in degrees: orbit the camera about the mouth (default: the glTF camera, else 0,0)");
  c->add_option("--size", a->size, "Frame size WxH")->capture_default_str();
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_flag("--force", a->force, "Replace --out if it exists");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    pipeline::PreviewJob job;
    if (!a->dataset.empty()) {
      for (const std::string* s :
           {&a->landmarks, &a->teeth, &a->teeth_landmarks, &a->syllables, &a->tongue_db, &a->wall})
        if (!s->empty()) throw UsageError("--dataset: give either --dataset or the inputs one by one, not both");
      job.inputs = pipeline::dataset_files(a->dataset);
    } else {
      const std::pair<const char*, std::string*> need[] = {
          {"--teeth", &a->teeth}, {"--syllables", &a->syllables}, {"--tongue-db", &a->tongue_db}, {"--wall", &a->wall}};
      for (const auto& [name, v] : need)
        if (v->empty()) throw UsageError(std::string(name) + ": required with --animation (or give --dataset)");
      job.inputs = {a->animation, a->landmarks, a->teeth, a->teeth_landmarks, a->syllables, a->tongue_db, a->wall, {}};
    }
    if (!a->mouth_db.empty()) job.inputs.mouth_db = a->mouth_db;
    parse_size(a->size, job.width, job.height);
    parse_view(a->view, job.view);
    job.out = a->out;
    job.frames = a->frames;
    job.device = a->device;
    job.force = a->force;
    pipeline::run_preview(job, say_unless(a->quiet));
    return kExitOk;
  };
}

}  // namespace im::cli
