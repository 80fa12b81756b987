#include "pipeline/demo.h"

#include <cstdio>

#include "core/image.h"
#include "example/dlib_example.h"
#include "phonetics/planner.h"
#include "phonetics/syllables.h"
#include "pipeline/detail_job.h"
#include "pipeline/preview_job.h"
#include "synth/dataset.h"
#include "synth/sentence.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"

namespace im::pipeline {

void run_demo(const DemoJob& job, const Say& say_line) {
  auto say = [&](const std::string& s) { tell(say_line, s); };
  const std::filesystem::path& dir = job.out;
  const ExampleSummary ex = make_dlib_example(dir);
  say(format("innermouth: example in %s: %d database images, query %s (box %d), mask %d pixels", dir.c_str(),
             ex.db_images, ex.query_photo.c_str(), ex.query_box, ex.mask_pixels));

  // The synthetic speaker: every input of the method, generated.
  synth::DatasetOptions dopt;
  dopt.out = dir / "dataset";
  dopt.force = true;  // the demo's own output: regenerate it
  const auto rep = synth::make_dataset(dopt, [&](const std::string& s) { say("make-dataset: " + s); });
  say(format("innermouth: synthetic speaker in %s (%.1f s); look at %s", dopt.out.c_str(), rep.seconds_total,
             (dopt.out / "contact.png").c_str()));

  // Its tongue schedule (paper 5.2), from its syllables and tongue database.
  const auto syl = load_syllable_file(dopt.out / "syllables.txt", synth::kFrames);
  const phon::Plan plan = phon::plan_tongue(syl, synth::kFrames, shapes_from_db(load_tongue_db(dopt.out / "tongue-db")));
  write_text_atomic(dir / "plan.json", phon::plan_to_json(plan));
  std::string names;
  for (const auto& c : plan.combinations) names += (names.empty() ? "" : ", ") + c.name;
  say("innermouth: tongue schedule " + (dir / "plan.json").string() + " (" + names + ")");

  // The quasi-3D inner mouth rasterised inside the animated face (paper 5).
  if (job.cpu) {
    say("innermouth: --cpu: the inner-mouth preview is skipped (the raster pass runs on Vulkan only)");
  } else {
    PreviewJob pj;
    pj.inputs = dataset_files(dopt.out);
    pj.out = dir / "preview";
    pj.view = {true, 33, 0};  // the head is turned 33 degrees while it speaks: look at it from the front
    pj.device = job.device;
    pj.force = true;
    run_preview(pj);
    say("innermouth: inner-mouth preview of every frame in " + pj.out.string() + " (colour/, mask/, mouth/, ...)");
  }

  // Detailization of the real example (paper 6).
  DetailJob dj;
  dj.input = dir / "query.png";
  dj.mask = dir / "mask.png";
  dj.mouth_db = dir / "mouth-db";
  dj.out = dir / "result.png";
  dj.nnf = dir / "nnf.csv";
  dj.before_after = dir / "before-after.png";
  dj.cpu = job.cpu;
  dj.device = job.device;
  run_detail(dj, say_line);
  say("innermouth: wrote " + dj.out.string() + " and " + dj.before_after.string());
}

}  // namespace im::pipeline
