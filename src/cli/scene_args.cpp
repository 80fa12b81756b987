#include "cli/scene_args.h"

#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace im::cli {

void SceneArgs::add_to(CLI::App* c, const std::string& mouth_db_help) {
  auto* src = c->add_option_group("inputs", "--dataset DIR, or the inputs one by one");
  src->add_option("--dataset", dataset,
                  "A dataset directory (innermouth make-dataset): animation.glb, landmarks.json, teeth.png, "
                  "teeth-landmarks.json, syllables.txt, tongue-db/, wall.png, mouth-db/");
  src->add_option("--animation", animation, "The speech animation (glTF 2.0, .glb or .gltf)");
  src->require_option(1);
  c->add_option("--landmarks", landmarks, "Landmark sidecar JSON of the animation (default: the glTF extras)");
  c->add_option("--teeth", teeth, "Frontal teeth photo");
  c->add_option("--teeth-landmarks", teeth_landmarks, "iBUG-68 landmarks of the teeth photo (default: dlib)");
  c->add_option("--syllables", syllables, "Syllable file (\"te: 79\" per line)");
  c->add_option("--tongue-db", tongue_db, "Tongue database (directory or pack)");
  c->add_option("--wall", wall, "Inner mouth wall texture");
  c->add_option("--mouth-db", mouth_db, mouth_db_help);
}

pipeline::InputFiles SceneArgs::files() const {
  pipeline::InputFiles f;
  if (!dataset.empty()) {
    for (const std::string* s : {&landmarks, &teeth, &teeth_landmarks, &syllables, &tongue_db, &wall})
      if (!s->empty()) throw UsageError("--dataset: give either --dataset or the inputs one by one, not both");
    f = pipeline::dataset_files(dataset);
  } else {
    std::vector<std::pair<const char*, const std::string*>> need = {
        {"--teeth", &teeth}, {"--tongue-db", &tongue_db}, {"--wall", &wall}};
    if (syllables_required) need.insert(need.begin() + 1, {"--syllables", &syllables});
    for (const auto& [name, v] : need)
      if (v->empty()) throw UsageError(std::string(name) + ": required with --animation (or give --dataset)");
    f = {animation, landmarks, teeth, teeth_landmarks, syllables, tongue_db, wall, {}};
  }
  if (!mouth_db.empty()) f.mouth_db = mouth_db;
  return f;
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

void DetailChoice::add_to(CLI::App* c, const std::string& seamless_help, const std::string& default_preset) {
  preset = default_preset;
  c->add_option("--detail-colour", preset,
                "Detailization's behaviour: keep (the speaker's teeth kept: mean-shifted patches, the luminance-only "
                "transition on a boundary band where frame and patches agree) or paper (the paper's: database "
                "patches as found, per-channel transition on the mask's edge); docs/detail.md. The flags below "
                "override it one by one")
      ->check(CLI::IsMember({"keep", "paper"}))
      ->capture_default_str();
  c->add_flag("--no-seamless", no_seamless, seamless_help);
  c->add_option("--poisson-colour", poisson_colour,
                "The seamless transition's correction: rgb (per channel, the paper's) or luma (luminance only, "
                "the chroma stays the blend's); default: --detail-colour's")
      ->check(CLI::IsMember({"rgb", "luma"}));
  c->add_option("--patch-colour", patch_colour,
                "The blended patches' colour: database (as found, the paper's) or shifted (each moved to its query "
                "patch's mean colour: the frame's colour with the database's detail); default: --detail-colour's")
      ->check(CLI::IsMember({"database", "shifted"}));
  c->add_option("--patch-distance", patch_distance,
                "The patch search's distance: ssd (RGB sum of squared differences, the paper's) or mean-removed "
                "(the patches compared with their mean colours removed: a colour-normalised search, always brute "
                "force); default: --detail-colour's")
      ->check(CLI::IsMember({"ssd", "mean-removed"}));
  band_opt = c->add_option("--poisson-band", poisson_band,
                           "Move the seamless transition's boundary off the mask's edge: grow (> 0) or shrink (< 0) "
                           "the mask by this many database-frame pixels first; 0 is the paper's, 2 keep's")
                 ->check(CLI::Range(-8, 8));
  agree_opt = c->add_option("--poisson-agree", poisson_agree,
                            "Then grow the transition's region past the mask until the frame and the patches agree "
                            "within T levels (per channel) along its edge; -1 (off) is the paper's, 12 keep's")
                  ->check(CLI::Range(-1, 255));
}

DetailOptions DetailChoice::options() const {
  DetailOptions o = preset == "paper" ? paper_detail_options() : keep_teeth_options();
  o.seamless = !no_seamless;
  if (!poisson_colour.empty()) o.luma_poisson = poisson_colour == "luma";
  if (!patch_colour.empty()) o.shift_patches = patch_colour == "shifted";
  if (!patch_distance.empty()) o.mean_removed_search = patch_distance == "mean-removed";
  if (band_opt && band_opt->count() > 0) o.poisson_band = poisson_band;
  if (agree_opt && agree_opt->count() > 0) o.poisson_agree = poisson_agree;
  return o;
}

void check_detail_search(const DetailOptions& o, SearchMode m) {
  if (o.mean_removed_search && m == SearchMode::Pruned)
    throw UsageError("--search pruned: the mean-removed patch distance has no bounds to prune with; use --search auto "
                     "or exhaustive (it searches by brute force either way)");
}

void add_search_options(CLI::App* c, std::string& search, bool& exhaustive) {
  c->add_option("--search", search,
                "The exact patch search: pruned (bounds rule candidates out; the same answer), exhaustive (brute "
                "force), or auto (pruned, falling back to brute force for frames the bounds cannot narrow)")
      ->check(CLI::IsMember({"auto", "pruned", "exhaustive"}))
      ->capture_default_str();
  c->add_flag("--exhaustive", exhaustive, "Brute-force patch search on every frame (= --search exhaustive)");
}

SearchMode search_mode(const std::string& search, bool exhaustive) {
  if (exhaustive && search != "auto" && search != "exhaustive")
    throw UsageError("--exhaustive and --search " + search + " contradict each other");
  return exhaustive ? SearchMode::Exhaustive : parse_search_mode(search);
}

}  // namespace im::cli
