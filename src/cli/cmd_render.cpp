// `innermouth render`: parses the arguments into a pipeline::RenderJob
// (src/pipeline/render_job.h does the work): the animation back with a
// photorealistic inner mouth, as frames and a video (issue 11).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/scene_args.h"
#include "core/error.h"
#include "pipeline/render_job.h"

namespace im::cli {

namespace {

std::string clock_text(double s) {
  if (s < 0) return "--:--";
  const long t = long(s + 0.5);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%02ld:%02ld", t / 60, t % 60);
  return b;
}

// One updating line on a terminal, plain lines otherwise.
pipeline::OnProgress progress_printer(bool quiet) {
  if (quiet) return {};
  const bool tty = ::isatty(2) != 0;
  return [tty](const pipeline::RenderProgress& p) {
    const std::string line = pipeline::format("frame %d/%d (frame %d%s)  %.2f fps  ETA %s", p.done, p.total, p.frame,
                                              p.skipped ? ", complete already" : "", p.fps, clock_text(p.eta_s).c_str());
    if (tty) {
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
      if (p.done == p.total) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  };
}

}  // namespace

Runner setup_render(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string textgrid, text, audio, out, frames, view, size = "1280x720", format = "png", video, device;
    int threads = 0;
    bool no_detail = false, cpu = false, force = false, quiet = false, exhaustive = false;
    std::string search = "auto";
    DetailChoice chain;
  };
  auto a = std::make_shared<Args>();
  a->scene.syllables_required = false;
  auto* c = app.add_subcommand(
      "render", "The whole method (paper Fig. 3): per frame the raster pass, the crop into the mouth database's "
                "frame, Multi-view Detailization, the Poisson seamless transition and the paste back; writes "
                "OUT/frames/NNNN.png (or .exr), OUT/mask/, OUT/meta/ (per-frame sidecars) and OUT/render.json, and "
                "with --video an H.264 MP4. A run killed and started again resumes: complete frames are skipped");
  a->scene.add_to(c, "Mouth database (directory or pack) of the Detailization (default: the dataset's mouth-db/)");
  c->add_option("--textgrid", a->textgrid, "Timing: a Praat TextGrid with a phone tier (instead of --syllables)");
  c->add_option("--text", a->text, "Timing: plain text, timed by flite, or aligned to --audio (instead of --syllables)");
  c->add_option("--audio", a->audio, "The speech (WAV): aligns --text when given, and is muxed into --video as AAC");
  c->add_option("--out", a->out, "Output directory (created; frames of an interrupted run with the same inputs and "
                                 "options are kept and skipped)")
      ->required();
  c->add_option("--frames", a->frames,
                "Frames, OpenImageIO's sequence syntax: 7, 10-59, 1-100x5, 3,7,20-30, or A- (to the end); default: all");
  c->add_option("--view", a->view,
                "yaw,pitch in degrees: orbit the camera about the mouth (default: the glTF camera, else 0,0)");
  c->add_option("--size", a->size, "Frame size WxH")->capture_default_str();
  c->add_flag("--no-detail", a->no_detail, "The raster's frames only (no Detailization, no paste)");
  a->chain.add_to(c);
  c->add_option("--format", a->format, "Frame files: png (8-bit sRGB) or exr (half linear RGBA + mask, id, Z)")
      ->check(CLI::IsMember({"png", "exr"}))
      ->capture_default_str();
  c->add_option("--video", a->video, "Also encode the frames as H.264 MP4 (yuv420p) at the animation's frame rate");
  c->add_flag("--cpu", a->cpu, "CPU references for crop, search, blend, Poisson and paste (the raster stays on Vulkan)");
  add_search_options(c, a->search, a->exhaustive);
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_option("--threads", a->threads, "Host threads writing files (default: one per core, at most 4)")
      ->check(CLI::Range(0, 64));
  c->add_flag("--force", a->force, "Remove frames of another render (other inputs or options) from --out first");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");

  return [c, a]() -> int {
    if (!*c) return -1;
    pipeline::RenderJob job;
    job.inputs = a->scene.files();
    const int timings = !job.inputs.syllables.empty() + !a->textgrid.empty() + !a->text.empty();
    if (timings == 0) throw UsageError("render: give a timing: --syllables, --textgrid or --text (or --dataset)");
    if (timings > 1) throw UsageError("render: give one timing: --syllables, --textgrid or --text");
    job.textgrid = a->textgrid;
    job.text = a->text;
    job.audio = a->audio;
    parse_size(a->size, job.width, job.height);
    parse_view(a->view, job.view);
    job.out = a->out;
    job.frames = a->frames;
    job.detail = !a->no_detail;
    job.detail_options = a->chain.options();
    job.format = a->format == "exr" ? pipeline::FrameFormat::Exr : pipeline::FrameFormat::Png;
    job.video = a->video;
    job.cpu = a->cpu;
    job.search = search_mode(a->search, a->exhaustive);
    check_detail_search(job.detail_options, job.search);
    job.device = a->device;
    job.threads = a->threads;
    job.force = a->force;
    const pipeline::RenderSummary s = pipeline::run_render(job, say_unless(a->quiet), progress_printer(a->quiet));
    if (!a->quiet)
      std::fprintf(stderr, "innermouth render: %d frame(s) rendered, %d complete already, %.2f fps on %s -> %s%s%s\n",
                   s.rendered, s.skipped, s.fps, s.device.c_str(), job.out.c_str(), job.video.empty() ? "" : " and ",
                   job.video.c_str());
    return kExitOk;
  };
}

}  // namespace im::cli
