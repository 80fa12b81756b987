// `innermouth restore`: parses the arguments into a pipeline::RestoreJob
// (src/pipeline/restore_job.h does the work): real footage, an image, a
// folder of images or a video, given the speaker's own teeth (issue 13).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/scene_args.h"
#include "core/error.h"
#include "pipeline/restore_job.h"

namespace im::cli {

Runner setup_restore(CLI::App& app) {
  struct Args {
    std::string input, teeth, teeth_landmarks, landmarks, syllables, textgrid, text, audio, tongue_db, mouth_db, wall,
        out, frames, video, device, search = "auto";
    bool no_detail = false, cpu = false, force = false, quiet = false, exhaustive = false;
    DetailChoice chain;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "restore", "Real footage in: per frame dlib's 68 landmarks (or yours), the head pose (solvePnP against a generic "
                 "face) and the jaw, the speaker's teeth from --teeth and the tongue on its schedule rasterised into "
                 "the inner-lip polygon, then Detailization, the Poisson transition and the paste back. Only the "
                 "inner-lip region changes; a frame without a face or with a shut mouth is passed through and listed "
                 "in OUT/restore.json");
  c->add_option("--input", a->input, "An image, a directory of images, or a video (.mp4 .mov .mkv .avi .webm .m4v)")
      ->required();
  c->add_option("--teeth", a->teeth, "A frontal photo of the speaker's teeth (lips parted)")->required();
  c->add_option("--teeth-landmarks", a->teeth_landmarks, "The teeth photo's 68 landmarks (default: dlib's)");
  c->add_option("--landmarks", a->landmarks,
                "The frames' 68 landmarks: a file (one image) or a directory of <image stem>.json, or NNNN.json for a "
                "video's frames (the teeth-landmarks format; default: dlib's, smoothed over a video)");
  c->add_option("--syllables", a->syllables, "Timed syllables (docs/formats.md); with no timing no tongue is drawn");
  c->add_option("--textgrid", a->textgrid, "A Praat TextGrid with a phone tier instead of --syllables");
  c->add_option("--text", a->text, "The words spoken (timed by flite, or aligned to --audio)");
  c->add_option("--audio", a->audio, "The speech: aligned with --text, and muxed into --video (default: the input video's)");
  c->add_option("--tongue-db", a->tongue_db, "Tongue set database (directory or pack)")->required();
  c->add_option("--mouth-db", a->mouth_db, "Mouth database (directory or pack)");
  c->add_option("--wall", a->wall, "Inner-mouth wall texture")->required();
  c->add_option("--out", a->out, "Output directory: frames/, mask/, raster/, restore.json")->required();
  c->add_option("--frames", a->frames, "Frames, OpenImageIO's sequence syntax (7, 10-59, 1-100x5, 3,7,20-30); default: all");
  c->add_option("--video", a->video, "Also encode the frames as H.264 MP4 at the input's frame rate, with its audio");
  c->add_flag("--no-detail", a->no_detail, "The raster composite only (no Detailization)");
  a->chain.add_to(c, "Skip the Poisson seamless transition", "paper");
  c->add_flag("--cpu", a->cpu, "CPU references for crop, search, blend, Poisson and paste (the raster stays on Vulkan)");
  add_search_options(c, a->search, a->exhaustive);
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_flag("--force", a->force, "Replace a restore already in --out");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    const int timings = !a->syllables.empty() + !a->textgrid.empty() + !a->text.empty();
    if (timings > 1) throw UsageError("restore: give one timing: --syllables, --textgrid or --text");
    pipeline::RestoreJob job;
    job.input = a->input;
    job.teeth = a->teeth;
    job.teeth_landmarks = a->teeth_landmarks;
    job.landmarks = a->landmarks;
    job.syllables = a->syllables;
    job.textgrid = a->textgrid;
    job.text = a->text;
    job.audio = a->audio;
    job.tongue_db = a->tongue_db;
    job.mouth_db = a->mouth_db;
    job.wall = a->wall;
    job.out = a->out;
    job.frames = a->frames;
    job.video = a->video;
    job.options.detail = !a->no_detail;
    job.options.chain = a->chain.options();
    job.cpu = a->cpu;
    job.search = search_mode(a->search, a->exhaustive);
    check_detail_search(job.options.chain, job.search);
    job.device = a->device;
    job.force = a->force;
    const pipeline::RestoreSummary s = pipeline::run_restore(job, say_unless(a->quiet));
    if (!a->quiet)
      std::fprintf(stderr, "innermouth restore: %d frame(s), %d restored, %d passed through, %.1f s -> %s\n", s.frames,
                   s.restored, s.passed, s.seconds, job.out.c_str());
    return kExitOk;
  };
}

}  // namespace im::cli
