// innermouth: the command line.
//
// Exit codes: 0 success; 1 unreadable or invalid input, or a failure while
// running; 2 bad arguments; 3 no usable Vulkan device or a Vulkan failure.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "detail/detail.h"
#include "example/dlib_example.h"
#include "mouthdb/mouth_db.h"
#include "synth/dataset.h"
#include "synth/sentence.h"
#include "formats/syllables.h"
#include "phonetics/planner.h"
#include "tonguedb/tongue_db.h"
#include "vk/check.h"
#include "vk/context.h"

namespace fs = std::filesystem;
using namespace im;

namespace {

bool is_image_file(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

// The frames of --input: one file, or every image file of a directory in name order.
std::vector<fs::path> list_frames(const fs::path& p, const char* option) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::vector<fs::path> v;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_regular_file() && is_image_file(e.path())) v.push_back(e.path());
    std::sort(v.begin(), v.end());
    if (v.empty()) throw InputError(where(p.string(), "", std::string("no image files in directory (") + option + ")"));
    return v;
  }
  if (!fs::exists(p, ec)) throw InputError(where(p.string(), "", std::string("no such file or directory (") + option + ")"));
  return {p};
}

struct DetailArgs {
  std::string input, mask, db, out, nnf, before_after, device;
  bool no_seamless = false, cpu = false, quiet = false;
};

// Side-by-side "before | after" picture for a quick look.
Rgba8Image side_by_side(const Rgba8Image& a, const Rgba8Image& b) {
  const int gap = 4;
  Rgba8Image s(a.width + gap + b.width, std::max(a.height, b.height));
  for (size_t i = 0; i < s.px.size(); i += 4) s.px[i] = s.px[i + 1] = s.px[i + 2] = 40, s.px[i + 3] = 255;
  for (int y = 0; y < a.height; ++y) std::copy(a.at(0, y), a.at(0, y) + size_t(a.width) * 4, s.at(0, y));
  for (int y = 0; y < b.height; ++y) std::copy(b.at(0, y), b.at(0, y) + size_t(b.width) * 4, s.at(a.width + gap, y));
  for (size_t i = 3; i < s.px.size(); i += 4) s.px[i] = 255;
  return s;
}

int run_detail(const DetailArgs& a) {
  std::vector<fs::path> frames = list_frames(a.input, "--input");
  bool sequence = fs::is_directory(a.input);
  std::error_code ec;
  bool mask_dir = fs::is_directory(a.mask, ec);
  if (!mask_dir && !fs::exists(a.mask, ec)) throw InputError(where(a.mask, "", "no such file or directory (--mask)"));
  if (!sequence && mask_dir) throw UsageError("--mask: a directory of masks needs --input to be a directory too");
  if (sequence && fs::exists(a.out, ec) && !fs::is_directory(a.out, ec))
    throw UsageError("--out: must be a directory when --input is a directory");
  if (sequence && !a.before_after.empty()) throw UsageError("--before-after: only for a single --input image");

  auto t0 = std::chrono::steady_clock::now();
  MouthDb db = load_mouth_db(a.db);
  std::unique_ptr<vk::Context> ctx;
  if (!a.cpu) {
    vk::ContextOptions o;
    o.device = a.device;
    o.validation = std::getenv("INNERMOUTH_VALIDATION") ? vk::Validation::Required : vk::Validation::Off;
    ctx = std::make_unique<vk::Context>(o);
  }
  Detailer det(ctx.get(), db, a.cpu ? Backend::Cpu : Backend::Vulkan);
  if (!a.quiet)
    std::fprintf(stderr, "innermouth detail: %d database images %dx%d on %s (%.0f ms to load)\n", db.count(),
                 db.width, db.height, ctx ? ctx->device_name().c_str() : "CPU",
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  std::vector<uint8_t> shared_mask;
  if (!mask_dir) shared_mask = read_mask(a.mask, db.width, db.height);
  if (sequence) fs::create_directories(a.out, ec);
  if (sequence && !a.nnf.empty()) fs::create_directories(a.nnf, ec);

  DetailOptions opt;
  opt.seamless = !a.no_seamless;
  for (size_t i = 0; i < frames.size(); ++i) {
    const fs::path& f = frames[i];
    Rgba8Image frame = read_image(f);
    if (frame.width != db.width || frame.height != db.height)
      throw InputError(where(f.string(), "size",
                             "expected " + std::to_string(db.width) + "x" + std::to_string(db.height) +
                                 " (the mouth database's size), got " + std::to_string(frame.width) + "x" +
                                 std::to_string(frame.height)));
    std::vector<uint8_t> mask = mask_dir ? read_mask(fs::path(a.mask) / f.filename(), db.width, db.height) : shared_mask;
    std::vector<NnfEntry> nnf;
    DetailStats st;
    Rgba8Image out = det.run(frame, mask, opt, &nnf, &st);
    fs::path out_path = sequence ? fs::path(a.out) / (f.stem().string() + ".png") : fs::path(a.out);
    write_image_atomic(out_path, out);
    if (!a.nnf.empty()) {
      fs::path nnf_path = sequence ? fs::path(a.nnf) / (f.stem().string() + ".csv") : fs::path(a.nnf);
      write_text_atomic(nnf_path, nnf_to_csv(nnf));
    }
    if (!a.before_after.empty()) write_image_atomic(a.before_after, side_by_side(frame, out));
    if (!a.quiet)
      std::fprintf(stderr,
                   "[%zu/%zu] %s: %zu patches searched; search %.0f ms, blend %.0f ms, poisson %.0f ms (GPU %.0f ms)"
                   " -> %s\n",
                   i + 1, frames.size(), f.filename().c_str(), st.searched, st.search_ms, st.blend_ms, st.poisson_ms,
                   st.gpu_ms, out_path.c_str());
  }
  if (ctx && ctx->validation_errors() > 0) {
    std::fprintf(stderr, "innermouth: %d Vulkan validation error(s); last: %s\n", ctx->validation_errors(),
                 ctx->last_validation_error().c_str());
    return kExitDevice;
  }
  return kExitOk;
}

int run_devices() {
  auto devs = vk::list_devices();
  if (devs.empty()) {
    std::fprintf(stderr, "innermouth: no Vulkan device found (install mesa-vulkan-drivers for lavapipe)\n");
    return kExitDevice;
  }
  for (const auto& d : devs)
    std::printf("%u  %-40s  %-10s  Vulkan %u.%u.%u  %s%s\n", d.index, d.name.c_str(), d.type.c_str(),
                VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
                VK_API_VERSION_PATCH(d.api_version), d.driver.c_str(), d.usable ? "" : "  (no compute queue)");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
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
  detail->add_flag("--no-seamless", da.no_seamless, "Skip the Poisson seamless transition");
  detail->add_option("--device", da.device, "Vulkan device: name substring or index (see `innermouth devices`)");
  detail->add_flag("--cpu", da.cpu, "Use the CPU reference implementations instead of Vulkan");
  detail->add_flag("-q,--quiet", da.quiet, "No progress on stderr");

  std::string ex_out = "out/example";
  auto* example = app.add_subcommand("example", "Build the real example: a small mouth database cut from dlib's "
                                                "landmarked photos, a query mouth and its mask");
  example->add_option("--out", ex_out, "Output directory")->capture_default_str();

  std::string demo_out = "out/demo";
  DetailArgs demo_args;
  auto* demo = app.add_subcommand("demo", "The main job on the embedded defaults: generate the synthetic speaker "
                                          "(DIR/dataset, as make-dataset; see DIR/dataset/contact.png), its tongue schedule (DIR/plan.json) and the "
                                          "inner-mouth preview of every frame (DIR/preview, as `preview --view 33,0`), build the real "
                                          "dlib example and run `detail` on it (result.png, before-after.png, nnf.csv)");
  demo->add_option("--out", demo_out, "Output directory")->capture_default_str();
  demo->add_option("--device", demo_args.device, "Vulkan device: name substring or index");
  demo->add_flag("--cpu", demo_args.cpu, "Use the CPU reference implementations instead of Vulkan");

  std::vector<cli::Runner> runners = {cli::setup_db(app), cli::setup_dataset(app), cli::setup_plan(app),
                                      cli::setup_teeth(app), cli::setup_preview(app)};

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
    if (*detail) return run_detail(da);
    if (*example || *demo) {
      fs::path dir = *example ? ex_out : demo_out;
      ExampleSummary s = make_dlib_example(dir);
      std::fprintf(stderr, "innermouth: example in %s: %d database images, query %s (box %d), mask %d pixels\n",
                   dir.c_str(), s.db_images, s.query_photo.c_str(), s.query_box, s.mask_pixels);
      if (*example) return kExitOk;
      // The synthetic speaker: every input of the method, generated.
      synth::DatasetOptions dopt;
      dopt.out = dir / "dataset";
      dopt.force = true;  // the demo's own output: regenerate it
      const auto rep = synth::make_dataset(dopt, [](const std::string& s) {
        std::fprintf(stderr, "make-dataset: %s\n", s.c_str());
      });
      std::fprintf(stderr, "innermouth: synthetic speaker in %s (%.1f s); look at %s\n", dopt.out.c_str(),
                   rep.seconds_total, (dopt.out / "contact.png").c_str());
      // Its tongue schedule (paper 5.2), from its syllables and tongue database.
      {
        const auto syl = load_syllable_file(dopt.out / "syllables.txt", synth::kFrames);
        const phon::Plan plan =
            phon::plan_tongue(syl, synth::kFrames, phon::shapes_from_db(load_tongue_db(dopt.out / "tongue-db")));
        write_text_atomic(dir / "plan.json", phon::plan_to_json(plan));
        std::string names;
        for (const auto& c : plan.combinations) names += (names.empty() ? "" : ", ") + c.name;
        std::fprintf(stderr, "innermouth: tongue schedule %s (%s)\n", (dir / "plan.json").c_str(), names.c_str());
      }
      // The quasi-3D inner mouth rasterised inside the animated face (paper 5).
      if (demo_args.cpu) {
        std::fprintf(stderr, "innermouth: --cpu: the inner-mouth preview is skipped (the raster pass runs on Vulkan only)\n");
      } else {
        cli::PreviewArgs pa;
        pa.dataset = dopt.out.string();
        pa.out = (dir / "preview").string();
        pa.view = "33,0";  // the head is turned 33 degrees while it speaks: look at it from the front
        pa.device = demo_args.device;
        pa.force = true;
        pa.quiet = true;
        const int prc = cli::run_preview(pa);
        if (prc != kExitOk) return prc;
        std::fprintf(stderr, "innermouth: inner-mouth preview of every frame in %s (colour/, mask/, mouth/, ...)\n",
                     pa.out.c_str());
      }
      demo_args.input = (dir / "query.png").string();
      demo_args.mask = (dir / "mask.png").string();
      demo_args.db = (dir / "mouth-db").string();
      demo_args.out = (dir / "result.png").string();
      demo_args.nnf = (dir / "nnf.csv").string();
      demo_args.before_after = (dir / "before-after.png").string();
      int rc = run_detail(demo_args);
      if (rc == kExitOk) std::fprintf(stderr, "innermouth: wrote %s and %s\n", demo_args.out.c_str(), demo_args.before_after.c_str());
      return rc;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "innermouth: %s (see --help)\n", e.what());
    return kExitUsage;
  } catch (const InputError& e) {
    std::fprintf(stderr, "innermouth: %s\n", e.what());
    return kExitInput;
  } catch (const vk::VulkanError& e) {
    std::fprintf(stderr, "innermouth: %s\n", e.what());
    return kExitDevice;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "innermouth: error: %s\n", e.what());
    return kExitInput;
  }
  return kExitOk;
}
