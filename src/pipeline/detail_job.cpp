#include "pipeline/detail_job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include "core/error.h"
#include "core/staged_dir.h"
#include "detail/detail.h"
#include "detail/grid.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/device.h"
#include "pipeline/fidelity.h"
#include "pipeline/preview_job.h"
#include "pipeline/render_files.h"
#include "vk/context.h"

namespace im::pipeline {

namespace fs = std::filesystem;

namespace {

// The frames of --input: one file, or every image file of a directory in name order.
std::vector<fs::path> list_frames(const fs::path& p, const char* option) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::vector<fs::path> v = image_files_in(p);
    if (v.empty()) throw InputError(where(p.string(), "", std::string("no image files in directory (") + option + ")"));
    return v;
  }
  if (!fs::exists(p, ec)) throw InputError(where(p.string(), "", std::string("no such file or directory (") + option + ")"));
  return {p};
}

}  // namespace

Rgba8Image side_by_side(const Rgba8Image& a, const Rgba8Image& b) {
  const int gap = 4;
  Rgba8Image s(a.width + gap + b.width, std::max(a.height, b.height));
  for (size_t i = 0; i < s.px.size(); i += 4) s.px[i] = s.px[i + 1] = s.px[i + 2] = 40, s.px[i + 3] = 255;
  for (int y = 0; y < a.height; ++y) std::copy(a.at(0, y), a.at(0, y) + size_t(a.width) * 4, s.at(0, y));
  for (int y = 0; y < b.height; ++y) std::copy(b.at(0, y), b.at(0, y) + size_t(b.width) * 4, s.at(a.width + gap, y));
  for (size_t i = 3; i < s.px.size(); i += 4) s.px[i] = 255;
  return s;
}

void run_detail(const DetailJob& a, const Say& say) {
  const std::vector<fs::path> frames = list_frames(a.input, "--input");
  const bool sequence = fs::is_directory(a.input);
  std::error_code ec;
  const bool mask_dir = fs::is_directory(a.mask, ec);
  if (!mask_dir && !fs::exists(a.mask, ec)) throw InputError(where(a.mask, "", "no such file or directory (--mask)"));
  if (!sequence && mask_dir) throw UsageError("--mask: a directory of masks needs --input to be a directory too");
  if (sequence && fs::exists(a.out, ec) && !fs::is_directory(a.out, ec))
    throw UsageError("--out: must be a directory when --input is a directory");
  if (sequence && !a.before_after.empty()) throw UsageError("--before-after: only for a single --input image");

  // Outputs are named by the frames' stems: two frames of one stem (a.png
  // and a.jpg) would write one file twice. Refused before anything is read.
  if (sequence) {
    std::map<std::string, fs::path> stems;
    for (const fs::path& f : frames) {
      const auto [it, fresh] = stems.emplace(f.stem().string(), f);
      if (!fresh)
        throw InputError(where(f.string(), "", "has the same name stem as " + it->second.string() + ": both would be "
                                                   "written to " + (a.out / (f.stem().string() + ".png")).string()));
    }
  }
  // Every frame's and mask's header (a PNG's or JPEG's whole structure)
  // against the database's size from its manifest, before the database's
  // images are loaded: a wrong or damaged input is refused first.
  // A frame or mask of another size than the database's (the same words
  // before the database loads and, should a file change meanwhile, after).
  const auto size_check = [](const fs::path& f, const ImageSize& s, int w, int h) {
    if (s.width != w || s.height != h)
      throw InputError(where(f.string(), "size",
                             "expected " + std::to_string(w) + "x" + std::to_string(h) +
                                 " (the mouth database's size), got " + std::to_string(s.width) + "x" +
                                 std::to_string(s.height)));
    return true;
  };
  {
    const MouthDb head = load_mouth_db_manifest(a.mouth_db);
    auto check = [&](const fs::path& f) { size_check(f, read_image_size(f), head.width, head.height); };
    for (const fs::path& f : frames) {
      check(f);
      if (mask_dir) check(a.mask / f.filename());
    }
    if (!mask_dir) check(a.mask);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const MouthDb db = load_mouth_db(a.mouth_db);
  std::unique_ptr<vk::Context> ctx;
  if (!a.cpu) ctx = std::make_unique<vk::Context>(context_options(a.device));
  Detailer det(ctx.get(), db, a.cpu ? Backend::Cpu : Backend::Vulkan, a.search);
  tell(say, format("innermouth detail: %d database images %dx%d on %s (%.0f ms to load)", db.count(), db.width,
                   db.height, ctx ? ctx->device_name().c_str() : "CPU",
                   std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()));
  std::vector<uint8_t> shared_mask, shared_ids;
  if (!mask_dir) shared_mask = read_mask(a.mask, db.width, db.height);
  const bool ids_dir = !a.ids.empty() && fs::is_directory(a.ids, ec);
  if (!a.ids.empty() && !ids_dir) {
    if (!fs::exists(a.ids, ec)) throw InputError(where(a.ids, "", "no such file or directory (--ids)"));
    if (sequence) throw UsageError("--ids: a sequence needs a directory of id images named like the frames");
    shared_ids = read_ids_image(a.ids, db.width, db.height);
  }
  nlohmann::ordered_json report = nlohmann::ordered_json::array();
  // Every output (frames, fields, the before/after, the report) is written
  // under a temporary name and moved into place once all are written: a run
  // that fails at any frame leaves nothing at a final path.
  OutputSet outs;
  const auto parent = [](const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); };
  outs.make_dir(sequence ? a.out : parent(a.out));
  if (!a.nnf.empty()) outs.make_dir(sequence ? a.nnf : parent(a.nnf));
  if (!a.before_after.empty()) outs.make_dir(parent(a.before_after));
  if (!a.report.empty()) outs.make_dir(parent(a.report));

  const DetailOptions& opt = a.options;
  for (size_t i = 0; i < frames.size(); ++i) {
    const fs::path& f = frames[i];
    const Rgba8Image frame =  // refused from the header, before decoding
        read_image(f, [&](const ImageSize& s) { return size_check(f, s, db.width, db.height); });
    const std::vector<uint8_t> mask =
        mask_dir ? read_mask(a.mask / f.filename(), db.width, db.height) : shared_mask;
    // With --ids, the teeth are the ids' (2-3 in the mask); read before anything is written.
    std::vector<uint8_t> ids;
    if (!a.ids.empty()) ids = ids_dir ? read_ids_image(a.ids / (f.stem().string() + ".png"), db.width, db.height) : shared_ids;
    std::vector<NnfEntry> nnf;
    DetailStats st;
    Rgba8Image out = det.run(frame, mask, opt, &nnf, &st);
    // A Poisson region grown past the mask (poisson_band > 0, poisson_agree)
    // only places the transition's edge: outside the mask the frame stays,
    // as render and restore paste the mask's pixels alone.
    if (opt.seamless)
      for (size_t p = 0; p < mask.size(); ++p)
        if (mask[p] <= kMaskThreshold) std::copy_n(&frame.px[p * 4], 4, &out.px[p * 4]);
    const fs::path out_path = sequence ? a.out / (f.stem().string() + ".png") : a.out;
    write_image_atomic(outs.temp(out_path), out);
    if (!a.nnf.empty())
      write_text_atomic(outs.temp(sequence ? a.nnf / (f.stem().string() + ".csv") : a.nnf), nnf_to_csv(nnf));
    if (!a.before_after.empty()) write_image_atomic(outs.temp(a.before_after), side_by_side(frame, out));
    tell(say, format("[%zu/%zu] %s: %zu patches searched; search %.0f ms, blend %.0f ms, poisson %.0f ms (GPU %.0f "
                     "ms) -> %s",
                     i + 1, frames.size(), f.filename().c_str(), st.searched, st.search_ms, st.blend_ms, st.poisson_ms,
                     st.gpu_ms, out_path.c_str()));
    // Fidelity to the input's own teeth (pipeline/fidelity.h; a real frame
    // has no object ids: its bright, unsaturated mask pixels count as teeth).
    const std::vector<uint8_t> teeth = ids.empty() ? bright_teeth(frame, mask) : tooth_pixels(ids, mask);
    const Fidelity fd = fidelity_over(frame, out, teeth, mask);
    if (fd.output.pixels > 0)
      tell(say, format("[%zu/%zu] %s: teeth (%lld px): dE76 %.1f, dL* %+.1f, da* %+.1f; seam x%.2f", i + 1,
                       frames.size(), f.filename().c_str(), (long long)fd.output.pixels, fd.de_raster, fd.dl_raster,
                       fd.da_raster, fd.seam_ratio));
    nlohmann::ordered_json fj = {{"input", f.string()},
                                 {"output", out_path.string()},
                                 {"searched", st.searched},
                                 {"teeth_pixels", fd.output.pixels},
                                 {"teeth_selection", ids.empty() ? "bright" : "ids"}};
    if (fd.output.pixels > 0) {
      fj["teeth_lab"] = {fd.output.L, fd.output.a, fd.output.b};
      fj["teeth_lab_input"] = {fd.raster.L, fd.raster.a, fd.raster.b};
      fj["teeth_de"] = fd.de_raster;
      fj["teeth_dl"] = fd.dl_raster;
      fj["teeth_da"] = fd.da_raster;
    }
    fj["seam_ratio"] = fd.seam_ratio;
    if (!ids.empty() && fd.output.pixels > 0) {
      const ColourBreakdown cb = colour_breakdown(frame, mask, ids, view(db), nnf, out, opt);
      auto lab = [](const LabMean& m) { return nlohmann::ordered_json::array({m.L, m.a, m.b}); };
      nlohmann::ordered_json bj = {{"raster", lab(cb.raster)}, {"choice", lab(cb.choice)}, {"blend", lab(cb.blend)},
                                   {"output", lab(cb.output)},
                                   {"poisson_cpu", {cb.poisson_dl, cb.poisson_da, cb.poisson_db}}};
      nlohmann::ordered_json parts = nlohmann::ordered_json::object();
      std::string line;
      for (int c = 0; c < 4; ++c) {
        const BoundaryPart& p = cb.boundary[c];
        if (p.pixels == 0) continue;
        parts[ColourBreakdown::kClassNames[c]] = {{"pixels", p.pixels},
                                                  {"frame", lab(p.frame)},
                                                  {"guide", lab(p.guide)},
                                                  {"teeth_shift", {p.teeth_dl, p.teeth_da, p.teeth_db}}};
        line += format("; %s %lld px: f*-g dL* %+.1f da* %+.1f -> teeth dL* %+.1f da* %+.1f",
                       ColourBreakdown::kClassNames[c], (long long)p.pixels, p.frame.L - p.guide.L,
                       p.frame.a - p.guide.a, p.teeth_dl, p.teeth_da);
      }
      bj["boundary"] = parts;
      fj["breakdown"] = bj;
      tell(say, format("[%zu/%zu] %s: teeth L*/a*: raster %.1f/%+.1f, patch choice %.1f/%+.1f, blend %.1f/%+.1f, "
                       "output %.1f/%+.1f",
                       i + 1, frames.size(), f.filename().c_str(), cb.raster.L, cb.raster.a, cb.choice.L, cb.choice.a,
                       cb.blend.L, cb.blend.a, cb.output.L, cb.output.a));
      if (!line.empty()) tell(say, format("[%zu/%zu] %s: boundary%s", i + 1, frames.size(), f.filename().c_str(), line.c_str()));
    }
    report.push_back(fj);
  }
  if (!a.report.empty()) {
    nlohmann::ordered_json j = {{"tool", "innermouth detail"},
                                {"mouth_db", a.mouth_db.string()},
                                {"backend", a.cpu ? "cpu" : "vulkan"},
                                {"options", detail_options_json(opt)},
                                {"frames", report}};
    write_text_atomic(outs.temp(a.report), j.dump(1) + "\n");
  }
  if (ctx) check_validation(*ctx);
  outs.commit();
}

}  // namespace im::pipeline
