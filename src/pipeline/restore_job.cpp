// `innermouth restore` (see restore_job.h).
#include "pipeline/restore_job.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "composite/mouth_align.h"
#include "core/error.h"
#include "core/frame_range.h"
#include "formats/teeth.h"
#include "phonetics/planner.h"
#include "phonetics/syllables.h"
#include "pipeline/device.h"
#include "pipeline/flicker.h"
#include "pipeline/frame_chain.h"
#include "pipeline/host_chain.h"
#include "pipeline/render_files.h"
#include "pipeline/render_job.h"
#include "preview/scene.h"
#include "raster/raster.h"
#include "video/decoder.h"
#include "video/encoder.h"
#include "vk/context.h"

namespace im::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

namespace {

constexpr uint8_t kCavity[3] = {28, 14, 14};  // where the inner-lip polygon shows nothing drawn

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

glm::vec2 mean_of(const std::vector<glm::vec2>& lm, int first, int count) {
  glm::vec2 c(0);
  for (int i = first; i < first + count; ++i) c += lm[i];
  return c / float(count);
}

// The crop into the database's frame for a filmed mouth (restore_job.h).
composite::MouthAlign filmed_align(const std::vector<glm::vec2>& lm, const MouthDb& db) {
  const glm::vec2 centre = mean_of(lm, 60, 8);
  const float half = 0.5f * glm::length(lm[64] - lm[60]);
  const glm::vec2 eyes = mean_of(lm, 42, 6) - mean_of(lm, 36, 6);
  return composite::align_mouth(centre, std::max(1.0f, half), std::atan2(eyes.y, eyes.x), db.frame, db.width,
                                db.height);
}

std::vector<glm::vec2> to_points(const std::vector<std::array<float, 2>>& p) {
  std::vector<glm::vec2> v;
  v.reserve(p.size());
  for (const auto& a : p) v.emplace_back(a[0], a[1]);
  return v;
}

}  // namespace

std::unique_ptr<RestoreTeeth> load_restore_teeth(const fs::path& photo, const fs::path& landmarks) {
  return load_restore_teeth(load_teeth(photo, landmarks));
}

std::unique_ptr<RestoreTeeth> load_restore_teeth(const TeethInput& in) {
  static std::atomic<uint64_t> next_id{1};
  auto t = std::make_unique<RestoreTeeth>();
  t->id = next_id++;
  t->photo = in.image_path;
  t->extraction = teeth::extract_teeth(in);
  t->model = model::build_teeth_model(t->extraction);
  t->place = model::place_teeth(t->extraction);
  return t;
}

phon::Plan plan_timing(const fs::path& syllables, int frames, const TongueDb& db) {
  const std::vector<phon::ParsedSyllable> syl = load_syllable_file(syllables);
  const int n = syl.empty() ? frames : std::max(frames, syl.back().frame + kAnimationFps);
  return phon::plan_tongue(syl, n, shapes_from_db(db));
}

std::vector<uint8_t> inner_lip_mask(const std::vector<glm::vec2>& lm, int width, int height, int* pixels) {
  cv::Mat m(height, width, CV_8UC1, cv::Scalar(0));
  std::vector<cv::Point> poly;
  constexpr int kShift = 4;  // fixed point: 1/16 px
  for (int i = 60; i < 68; ++i)  // continuous coordinates -> OpenCV's integer pixel centres
    poly.emplace_back(int(std::lround((lm[i].x - 0.5f) * 16)), int(std::lround((lm[i].y - 0.5f) * 16)));
  cv::fillPoly(m, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_8, kShift);
  std::vector<uint8_t> out(m.data, m.data + size_t(width) * height);
  if (pixels) *pixels = int(std::count(out.begin(), out.end(), uint8_t(255)));
  return out;
}

struct Restorer::Impl {
  vk::Context& ctx;
  const TongueDb& tongue_db;
  const Rgba8Image& wall;
  fs::path mouth_db_path;
  bool cpu;
  SearchMode search;
  MouthDb manifest;
  std::unique_ptr<MouthDb> db;  // the CPU chain reads it in place
  std::unique_ptr<FrameChain> chain;
  std::unique_ptr<HostChain> host;
  std::map<std::pair<int, int>, std::unique_ptr<raster::Renderer>> renderers;
  // Per frame size and teeth id; each keeps its own copy of the teeth model
  // (MouthObjects holds a reference), so a caller's RestoreTeeth may go.
  struct Objects {
    std::unique_ptr<model::TeethModel> teeth;
    std::unique_ptr<preview::MouthObjects> draw;
  };
  std::map<std::tuple<int, int, uint64_t>, Objects> objects;

  Impl(vk::Context& c, const TongueDb& t, const Rgba8Image& w, fs::path m, bool cp, SearchMode s)
      : ctx(c), tongue_db(t), wall(w), mouth_db_path(std::move(m)), cpu(cp), search(s) {}

  void ensure_chain() {
    if (chain || host) return;
    if (cpu) {
      db = std::make_unique<MouthDb>(load_mouth_db(mouth_db_path));
      host = std::make_unique<HostChain>(nullptr, *db, search);
    } else {
      chain = std::make_unique<FrameChain>(ctx, mouth_db_path, search);
    }
  }
};

Restorer::Restorer(vk::Context& ctx, const TongueDb& tongue_db, const Rgba8Image& wall, const fs::path& mouth_db,
                   bool cpu, SearchMode search, bool need_detail)
    : impl_(std::make_unique<Impl>(ctx, tongue_db, wall, mouth_db, cpu, search)) {
  if (!mouth_db.empty())
    impl_->manifest = load_mouth_db_manifest(mouth_db);
  else if (need_detail)
    throw UsageError("--mouth-db: required (or --no-detail)");
  else
    impl_->manifest.width = 241, impl_->manifest.height = 201;
}

Restorer::~Restorer() = default;

const MouthDb& Restorer::mouth_db_manifest() const { return impl_->manifest; }

RestoredFrame Restorer::restore(const Rgba8Image& frame, const std::vector<glm::vec2>& lm, const RestoreTeeth& teeth,
                                const TongueFrame& tongue, const RestoreOptions& opt, const model::FacePose* guess) {
  Impl& I = *impl_;
  RestoredFrame r;
  const int W = frame.width, H = frame.height;
  if (lm.size() != 68) throw InputError("landmarks: expected 68 points, got " + std::to_string(lm.size()));
  r.mask = inner_lip_mask(lm, W, H, &r.mask_pixels);
  r.stats["mask_pixels"] = r.mask_pixels;
  if (r.mask_pixels < opt.min_mouth_pixels) {
    r.reason = "mouth shut (" + std::to_string(r.mask_pixels) + " px inside the inner lips, under " +
               std::to_string(opt.min_mouth_pixels) + ")";
    r.out = frame;
    r.mask.clear();
    return r;
  }

  auto t = Clock::now();
  r.pose = model::estimate_pose(lm, model::default_camera(W, H), guess);
  r.jaw = model::jaw_angle(r.pose, lm);
  const model::TeethPose tp = model::pose_teeth(teeth.place, r.pose, r.jaw);
  r.stats["pose_ms"] = ms_since(t);
  const glm::dvec3 ang = r.pose.angles_deg();
  r.stats["pose"] = {{"yaw_deg", ang.x}, {"pitch_deg", ang.y}, {"roll_deg", ang.z},
                     {"distance_mm", r.pose.t.z}, {"rms_px", r.pose.rms_px}};
  r.stats["jaw_deg"] = r.jaw * 180.0 / std::numbers::pi;
  r.stats["jaw_opening_deg"] = tp.jaw_delta * 180.0 / std::numbers::pi;

  // The raster: rows, wall and tongue with the frame's camera.
  t = Clock::now();
  auto& rend = I.renderers[{W, H}];
  if (!rend) rend = std::make_unique<raster::Renderer>(I.ctx, W, H);
  Impl::Objects& objs = I.objects[{W, H, teeth.id}];
  if (!objs.draw) {
    objs.teeth = std::make_unique<model::TeethModel>(teeth.model);
    objs.draw = std::make_unique<preview::MouthObjects>(*rend, *objs.teeth, I.tongue_db, I.wall, 0.55f);
  }
  const float z = float(std::max(1.0, r.pose.t.z));
  const glm::mat4 clip = model::clip_from_camera(r.pose.cam, 0.1f * z, 10.0f * z);
  objs.draw->draw(*rend, clip, tp.upper, tp.lower, tongue);
  raster::Frame rf = rend->render(glm::vec4(0, 0, 0, 1));
  r.stats["raster_ms"] = ms_since(t);
  r.stats["raster_gpu_ms"] = rf.gpu_ms;
  r.stats["tongue_image"] = tongue.image;

  r.raster = frame;
  for (size_t i = 0; i < r.mask.size(); ++i) {
    if (!r.mask[i]) continue;
    uint8_t* d = &r.raster.px[i * 4];
    if (rf.ids[i] != preview::kIdNone)
      std::copy_n(&rf.colour.px[i * 4], 3, d);
    else
      std::copy_n(kCavity, 3, d);
    d[3] = 255;
  }

  if (!opt.detail) {
    r.out = r.raster;
  } else {
    I.ensure_chain();
    const composite::MouthAlign a = filmed_align(lm, I.manifest);
    const DetailOptions& dopt = opt.chain;
    t = Clock::now();
    DetailStats ds;
    if (I.chain) {
      FrameChain::Result cr = I.chain->run(r.raster, r.mask, a, dopt);
      r.stats["chain_gpu_ms"] = cr.gpu_ms;
      r.stats["search_gpu_ms"] = cr.detail.search_gpu_ms;
      r.stats["poisson_gpu_ms"] = cr.detail.poisson_gpu_ms;
      ds = cr.detail;
      r.out = std::move(cr.frame);
    } else {
      HostChain::Result hr = I.host->run(r.raster, r.mask, a, dopt);
      r.stats["search_ms"] = hr.detail.search_ms;
      r.stats["poisson_ms"] = hr.detail.poisson_ms;
      ds = hr.detail;
      r.out = std::move(hr.pasted.frame);
    }
    r.stats["chain_ms"] = ms_since(t);
    r.stats["search"] = ds.pruned ? "pruned" : "exhaustive";
    r.stats["searched_patches"] = ds.searched;
    // Only the inner-lip region changes: the paste's soft edge is cut there.
    for (size_t i = 0; i < r.mask.size(); ++i)
      if (!r.mask[i]) std::copy_n(&frame.px[i * 4], 4, &r.out.px[i * 4]);
  }
  r.restored = true;
  return r;
}

// --- The command ---------------------------------------------------------------

namespace {

// Frames from an image, a directory of images, or a video, one at a time.
class FrameSource {
 public:
  explicit FrameSource(const fs::path& input) {
    std::error_code ec;
    if (!fs::exists(input, ec)) throw InputError(where(input.string(), "", "no such file or directory"));
    if (fs::is_directory(input, ec)) {
      files_ = image_files_in(input);
      if (files_.empty()) throw InputError(where(input.string(), "", "no image files in the directory"));
    } else if (video::is_video_file(input)) {
      reader_ = std::make_unique<video::VideoReader>(input);
    } else {
      files_ = {input};
    }
  }
  bool is_video() const { return bool(reader_); }
  // The frame count (a video's may be the container's estimate).
  int count() const { return reader_ ? int(std::max<int64_t>(0, reader_->info().frames)) : int(files_.size()); }
  double fps() const { return reader_ ? reader_->info().fps() : 0.0; }
  bool has_audio() const { return reader_ && reader_->info().has_audio; }
  // The next frame's image and name (the file's stem, or NNNN); false at the end.
  bool next(Rgba8Image& img, std::string& name, fs::path& path) {
    if (reader_) {
      if (!reader_->next(img)) return false;
      name = frame_stem(int(reader_->decoded() - 1));
      path.clear();
      return true;
    }
    if (k_ >= files_.size()) return false;
    path = files_[k_++];
    img = read_image(path);
    name = path.stem().string();
    return true;
  }

 private:
  std::vector<fs::path> files_;
  size_t k_ = 0;
  std::unique_ptr<video::VideoReader> reader_;
};

// dlib's points smoothed over a video (restore_job.h).
struct Smoother {
  std::vector<glm::vec2> prev;
  std::vector<glm::vec2> operator()(const std::vector<glm::vec2>& lm) {
    if (prev.size() == lm.size()) {
      const float eye = glm::length(mean_of(lm, 42, 6) - mean_of(lm, 36, 6));
      float jump = 0;
      for (size_t i = 0; i < lm.size(); ++i) jump = std::max(jump, glm::length(lm[i] - prev[i]));
      if (jump <= 0.25f * eye) {
        for (size_t i = 0; i < lm.size(); ++i) prev[i] = 0.5f * prev[i] + 0.5f * lm[i];
        return prev;
      }
    }
    prev = lm;
    return prev;
  }
};

}  // namespace

RestoreSummary run_restore(const RestoreJob& job, const Say& say) {
  if (job.out.empty()) throw UsageError("--out: required");
  if (job.input.empty()) throw UsageError("--input: required");
  if (job.teeth.empty()) throw UsageError("--teeth: required");
  if (job.tongue_db.empty()) throw UsageError("--tongue-db: required");
  if (job.wall.empty()) throw UsageError("--wall: required");
  if (job.options.detail && job.mouth_db.empty()) throw UsageError("--mouth-db: required (or --no-detail)");
  if (!job.video.empty() && job.video.extension() != ".mp4")
    throw UsageError("--video: expected a .mp4 file name, got \"" + job.video.string() + "\"");
  std::error_code ec;
  if (fs::exists(job.out / "restore.json", ec) && !job.force)
    throw UsageError(where(job.out.string(), "", "holds a restore already (restore.json); give --force or another --out"));
  if (fs::exists(job.out, ec) && !fs::is_directory(job.out, ec))
    throw UsageError("--out: " + job.out.string() + " exists and is not a directory");
  if (job.force) fs::remove(job.out / "restore.json", ec);
  for (const char* sub : {"frames", "mask", "raster"}) {
    if (job.force) fs::remove_all(job.out / sub, ec);  // no frame of the replaced restore stays
    fs::create_directories(job.out / sub, ec);
  }
  if (ec) throw InputError(where(job.out.string(), "", "cannot create the output directory: " + ec.message()));

  const auto t0 = Clock::now();
  FrameSource src(job.input);
  const std::unique_ptr<RestoreTeeth> teeth = load_restore_teeth(job.teeth, job.teeth_landmarks);
  const TongueDb tongue_db = load_tongue_db_any(job.tongue_db);
  const Rgba8Image wall = load_wall(job.wall);
  const int total = src.count();
  const std::vector<int> wanted = parse_frame_range(job.frames, std::max(total, 1));
  const std::set<int> want(wanted.begin(), wanted.end());

  // The tongue's schedule: planned at the animation rate (30 fps) over the
  // input's duration; frame f of a video at F fps shows plan frame
  // round(f * 30 / F). Image sequences count as 30 fps.
  const double fps = src.is_video() && src.fps() > 0 ? src.fps() : double(kAnimationFps);
  const int plan_frames = std::max(1, int(std::ceil(std::max(total, 1) * kAnimationFps / fps)));
  std::optional<phon::Plan> plan;
  const fs::path syl = timing_syllables(job.syllables, job.textgrid, job.text, job.audio, job.out / "syllables.txt",
                                        "restore");
  if (!syl.empty()) plan = plan_timing(syl, plan_frames, tongue_db);

  vk::Context ctx(context_options(job.device));
  Restorer restorer(ctx, tongue_db, wall, job.mouth_db, job.cpu, job.search, job.options.detail);
  std::unique_ptr<video::Mp4Writer> mp4;

  json frames = json::array();
  RestoreSummary sum;
  Smoother smooth;
  std::optional<model::FacePose> last_pose;
  std::vector<FlickerPair> flicker;
  RestoredFrame prev;
  bool prev_restored = false;
  Rgba8Image img;
  std::string name;
  fs::path path;
  json stage_ms = json::object();
  for (int f = 0;; ++f) {
    auto td = Clock::now();
    if (!src.next(img, name, path)) break;
    const double read_ms = ms_since(td);
    if (!job.frames.empty() && !want.count(f)) continue;  // (a video's count may be an estimate: all means all)
    json e;
    e["read_ms"] = read_ms;  // the image's decode, or the video frame's
    e["frame"] = f;
    e["source"] = src.is_video() ? job.input.string() + "#" + std::to_string(f) : path.string();
    auto t = Clock::now();
    std::optional<std::vector<glm::vec2>> lm;
    if (!job.landmarks.empty()) {
      fs::path lf = job.landmarks;
      if (fs::is_directory(job.landmarks, ec)) lf = job.landmarks / (name + ".json");
      lm = to_points(load_face_landmarks(lf, path.empty() ? job.input : path, img));
      e["landmarks"] = lf.string();
    } else {
      lm = teeth::find_face_landmarks(img, path.empty() ? job.input : path, teeth::ExtractOptions{}.predictor);
      if (lm && src.is_video()) lm = smooth(*lm);
      e["landmarks"] = "dlib";
    }
    e["landmarks_ms"] = ms_since(t);
    RestoredFrame rf;
    if (!lm) {
      rf.out = img;
      rf.reason = "no face found";
      last_pose.reset();
    } else {
      const TongueFrame tf = plan ? tongue_frame(*plan, tongue_db,
                                                 std::min(plan_frames - 1, int(std::lround(f * kAnimationFps / fps))))
                                  : TongueFrame{};
      rf = restorer.restore(img, *lm, *teeth, tf, job.options, last_pose ? &*last_pose : nullptr);
      if (rf.restored) last_pose = rf.pose;
    }
    e["status"] = rf.restored ? "restored" : "passed through";
    if (!rf.restored) e["reason"] = rf.reason;
    for (auto& [k, v] : rf.stats.items()) e[k] = v;
    const std::string stem = frame_stem(f);
    t = Clock::now();
    write_image_atomic(job.out / "frames" / (stem + ".png"), rf.out);
    if (rf.restored) {
      write_grey_atomic(job.out / "mask" / (stem + ".png"), img.width, img.height, rf.mask.data());
      write_image_atomic(job.out / "raster" / (stem + ".png"), rf.raster);
    }
    e["write_ms"] = ms_since(t);
    if (!job.video.empty()) {
      t = Clock::now();
      if (!mp4) {
        video::EncodeOptions eo;
        eo.fps = fps;
        eo.audio = !job.audio.empty() ? job.audio : (src.has_audio() ? job.input : fs::path());
        mp4 = std::make_unique<video::Mp4Writer>(job.video, img.width, img.height, eo);
      }
      mp4->add(rf.out, e["source"].get<std::string>());
      e["encode_ms"] = ms_since(t);
    }
    if (rf.restored && prev_restored) {
      const FlickerPair fp = flicker_pair(prev.raster, prev.out, prev.mask, rf.raster, rf.out, rf.mask);
      flicker.push_back(fp);
      e["flicker_output"] = fp.output;
      e["flicker_raster"] = fp.raster;
    }
    for (const char* k : {"read_ms", "landmarks_ms", "pose_ms", "raster_ms", "chain_ms", "write_ms", "encode_ms"})
      if (e.contains(k)) stage_ms[k] = stage_ms.value(k, 0.0) + e[k].get<double>();
    ++sum.frames;
    (rf.restored ? sum.restored : sum.passed)++;
    prev_restored = rf.restored;
    prev = std::move(rf);
    frames.push_back(e);
    tell(say, format("restore: frame %d %s (%d/%zu)", f, e["status"].get<std::string>().c_str(), sum.frames,
                     wanted.size()));
  }
  if (mp4) {
    const auto t = Clock::now();
    mp4->finish();
    stage_ms["encode_ms"] = stage_ms.value("encode_ms", 0.0) + ms_since(t);
  }
  sum.seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  json j;
  j["format"] = "innermouth-restore";
  j["version"] = 1;
  j["inputs"] = {{"input", job.input.string()},
                 {"teeth", input_entry(job.teeth)},
                 {"teeth_landmarks", input_entry(job.teeth_landmarks)},
                 {"landmarks", job.landmarks.string()},
                 {"syllables", syl.string()},
                 {"tongue_db", job.tongue_db.string()},
                 {"mouth_db", job.mouth_db.string()},
                 {"wall", input_entry(job.wall)}};
  j["options"] = {{"detail", job.options.detail},
                  {"backend", job.cpu ? "cpu" : "vulkan"}, {"search", search_mode_name(job.search)},
                  {"frames", job.frames.empty() ? "all" : job.frames}, {"video", job.video.string()},
                  {"min_mouth_pixels", job.options.min_mouth_pixels}};
  j["options"].update(detail_options_json(job.options.chain));
  j["camera"] = "pinhole, focal max(width, height) px, principal point at the image centre, no distortion";
  j["device"] = {{"name", ctx.device_name()}, {"cpu_device", ctx.is_cpu()}};
  j["validation"] = {{"enabled", ctx.validation_enabled()}, {"errors", ctx.validation_errors()}};
  j["summary"] = {{"frames", sum.frames}, {"restored", sum.restored}, {"passed_through", sum.passed},
                  {"seconds", sum.seconds}, {"fps_input", fps}, {"stage_ms_total", stage_ms}};
  json passed = json::array();
  for (const json& e : frames)
    if (e["status"] != "restored") passed.push_back({{"frame", e["frame"]}, {"reason", e["reason"]}});
  j["passed_through"] = passed;
  if (!flicker.empty()) {
    const FlickerScore fs = flicker_score(flicker);
    sum.flicker = fs.score;
    j["flicker"] = {{"score", fs.score}, {"output_mean_abs_dY", fs.output}, {"raster_mean_abs_dY", fs.raster},
                    {"pairs", fs.pairs}, {"pixels", fs.pixels},
                    {"definition", "inside the inner-lip polygon of either frame, mean |dY| (Rec. 601 on 8-bit "
                                   "sRGB) of the output over that of the raster composite, over consecutive "
                                   "restored pairs"}};
  }
  j["frames"] = frames;
  write_text_atomic(job.out / "restore.json", j.dump(1) + "\n");
  return sum;
}

}  // namespace im::pipeline
