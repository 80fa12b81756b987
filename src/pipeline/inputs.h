// The inputs of one animation (paper Fig. 3), found and loaded once for every
// command that renders it (preview, render, the benchmarks and the tests):
// given one by one, or as a dataset directory in make-dataset's layout
// (docs/formats.md).
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "formats/animation.h"
#include "formats/teeth.h"
#include "model/teeth_model.h"
#include "mouthdb/mouth_db.h"
#include "phonetics/planner.h"
#include "phonetics/syllables.h"
#include "preview/scene.h"
#include "teeth/teeth.h"
#include "tonguedb/tongue_db.h"

namespace im::pipeline {

struct InputFiles {
  std::filesystem::path animation, landmarks;  // landmarks empty: the glTF's extras
  std::filesystem::path teeth, teeth_landmarks;  // teeth_landmarks empty: dlib's detector
  std::filesystem::path syllables, tongue_db, wall;
  std::filesystem::path mouth_db;  // only its manifest's size and frame are read; empty: 241x201, version 1's frame
};

// A dataset directory's files: animation.glb, landmarks.json, teeth.png,
// teeth-landmarks.json, syllables.txt, tongue-db/, wall.png and, when it is
// there, mouth-db/. InputError when `dir` is not a directory.
InputFiles dataset_files(const std::filesystem::path& dir);

// Everything the inner-mouth scene is made of, loaded, checked and derived:
// the teeth extracted and modelled, the syllables planned onto the
// animation's frames against the tongue database's set sizes. InputError
// (one line naming the file and the field) on any bad input.
struct SceneInputs {
  InputFiles files;
  Animation anim;
  TeethInput teeth_in;
  teeth::TeethExtraction extraction;
  model::TeethModel teeth;
  TongueDb tongue_db;
  phon::Plan plan;
  Rgba8Image wall;
  int db_width = 241, db_height = 201;  // the mouth database's image size
  MouthFrame mouth_frame;               // and where its mouths sit

  // Scene options for a frame size: the database's size and frame filled in.
  preview::SceneOptions scene_options(int width, int height) const;
};
// Heap-allocated: a Scene keeps references into it.
std::unique_ptr<SceneInputs> load_scene_inputs(const InputFiles& files);

}  // namespace im::pipeline
