// `innermouth eval`: parses the arguments into a pipeline::EvalJob
// (src/pipeline/eval_job.h does the work): the paper's Table 6 on a
// protocol of real photos (issue 13).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/scene_args.h"
#include "core/error.h"
#include "pipeline/eval_job.h"

namespace im::cli {

Runner setup_eval(CLI::App& app) {
  struct Args {
    std::string protocol, out, device, search = "auto";
    int max_targets = 0;
    bool cpu = false, force = false, quiet = false, exhaustive = false;
    DetailChoice chain;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "eval", "The paper's objective evaluation (Table 6) on a protocol of real photos: per target the inner mouth cut "
              "out and restored by (1) the full method, (2) someone else's teeth, (3) a still tongue, (4) no "
              "Detailization, and OpenCV's Telea inpainting; masked luminance PSNR (eq. 4) -> OUT/eval.json, "
              "table.png, sheet-<approach>.png (docs/quality.md)");
  c->add_option("--protocol", a->protocol, "The protocol (JSON, docs/quality.md; tools/eval/ makes one)")->required();
  c->add_option("--out", a->out, "Output directory")->required();
  c->add_option("--max-targets", a->max_targets, "At most this many targets per person (0: all)")
      ->check(CLI::Range(0, 100000));
  a->chain.add_to(c, "Approaches (1)-(3) without the Poisson seamless transition", "paper");
  c->add_flag("--cpu", a->cpu, "CPU references for crop, search, blend, Poisson and paste (the raster stays on Vulkan)");
  add_search_options(c, a->search, a->exhaustive);
  c->add_option("--device", a->device, "Vulkan device: name substring or index (see `innermouth devices`)");
  c->add_flag("--force", a->force, "Replace an evaluation already in --out");
  c->add_flag("-q,--quiet", a->quiet, "No progress on stderr");
  return [c, a]() -> int {
    if (!*c) return -1;
    pipeline::EvalJob job;
    job.protocol = a->protocol;
    job.out = a->out;
    job.cpu = a->cpu;
    job.search = search_mode(a->search, a->exhaustive);
    job.device = a->device;
    job.max_targets = a->max_targets;
    job.restore.chain = a->chain.options();
    check_detail_search(job.restore.chain, job.search);
    job.force = a->force;
    const pipeline::EvalSummary s = pipeline::run_eval(job, say_unless(a->quiet));
    if (!a->quiet)
      std::fprintf(stderr,
                   "innermouth eval: %d target(s) (%d skipped): full %.2f, other teeth %.2f, still tongue %.2f, no "
                   "detail %.2f, Telea %.2f dB -> %s\n",
                   s.targets, s.skipped, s.mean_psnr[0], s.mean_psnr[1], s.mean_psnr[2], s.mean_psnr[3],
                   s.mean_psnr[4], job.out.c_str());
    return kExitOk;
  };
}

}  // namespace im::cli
