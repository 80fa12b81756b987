// innermouth: the command line.
//
// Exit codes: 0 success; 1 unreadable or invalid input, or a failure while
// running; 2 bad arguments; 3 no usable Vulkan device or a Vulkan failure.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli/scene_args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "core/manifest_util.h"
#include "core/staged_dir.h"
#include "example/dlib_example.h"
#include "pipeline/demo.h"
#include "pipeline/detail_job.h"
#include "vk/check.h"
#include "vk/context.h"

using namespace im;

namespace {

struct DetailArgs {
  std::string input, mask, db, out, nnf, before_after, device, ids, report;
  bool cpu = false, quiet = false;
  std::string search = "auto";
  bool exhaustive = false;
  cli::DetailChoice chain;
};

int run_devices() {
  auto devs = vk::list_devices();
  if (devs.empty()) {
    std::fprintf(stderr, "innermouth: no Vulkan device found (install mesa-vulkan-drivers for lavapipe)\n");
    return kExitDevice;
  }
  for (const auto& d : devs)
    std::printf("%u  %-40s  %-10s  Vulkan %u.%u.%u  %s%s\n", d.index, d.name.c_str(), d.type.c_str(),
                VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
                VK_API_VERSION_PATCH(d.api_version), d.driver.c_str(), d.usable ? "" : ("  (lacks " + d.missing + ")").c_str());
  return kExitOk;
}

}  // namespace

namespace im::cli {
std::function<void(const std::string&)> say_unless(bool quiet) {
  if (quiet) return {};
  return [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
}
}  // namespace im::cli

namespace {
int real_main(int argc, char** argv) {
  CLI::App app{
      "innermouth: photorealistic 3D inner mouth for speech animations (Kawai et al. 2015).\n"
      "Exit codes: 0 ok, 1 bad input or failure, 2 bad arguments, 3 no usable Vulkan device."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "innermouth 0.1.0");

  auto* devices = app.add_subcommand("devices", "List the Vulkan devices (the default pick is the first discrete GPU, "
                                                "else integrated, else lavapipe)");

  DetailArgs da;
  auto* detail = app.add_subcommand(
      "detail", "Multi-view Detailization of one frame or a sequence: exact 6x6 patch search over the mouth "
                "database, overlap blending, Poisson seamless transition");
  detail->add_option("--input", da.input, "Frame image, or a directory of same-sized frames (database size)")->required();
  detail->add_option("--mask", da.mask, "Inner-mouth mask (grey, >127 inside), or a directory of masks named like the frames")->required();
  detail->add_option("--mouth-db", da.db, "Mouth database directory (manifest.json)")->required();
  detail->add_option("--out", da.out, "Output image, or a directory when --input is one")->required();
  detail->add_option("--nnf", da.nnf, "Write the nearest-neighbour field as CSV (a directory of CSVs for a sequence)");
  detail->add_option("--before-after", da.before_after, "Also write input | output side by side (single image)");
  detail->add_option("--ids", da.ids,
                     "Object ids in the database frame (preview's mouth-ids/: a file, or a directory named like the "
                     "frames): the teeth for the fidelity figures, and where the colour goes (docs/quality.md)");
  detail->add_option("--report", da.report, "Write the per-frame figures (search, fidelity, with --ids the colour "
                                            "breakdown) as JSON");
  da.chain.add_to(detail);
  detail->add_option("--device", da.device, "Vulkan device: name substring or index (see `innermouth devices`)");
  detail->add_flag("--cpu", da.cpu, "Use the CPU reference implementations instead of Vulkan");
  cli::add_search_options(detail, da.search, da.exhaustive);
  detail->add_flag("-q,--quiet", da.quiet, "No progress on stderr");

  std::string ex_out = "out/example";
  auto* example = app.add_subcommand("example", "Build the real example: a small mouth database cut from dlib's "
                                                "landmarked photos, a query mouth and its mask");
  example->add_option("--out", ex_out, "Output directory")->capture_default_str();

  std::string demo_out = "out/demo";
  DetailArgs demo_args;
  auto* demo = app.add_subcommand("demo", "The main job on the embedded defaults: generate the synthetic speaker "
                                          "(DIR/dataset, as make-dataset; see DIR/dataset/contact.png) and its tongue schedule (DIR/plan.json), "
                                          "render it whole at 1280x720 from the front (DIR/render/, DIR/render.mp4, as `render "
                                          "--view 33,0`) with DIR/compare.png (raster | Detailization | full method), build the real "
                                          "dlib example and run `detail` on it (result.png, before-after.png, nnf.csv)");
  demo->add_option("--out", demo_out, "Output directory")->capture_default_str();
  demo->add_option("--device", demo_args.device, "Vulkan device: name substring or index");
  demo->add_flag("--cpu", demo_args.cpu, "CPU references for crop, Detailization, Poisson and paste (the raster stays on Vulkan)");

  std::vector<cli::Runner> runners = {cli::setup_db(app), cli::setup_dataset(app), cli::setup_plan(app),
                                      cli::setup_teeth(app), cli::setup_preview(app),
                                      cli::setup_encode(app), cli::setup_render(app),
                                      cli::setup_restore(app), cli::setup_eval(app)};

  // A first word that names no command (CLI11 would say "A subcommand is
  // required", which blames the user for the wrong thing).
  if (argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "innermouth: unknown command \"%s\"; the commands are %s (see --help)\n",
                   one_line(argv[1]).c_str(), names.c_str());
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::fprintf(stderr, "innermouth: %s (see --help)\n", msg.c_str());
    return kExitUsage;
  }

  try {
    for (auto& r : runners) {
      const int rc = r();
      if (rc >= 0) return rc;
    }
    if (*devices) return run_devices();
    if (*detail) {
      pipeline::DetailJob job;
      job.input = da.input;
      job.mask = da.mask;
      job.mouth_db = da.db;
      job.out = da.out;
      job.nnf = da.nnf;
      job.before_after = da.before_after;
      job.ids = da.ids;
      job.report = da.report;
      job.options = da.chain.options();
      job.cpu = da.cpu;
      job.search = cli::search_mode(da.search, da.exhaustive);
      cli::check_detail_search(job.options, job.search);
      job.device = da.device;
      pipeline::run_detail(job, cli::say_unless(da.quiet));
      return kExitOk;
    }
    if (*example) {
      const ExampleSummary s = make_dlib_example(ex_out);
      std::fprintf(stderr, "innermouth: example in %s: %d database images, query %s (box %d), mask %d pixels\n",
                   ex_out.c_str(), s.db_images, s.query_photo.c_str(), s.query_box, s.mask_pixels);
      return kExitOk;
    }
    if (*demo) {
      pipeline::DemoJob job;
      job.out = demo_out;
      job.device = demo_args.device;
      job.cpu = demo_args.cpu;
      pipeline::run_demo(job, cli::say_unless(false));
      return kExitOk;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "innermouth: %s (see --help)\n", with_final_paths(e.what()).c_str());
    return kExitUsage;
  } catch (const InputError& e) {
    std::fprintf(stderr, "innermouth: %s\n", with_final_paths(e.what()).c_str());
    return kExitInput;
  } catch (const vk::VulkanError& e) {
    std::fprintf(stderr, "innermouth: %s\n", with_final_paths(e.what()).c_str());
    return kExitDevice;
  } catch (const std::bad_alloc&) {
    // Out of memory may have unwound through C code (the Vulkan loader, a
    // layer) holding its locks: exit without the libraries' destructors,
    // which would wait on them for ever. Our own clean-up ran while unwinding.
    std::fputs("innermouth: out of memory\n", stderr);
    std::fflush(nullptr);
    std::_Exit(kExitInput);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "innermouth: error: %s\n", with_final_paths(e.what()).c_str());
    return kExitInput;
  }
  return kExitOk;
}
}  // namespace

// Anything that escapes the commands' own handlers (the argument parser
// running out of memory, say) still ends as one line and exit 1.
int main(int argc, char** argv) {
  // An exception where none may pass (a library destructor that allocates,
  // as nlohmann::json's does, running out of memory) would end in
  // std::terminate's two lines and SIGABRT: one line and exit 1 instead.
  // Nothing unwinds, so a staging folder stays; the next run removes it.
  std::set_terminate([] {
    const char* what = "internal error";
    if (std::exception_ptr e = std::current_exception()) {
      try {
        std::rethrow_exception(e);
      } catch (const std::bad_alloc&) {
        what = "out of memory";
      } catch (...) {
      }
    }
    std::fprintf(stderr, "innermouth: %s\n", what);
    std::_Exit(1);
  });
  try {
    return real_main(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fputs("innermouth: out of memory\n", stderr);
    std::fflush(nullptr);
    std::_Exit(1);  // as above
  } catch (const std::exception& e) {
    std::fprintf(stderr, "innermouth: error: %s\n", e.what());
  }
  return 1;
}
