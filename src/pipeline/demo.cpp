#include "pipeline/demo.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/image.h"
#include "example/dlib_example.h"
#include "phonetics/planner.h"
#include "phonetics/syllables.h"
#include "detail/detail.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/device.h"
#include "pipeline/fidelity.h"
#include "pipeline/inputs.h"
#include "pipeline/detail_job.h"
#include "pipeline/preview_job.h"
#include "vk/context.h"
#include "pipeline/render_job.h"
#include "pipeline/render_files.h"
#include "synth/dataset.h"
#include "synth/sentence.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"

namespace im::pipeline {

namespace {

// The `n` frames with the widest mouth opening, at least 8 frames apart, in
// frame order.
std::vector<int> widest_frames(const std::filesystem::path& dataset, int n) {
  const InputFiles files = dataset_files(dataset);
  const Animation anim = load_animation(files.animation, files.landmarks);
  std::vector<int> order(size_t(anim.frames()));
  for (int f = 0; f < anim.frames(); ++f) order[size_t(f)] = f;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return anim.mouth_open_area(a) > anim.mouth_open_area(b); });
  std::vector<int> pick;
  for (int f : order) {
    if (int(pick.size()) >= n) break;
    if (std::all_of(pick.begin(), pick.end(), [&](int g) { return std::abs(g - f) >= 8; })) pick.push_back(f);
  }
  std::sort(pick.begin(), pick.end());
  return pick;
}

// One row of the comparison: a label and the renders of its three columns.
struct CompareRow {
  std::string label;
  std::filesystem::path dirs[3];
};

// The frame's fidelity figures from a render's sidecar (pipeline/fidelity.h).
std::string measures(const std::filesystem::path& dir, int frame) {
  const auto r = read_record(dir / "meta" / (frame_stem(frame) + ".json"));
  if (!r || !r->stats.contains("teeth_de_raster")) return "the raster: the reference";
  const auto& st = r->stats;
  return format("teeth dE76 %.1f  dL* %+.1f  da* %+.1f   seam x%.2f", st["teeth_de_raster"].get<double>(),
                st["teeth_dl_raster"].get<double>(), st["teeth_da_raster"].get<double>(),
                st["seam_ratio"].get<double>());
}

// Columns raster | Detailization | full method, a block of rows per variant
// and frame: each cell the region around the mouth (the bounding box of the
// full renders' masks, padded) magnified 3x with the measures under it.
Rgba8Image compare_sheet(const std::vector<CompareRow>& variants, const std::vector<int>& frames,
                         const std::vector<std::string>& titles) {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1, w = 0, h = 0;
  for (int f : frames) {
    const Rgba8Image m = read_image(variants.front().dirs[2] / "mask" / (frame_stem(f) + ".png"));
    w = m.width;
    h = m.height;
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x)
        if (m.at(x, y)[0] > 0) x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  }
  if (x1 < 0) x0 = 0, y0 = 0, x1 = w - 1, y1 = h - 1;
  const int pad = 16;
  x0 = std::max(0, x0 - pad), y0 = std::max(0, y0 - pad), x1 = std::min(w - 1, x1 + pad), y1 = std::min(h - 1, y1 + pad);
  const int cw = (x1 - x0 + 1) * 3, ch = (y1 - y0 + 1) * 3, gap = 6, title = 28, cap = 24, label = 26;
  const int block = label + int(frames.size()) * (ch + cap + gap);
  cv::Mat sheet(title + int(variants.size()) * block, 3 * (cw + gap) - gap, CV_8UC4, cv::Scalar(30, 30, 30, 255));
  for (int c = 0; c < 3; ++c)
    cv::putText(sheet, titles[size_t(c)], cv::Point(c * (cw + gap) + 6, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(235, 235, 235, 255), 1, cv::LINE_AA);
  for (size_t v = 0; v < variants.size(); ++v) {
    const int by = title + int(v) * block;
    cv::putText(sheet, variants[v].label, cv::Point(6, by + 19), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(120, 220, 255, 255), 1, cv::LINE_AA);
    for (size_t r = 0; r < frames.size(); ++r)
      for (int c = 0; c < 3; ++c) {
        const std::filesystem::path& d = variants[v].dirs[c];
        Rgba8Image img = read_image(d / "frames" / (frame_stem(frames[r]) + ".png"));
        cv::Mat src(img.height, img.width, CV_8UC4, img.px.data());
        cv::Mat cell;
        cv::resize(src(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1)), cell, cv::Size(cw, ch), 0, 0, cv::INTER_NEAREST);
        const int y = by + label + int(r) * (ch + cap + gap);
        cell.copyTo(sheet(cv::Rect(c * (cw + gap), y, cw, ch)));
        cv::putText(sheet, format("frame %d: ", frames[r]) + measures(d, frames[r]), cv::Point(c * (cw + gap) + 4, y + ch + 17),
                    cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(220, 220, 220, 255), 1, cv::LINE_AA);
      }
  }
  Rgba8Image out(sheet.cols, sheet.rows);
  std::copy(sheet.data, sheet.data + out.px.size(), out.px.begin());
  return out;
}

// Issue 14's remedies side by side on one frame, in the database's frame:
// per row a variant of Detailization's options, columns the raster's crop,
// Detailization without Poisson and the full method, with the
// fidelity figures over the teeth (ids 2-3) under each; the mouth at 3x.
struct Remedy {
  std::string label;
  DetailOptions opt;
};
std::vector<Remedy> remedies() {
  std::vector<Remedy> r;
  DetailOptions o = paper_detail_options();
  r.push_back({"the paper's (--detail-colour paper)", o});
  o.shift_patches = true;
  r.push_back({"paper + mean-shifted patches (--patch-colour shifted)", o});
  o.luma_poisson = true;
  r.push_back({"+ luminance-only transition (--poisson-colour luma)", o});
  DetailOptions b = o;
  b.poisson_band = 3;
  r.push_back({"+ boundary band 3 (--poisson-band 3)", b});
  DetailOptions a = o;
  a.poisson_agree = 16;
  r.push_back({"+ agreement band 16 (--poisson-agree 16)", a});
  r.push_back({"keep: shifted, luma, band 2, agree 12 (the default)", keep_teeth_options()});
  DetailOptions m = keep_teeth_options();
  m.mean_removed_search = true;
  r.push_back({"keep + colour-normalised search (--patch-distance mean-removed)", m});
  return r;
}

Rgba8Image remedies_sheet(const Rgba8Image& crop, const std::vector<uint8_t>& mask, const std::vector<uint8_t>& ids,
                          Detailer& det, int frame) {
  const std::vector<uint8_t> teeth = tooth_pixels(ids, mask);
  const std::vector<Remedy> rs = remedies();
  // The mask's bounding box, padded, at 3x.
  int x0 = crop.width, y0 = crop.height, x1 = -1, y1 = -1;
  for (int y = 0; y < crop.height; ++y)
    for (int x = 0; x < crop.width; ++x)
      if (mask[size_t(y) * crop.width + x] > 127) x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  if (x1 < 0) x0 = 0, y0 = 0, x1 = crop.width - 1, y1 = crop.height - 1;
  const int pad = 10;
  x0 = std::max(0, x0 - pad), y0 = std::max(0, y0 - pad);
  x1 = std::min(crop.width - 1, x1 + pad), y1 = std::min(crop.height - 1, y1 + pad);
  const int s = 3, cw = (x1 - x0 + 1) * s, ch = (y1 - y0 + 1) * s, gap = 6, title = 28, cap = 22, label = 24;
  const int block = label + ch + cap + gap;
  cv::Mat sheet(title + int(rs.size()) * block, 3 * (cw + gap) - gap, CV_8UC4, cv::Scalar(30, 30, 30, 255));
  const char* titles[3] = {"raster (database frame)", "Detailization, no Poisson", "full method"};
  for (int c = 0; c < 3; ++c)
    cv::putText(sheet, titles[c], cv::Point(c * (cw + gap) + 6, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(235, 235, 235, 255), 1, cv::LINE_AA);
  for (size_t v = 0; v < rs.size(); ++v) {
    const int by = title + int(v) * block;
    cv::putText(sheet, rs[v].label, cv::Point(6, by + 17), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(120, 220, 255, 255), 1, cv::LINE_AA);
    DetailOptions no = rs[v].opt;
    no.seamless = false;
    const Rgba8Image cells[3] = {crop, det.run(crop, mask, no), det.run(crop, mask, rs[v].opt)};
    for (int c = 0; c < 3; ++c) {
      Rgba8Image img = cells[c];
      // As render pastes it: the mask's pixels only.
      for (size_t p = 0; p < mask.size(); ++p)
        if (mask[p] <= 127) std::copy_n(&crop.px[p * 4], 4, &img.px[p * 4]);
      cv::Mat src(img.height, img.width, CV_8UC4, img.px.data()), cell;
      cv::resize(src(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1)), cell, cv::Size(cw, ch), 0, 0, cv::INTER_NEAREST);
      const int y = by + label;
      cell.copyTo(sheet(cv::Rect(c * (cw + gap), y, cw, ch)));
      std::string text = format("frame %d: the raster", frame);
      if (c > 0) {
        const Fidelity f = fidelity_over(crop, img, teeth, mask);
        text = format("dE76 %.1f  dL* %+.1f  da* %+.1f  seam x%.2f", f.de_raster, f.dl_raster, f.da_raster,
                      f.seam_ratio);
      }
      cv::putText(sheet, text, cv::Point(c * (cw + gap) + 4, y + ch + 16), cv::FONT_HERSHEY_SIMPLEX, 0.42,
                  cv::Scalar(220, 220, 220, 255), 1, cv::LINE_AA);
    }
  }
  Rgba8Image out(sheet.cols, sheet.rows);
  std::copy(sheet.data, sheet.data + out.px.size(), out.px.begin());
  return out;
}

}  // namespace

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

  // The whole method on every frame (paper Fig. 3), from the front of the
  // turned head, as frames and a video.
  RenderJob rj;
  rj.inputs = dataset_files(dopt.out);
  rj.out = dir / "render";
  rj.view = {true, 33, 0};  // the head is turned 33 degrees while it speaks: look at it from the front
  rj.video = dir / "render.mp4";
  rj.cpu = job.cpu;
  rj.device = job.device;
  rj.force = true;  // the dataset was just regenerated
  const RenderSummary rs = run_render(rj, say_line, [&](const RenderProgress& p) {
    if (p.done % 10 == 0 || p.done == p.total)
      say(format("render: frame %d/%d, %.2f fps, ETA %.0f s", p.done, p.total, p.fps, p.eta_s));
  });
  say(format("innermouth: %d frames rendered (%.2f fps on %s) in %s, video %s", rs.rendered, rs.fps, rs.device.c_str(),
             rj.out.c_str(), rj.video.c_str()));

  // Fig. 10 for this speaker: raster | Detailization | + Poisson, keeping
  // the speaker's teeth (the default, docs/detail.md) and the paper's way,
  // with the fidelity measures under each (issue 14). The main render above
  // is the default's full method.
  const std::vector<int> rows = widest_frames(dopt.out, job.compare_frames);
  std::string spec;
  for (int f : rows) spec += (spec.empty() ? "" : ",") + std::to_string(f);
  auto variant = [&](const char* name, bool detail, bool seamless, const DetailOptions& base) {
    RenderJob v = rj;
    v.out = dir / "compare" / name;
    v.detail = detail;
    v.detail_options = base;
    v.detail_options.seamless = seamless;
    v.frames = spec;
    v.video.clear();
    run_render(v);
    return v.out;
  };
  const auto raster = variant("raster", false, true, paper_detail_options());
  const auto kept_noseam = variant("keep-no-seamless", true, false, keep_teeth_options());
  const auto noseam = variant("paper-no-seamless", true, false, paper_detail_options());
  const auto paper = variant("paper", true, true, paper_detail_options());
  write_image_atomic(dir / "compare.png",
                     compare_sheet({{"keeping the speaker's teeth (the default, --detail-colour keep)",
                                     {raster, kept_noseam, rj.out}},
                                    {"the paper's blend and Poisson transition (--detail-colour paper)",
                                     {raster, noseam, paper}}},
                                   rows,
                                   {"raster (the speaker's teeth, lit)", "Detailization, no Poisson", "full method"}));
  say("innermouth: " + (dir / "compare.png").string() + ": frames " + spec +
      " as the raster, after Detailization, and after the full method, keeping the teeth's colour and the paper's way");

  // The remedies one by one (issue 14) on the widest frame, in the
  // database's frame (preview's crops and ids; one Detailer for all).
  {
    PreviewJob pj;
    pj.inputs = rj.inputs;
    pj.out = dir / "remedies-preview";
    pj.frames = std::to_string(widest_frames(dopt.out, 1).front());  // the frame of widest opening
    pj.view = rj.view;
    pj.device = job.device;
    pj.force = true;
    run_preview(pj);
    const std::string name = frame_stem(std::stoi(pj.frames)) + ".png";
    const MouthDb db = load_mouth_db(rj.inputs.mouth_db);
    std::unique_ptr<vk::Context> ctx;
    if (!job.cpu) ctx = std::make_unique<vk::Context>(context_options(job.device));
    Detailer det(ctx.get(), db, job.cpu ? Backend::Cpu : Backend::Vulkan);
    const Rgba8Image crop = read_image(pj.out / "mouth" / name);
    const std::vector<uint8_t> mask = read_mask(pj.out / "mouth-mask" / name, db.width, db.height);
    const std::vector<uint8_t> ids = read_ids_image(pj.out / "mouth-ids" / name, db.width, db.height);
    write_image_atomic(dir / "remedies.png", remedies_sheet(crop, mask, ids, det, std::stoi(pj.frames)));
    if (ctx) check_validation(*ctx);
    say("innermouth: " + (dir / "remedies.png").string() + ": frame " + pj.frames +
        " through each of issue 14's remedies (raster, Detailization, full method; docs/quality.md)");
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
