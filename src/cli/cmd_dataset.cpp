// `innermouth make-dataset`: the synthetic speaker (src/synth/dataset.h).
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "synth/dataset.h"

namespace im::cli {

Runner setup_dataset(CLI::App& app) {
  auto o = std::make_shared<synth::DatasetOptions>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto* c = app.add_subcommand(
      "make-dataset",
      "Generate the synthetic speaker: animation.glb + landmarks.json, teeth.png + teeth-landmarks.json, "
      "tongue-db/ (149 combinations), mouth-db/, wall.png, syllables.txt and contact.png. Deterministic: the "
      "same seed gives the same bytes. Demo and test material, not real data");
  c->add_option("--out", *out, "Output directory (must not exist unless --force)")->required();
  c->add_option("--seed", o->seed, "Seed (0 .. 2^64 - 1)")->check(CLI::NonNegativeNumber)->capture_default_str();
  c->add_option("--mouth-images", o->mouth_images, "Mouth database size N (paper: 2,213)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--subjects", o->subjects, "Mouth database subjects K (paper: 7)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  c->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str()->check(CLI::Range(0, 256));
  c->add_flag("--force", o->force, "Replace an existing --out directory (only once the new one is complete)");
  c->add_flag("-q,--quiet", *quiet, "No progress on stderr");
  return [c, o, out, quiet]() -> int {
    if (!*c) return -1;
    o->out = *out;
    const auto rep = synth::make_dataset(*o, [&](const std::string& s) {
      if (!*quiet) std::fprintf(stderr, "make-dataset: %s\n", s.c_str());
    });
    if (!*quiet)
      std::fprintf(stderr,
                   "make-dataset: wrote %s in %.1f s (animation %.1f s, teeth %.1f s, tongue-db %d sets / %d images "
                   "%.1f s, mouth-db %d images %.1f s, contact sheet %.1f s)\n",
                   out->c_str(), rep.seconds_total, rep.seconds_animation, rep.seconds_teeth, rep.tongue_sets,
                   rep.tongue_images, rep.seconds_tongue, rep.mouth_images, rep.seconds_mouth, rep.seconds_contact);
    return kExitOk;
  };
}

}  // namespace im::cli
