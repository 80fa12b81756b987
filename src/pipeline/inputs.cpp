#include "pipeline/inputs.h"

#include "core/error.h"
#include "tonguedb/schedule.h"

namespace im::pipeline {

namespace fs = std::filesystem;

InputFiles dataset_files(const fs::path& d) {
  std::error_code ec;
  if (!fs::is_directory(d, ec)) throw InputError(where(d.string(), "", "not a directory"));
  InputFiles f;
  f.animation = d / "animation.glb";
  f.landmarks = d / "landmarks.json";
  f.teeth = d / "teeth.png";
  f.teeth_landmarks = d / "teeth-landmarks.json";
  f.syllables = d / "syllables.txt";
  f.tongue_db = d / "tongue-db";
  f.wall = d / "wall.png";
  if (fs::exists(d / "mouth-db", ec)) f.mouth_db = d / "mouth-db";
  return f;
}

std::unique_ptr<SceneInputs> load_scene_inputs(const InputFiles& f) {
  auto in = std::make_unique<SceneInputs>();
  in->files = f;
  in->anim = load_animation(f.animation, f.landmarks);
  in->teeth_in = load_teeth(f.teeth, f.teeth_landmarks);
  in->extraction = teeth::extract_teeth(in->teeth_in);
  in->teeth = model::build_teeth_model(in->extraction);
  const auto syllables = load_syllable_file(f.syllables, in->anim.frames());
  in->tongue_db = load_tongue_db_any(f.tongue_db);
  in->plan = phon::plan_tongue(syllables, in->anim.frames(), shapes_from_db(in->tongue_db));
  in->wall = load_wall(f.wall);
  if (!f.mouth_db.empty()) {
    const MouthDb m = load_mouth_db_manifest(f.mouth_db);
    in->db_width = m.width;
    in->db_height = m.height;
    in->mouth_frame = m.frame;
  }
  return in;
}

preview::SceneOptions SceneInputs::scene_options(int width, int height) const {
  preview::SceneOptions so;
  so.width = width;
  so.height = height;
  so.db_width = db_width;
  so.db_height = db_height;
  so.mouth_frame = mouth_frame;
  return so;
}

}  // namespace im::pipeline
