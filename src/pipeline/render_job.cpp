#include "pipeline/render_job.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "composite/mouth_align.h"
#include "core/error.h"
#include "core/staged_dir.h"
#include "core/frame_range.h"
#include "detail/detail.h"
#include "mouthdb/mouth_db.h"
#include "phonetics/align.h"
#include "phonetics/flite_timing.h"
#include "phonetics/syllables.h"
#include "phonetics/textgrid.h"
#include "pipeline/device.h"
#include "pipeline/fidelity.h"
#include "pipeline/flicker.h"
#include "pipeline/frame_chain.h"
#include "pipeline/host_chain.h"
#include "pipeline/render_files.h"
#include "video/encoder.h"
#include "vk/check.h"
#include "vk/context.h"

namespace im::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

namespace {

constexpr const char* kVersion = "innermouth 0.1.0";
constexpr int64_t kFidelityMinTeeth = 50;  // tooth pixels for a frame to count in render.json's fidelity

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// A bounded multi-producer multi-consumer queue: push blocks while full, pop
// returns nullopt once closed and empty.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t cap) : cap_(std::max<size_t>(1, cap)) {}
  void push(T v) {
    std::unique_lock l(m_);
    not_full_.wait(l, [&] { return q_.size() < cap_ || closed_; });
    if (closed_) return;
    q_.push_back(std::move(v));
    not_empty_.notify_one();
  }
  std::optional<T> pop() {
    std::unique_lock l(m_);
    not_empty_.wait(l, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return std::nullopt;
    T v = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return v;
  }
  void close() {
    std::lock_guard l(m_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

 private:
  size_t cap_;
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<T> q_;
  bool closed_ = false;
};

// The first error of any host thread, rethrown by the frame loop.
struct FirstError {
  std::mutex m;
  std::exception_ptr e;
  void set(std::exception_ptr p) {
    std::lock_guard l(m);
    if (!e) e = p;
  }
  bool any() {
    std::lock_guard l(m);
    return bool(e);
  }
  void rethrow() {
    std::lock_guard l(m);
    if (e) std::rethrow_exception(e);
  }
};

// One finished frame on its way to the files (and the video).
struct Finished {
  int frame = 0;
  Rgba8Image colour;
  std::vector<uint8_t> alpha;  // the mask/ image
  std::vector<uint32_t> ids;   // EXR only
  std::vector<float> depth;    // EXR only
  json stats;
};

}  // namespace

fs::path timing_syllables(const fs::path& syllables, const fs::path& textgrid, const std::string& text,
                          const fs::path& audio, const fs::path& out_file, const std::string& command) {
  if (!syllables.empty()) return syllables;
  const double fps = double(kAnimationFps);
  std::vector<SyllableLine> lines;
  std::string name;
  if (!textgrid.empty()) {
    name = textgrid.string();
    lines = phon::syllables_from_textgrid(textgrid, fps);
  } else if (!text.empty()) {
    name = audio.empty() ? "--text" : audio.string();
    lines = audio.empty() ? phon::syllables_from_text(text, fps) : phon::syllables_from_audio(audio, text, fps);
  } else {
    return {};
  }
  if (lines.empty()) throw InputError(where(name, "", "no syllables (expected at least one)"));
  write_syllables(out_file, lines, "the timing of " + name + ", as innermouth " + command + " used it");
  return out_file;
}

namespace {

// The syllables of the job's timing as a file `load_scene_inputs` can read:
// the given syllable file, or OUT/syllables.txt made from a TextGrid or text.
fs::path syllable_file(const RenderJob& job) {
  const fs::path p = timing_syllables(job.inputs.syllables, job.textgrid, job.text, job.audio,
                                      job.out / "syllables.txt", "render");
  if (p.empty()) throw UsageError("render: a timing is required (--syllables, --textgrid or --text)");
  return p;
}

// Everything that can change a frame's bytes.
RunKey run_key(const RenderJob& job, const InputFiles& f, const vk::Context& ctx) {
  json in;
  const std::pair<const char*, const fs::path*> files[] = {
      {"animation", &f.animation}, {"landmarks", &f.landmarks}, {"teeth", &f.teeth},
      {"teeth_landmarks", &f.teeth_landmarks}, {"syllables", &f.syllables}, {"tongue_db", &f.tongue_db},
      {"wall", &f.wall}, {"mouth_db", &f.mouth_db}};
  for (const auto& [name, p] : files)
    if (!p->empty()) in[name] = input_entry(*p);
  json opt;
  opt["size"] = {job.width, job.height};
  opt["view"] = job.view.orbit ? json{job.view.yaw_deg, job.view.pitch_deg} : json("gltf");
  opt["detail"] = job.detail;
  opt.update(detail_options_json(job.detail_options));
  opt["format"] = job.format == FrameFormat::Exr ? "exr" : "png";
  opt["backend"] = job.cpu ? "cpu" : "vulkan";
  opt["device"] = ctx.device_name();
  opt["driver_version"] = ctx.props().driverVersion;
  opt["innermouth"] = kVersion;
  // The program's own bytes: a rebuilt innermouth may make other pixels, so
  // its frames never count as another build's.
  opt["build"] = hash_path("/proc/self/exe");
  return make_run_key(std::move(in), std::move(opt));
}

fs::path sidecar_path(const fs::path& out, int frame) { return out / "meta" / (frame_stem(frame) + ".json"); }
std::string frame_file(int frame, FrameFormat fmt) {
  return "frames/" + frame_stem(frame) + (fmt == FrameFormat::Exr ? ".exr" : ".png");
}
std::string mask_file(int frame) { return "mask/" + frame_stem(frame) + ".png"; }

// The sidecars already in OUT: those of this run's key (complete when their
// files match) and those of another key.
struct Existing {
  std::set<int> complete;
  std::vector<FrameRecord> foreign;
};

Existing scan(const fs::path& out, const RunKey& key) {
  Existing e;
  std::error_code ec;
  const fs::path meta = out / "meta";
  if (!fs::is_directory(meta, ec)) return e;
  std::vector<fs::path> files;
  for (const auto& d : fs::directory_iterator(meta, ec))
    if (d.path().extension() == ".json" && d.path().filename().string().find(".tmp-") == std::string::npos)
      files.push_back(d.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& p : files) {
    const std::optional<FrameRecord> r = read_record(p);
    if (!r || p.stem().string() != frame_stem(r->frame)) continue;  // unreadable: not complete, rendered again
    if (r->key != key.hash)
      e.foreign.push_back(*r);
    else if (record_files_match(out, *r))
      e.complete.insert(r->frame);
  }
  return e;
}

void remove_foreign(const fs::path& out, const std::vector<FrameRecord>& foreign) {
  std::error_code ec;
  for (const FrameRecord& r : foreign) {
    fs::remove(sidecar_path(out, r.frame), ec);  // first: a frame without its sidecar is never complete
    if (!r.file.empty() && r.file.find("..") == std::string::npos) fs::remove(out / r.file, ec);
    if (!r.mask_file.empty() && r.mask_file.find("..") == std::string::npos) fs::remove(out / r.mask_file, ec);
  }
}

// Writes a finished frame's files, then its sidecar (last: it is what makes
// the frame complete).
void write_frame(const fs::path& out, const RunKey& key, FrameFormat fmt, const Finished& f) {
  FrameRecord r;
  r.frame = f.frame;
  r.key = key.hash;
  r.key_json = key.json;
  r.file = frame_file(f.frame, fmt);
  r.mask_file = mask_file(f.frame);
  if (fmt == FrameFormat::Exr)
    write_exr_atomic(out / r.file, f.colour, f.alpha, f.ids, f.depth);
  else
    write_image_atomic(out / r.file, f.colour);
  write_grey_atomic(out / r.mask_file, f.colour.width, f.colour.height, f.alpha.data());
  r.file_xxh3 = hash_path(out / r.file, &r.file_bytes);
  r.mask_xxh3 = hash_path(out / r.mask_file, &r.mask_bytes);
  r.stats = f.stats;
  write_text_atomic(sidecar_path(out, f.frame), record_json(r).dump(1) + "\n");
}

// render.json: the run and every complete frame of its key in OUT (a farm's
// tasks each rewrite it with all the frames finished so far).
void write_render_json(const fs::path& out, const RunKey& key, const RenderJob& job, const vk::Context& ctx,
                       const Animation& anim, const RenderSummary& sum) {
  json j;
  j["format"] = "innermouth-render";
  j["version"] = 1;
  j["innermouth"] = kVersion;
  j["key"] = key.hash;
  j["inputs"] = key.json["inputs"];
  j["options"] = key.json["options"];
  j["options"]["frames"] = job.frames.empty() ? "all" : job.frames;
  j["options"]["video"] = job.video.string();
  j["options"]["audio"] = job.audio.string();
  j["options"]["search"] = search_mode_name(job.search);  // not in the key: every mode gives the same frames
  j["animation"] = {{"frames", anim.frames()}, {"fps", anim.fps()}};
  j["device"] = {{"name", ctx.device_name()}, {"driver_version", ctx.props().driverVersion},
                 {"api_version", {VK_API_VERSION_MAJOR(ctx.props().apiVersion), VK_API_VERSION_MINOR(ctx.props().apiVersion),
                                  VK_API_VERSION_PATCH(ctx.props().apiVersion)}},
                 {"cpu_device", ctx.is_cpu()}};
  j["validation"] = {{"enabled", ctx.validation_enabled()}, {"errors", ctx.validation_errors()}};
  j["this_run"] = {{"frames", sum.total}, {"rendered", sum.rendered}, {"skipped", sum.skipped},
                   {"seconds", sum.seconds}, {"fps", sum.fps}};
  json frames = json::array();
  std::vector<FlickerPair> flicker;
  for (int f = 0; f < anim.frames(); ++f) {
    const std::optional<FrameRecord> r = read_record(sidecar_path(out, f));
    if (!r || r->key != key.hash) continue;
    json e;
    e["frame"] = f;
    e["file"] = r->file;
    e["mask"] = r->mask_file;
    e["xxh3"] = r->file_xxh3;
    e["stats"] = r->stats;
    if (r->stats.contains("flicker_pixels"))
      flicker.push_back({r->stats["flicker_output"].get<double>(), r->stats["flicker_raster"].get<double>(),
                         r->stats["flicker_pixels"].get<int64_t>()});
    frames.push_back(e);
  }
  j["frames"] = frames;
  // Fidelity to the speaker's teeth (pipeline/fidelity.h): medians over the
  // frames that show at least kFidelityMinTeeth tooth pixels.
  {
    std::vector<double> de, dl, da, dep, seam;
    for (const json& e : frames) {
      const json& st = e["stats"];
      if (st.contains("seam_ratio") && st["seam_raster"].get<double>() > 0) seam.push_back(st["seam_ratio"].get<double>());
      if (!st.contains("teeth_de_raster") || st["teeth_pixels"].get<int64_t>() < kFidelityMinTeeth) continue;
      de.push_back(st["teeth_de_raster"].get<double>());
      dl.push_back(st["teeth_dl_raster"].get<double>());
      da.push_back(st["teeth_da_raster"].get<double>());
      if (st["teeth_de_photo"].get<double>() >= 0) dep.push_back(st["teeth_de_photo"].get<double>());
    }
    auto median = [](std::vector<double> v) -> json {
      if (v.empty()) return nullptr;
      std::sort(v.begin(), v.end());
      return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    };
    j["fidelity"] = {{"frames_with_teeth", de.size()},
                     {"min_teeth_pixels", kFidelityMinTeeth},
                     {"median_de76_raster", median(de)},
                     {"median_dl_raster", median(dl)},
                     {"median_da_raster", median(da)},
                     {"median_de76_photo", median(dep)},
                     {"median_seam_ratio", median(seam)},
                     {"definition", "over the tooth pixels (raster ids 2-3 in the mask): mean CIE Lab of the output "
                                    "against the raster's and the teeth photo's (Delta E76, L* and a* shifts); seam: "
                                    "mean luminance gradient over the mask's boundary band, output over raster"}};
  }
  // Temporal coherence over the frame pairs the sidecars hold (both frames
  // rendered in one run): pipeline/flicker.h.
  const FlickerScore fs = flicker_score(flicker);
  j["flicker"] = {{"score", fs.score},
                  {"output_mean_abs_dY", fs.output},
                  {"raster_mean_abs_dY", fs.raster},
                  {"pairs", fs.pairs},
                  {"pixels", fs.pixels},
                  {"definition", "inside the inner-mouth mask of either frame, mean |dY| (Rec. 601 on 8-bit sRGB) "
                                 "of the output over that of the raster, pixel-weighted over consecutive pairs"}};
  write_text_atomic(out / "render.json", j.dump(1) + "\n");
}

// Detailization of one rendered frame into `fin`: on the device (`chain`),
// stage by stage on the CPU (`host`), or neither (--no-detail, or a shut
// mouth): the raster's frame and mask.
void detail_frame(preview::SceneFrame& sf, FrameChain* chain, HostChain* host, const DetailOptions& opt,
                  Finished& fin) {
  json& st = fin.stats;
  if ((!chain && !host) || sf.mask_pixels == 0) {
    fin.colour = std::move(sf.raster.colour);
    sf.raster.colour.px.clear();  // says "the output is the raster" to the caller (flicker)
    fin.alpha = sf.mask;
    return;
  }
  const auto t = Clock::now();
  DetailStats ds;
  if (chain) {
    FrameChain::Result r = chain->run(sf.raster.colour, sf.mask, sf.align, opt);
    st["chain_ms"] = ms_since(t);  // crop to paste, one submit (two with Poisson's check) and one read-back
    st["chain_gpu_ms"] = r.gpu_ms;
    st["crop_gpu_ms"] = r.crop_gpu_ms;
    st["search_gpu_ms"] = r.detail.search_gpu_ms;
    st["blend_gpu_ms"] = r.detail.blend_gpu_ms;
    st["poisson_gpu_ms"] = r.detail.poisson_gpu_ms;
    st["paste_gpu_ms"] = r.paste_gpu_ms;
    st["submits"] = r.submits;
    st["downloads"] = r.downloads;
    ds = r.detail;
    fin.colour = std::move(r.frame);
    fin.alpha = std::move(r.alpha);
  } else {
    HostChain::Result r = host->run(sf.raster.colour, sf.mask, sf.align, opt);
    st["crop_ms"] = r.crop_ms;
    st["detail_ms"] = r.detail_ms;
    st["search_ms"] = r.detail.search_ms;
    st["blend_ms"] = r.detail.blend_ms;
    st["poisson_ms"] = r.detail.poisson_ms;
    st["paste_ms"] = r.paste_ms;
    ds = r.detail;
    fin.colour = std::move(r.pasted.frame);
    fin.alpha = std::move(r.pasted.alpha);
  }
  st["searched_patches"] = ds.searched;
  st["poisson_cycles"] = ds.poisson_iterations;
  st["poisson_error_estimate"] = ds.poisson_error_estimate;
  st["poisson_unknowns"] = ds.poisson_unknowns;
  // The exact search this frame ran (detail/search_policy.h) and, when it
  // pruned, the share of candidates it costed exactly and the queries that
  // fell back to brute force.
  st["search"] = ds.pruned ? "pruned" : "exhaustive";
  if (ds.pruned) {
    st["search_evaluated_fraction"] = ds.counts.fraction();
    st["search_dense_queries"] = ds.counts.dense_queries;
  }
}

// A call the validation layer reports (a buffer of size 0,
// VUID-VkBufferCreateInfo-size-00912) and drivers survive.
void make_a_validation_error(const vk::Context& ctx) {
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = 0;
  bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer b = VK_NULL_HANDLE;
  vkCreateBuffer(ctx.device(), &bi, nullptr, &b);
  if (b) vkDestroyBuffer(ctx.device(), b, nullptr);
}

}  // namespace

RenderSummary run_render(const RenderJob& job, const Say& say, const OnProgress& progress) {
  if (job.out.empty()) throw UsageError("--out: required");
  if (job.inputs.mouth_db.empty() && job.detail)
    throw UsageError("--mouth-db: required (or a dataset with a mouth-db/, or --no-detail)");
  if (!job.video.empty() && job.video.extension() != ".mp4")
    throw UsageError("--video: expected a .mp4 file name, got \"" + job.video.string() + "\"");
  std::error_code ec;
  if (fs::exists(job.out, ec) && !fs::is_directory(job.out, ec))
    throw UsageError("--out: " + job.out.string() + " exists and is not a directory");
  // Folders made here are removed again if the run fails before anything is
  // in them; frames finished before a failure stay (a rerun resumes).
  OutputSet dirs;
  dirs.make_dir(job.out);

  const auto t0 = Clock::now();
  InputFiles files = job.inputs;
  files.syllables = syllable_file(job);
  const std::unique_ptr<SceneInputs> in = load_scene_inputs(files);
  const LabMean photo_lab = teeth_photo_lab(in->extraction);
  const std::vector<int> frames = parse_frame_range(job.frames, in->anim.frames());

  vk::Context ctx(context_options(job.device));
  const RunKey key = run_key(job, files, ctx);
  Existing have = scan(job.out, key);
  if (!have.foreign.empty()) {
    const FrameRecord& r = have.foreign.front();
    if (!job.force)
      throw UsageError(where(job.out.string(), "",
                             std::to_string(have.foreign.size()) + " frame(s) (frame " + std::to_string(r.frame) +
                                 " first) were rendered with other inputs or options (" +
                                 describe_key_change(r.key_json, key.json) +
                                 "); give --force to replace them, or another --out"));
    remove_foreign(job.out, have.foreign);
    tell(say, format("innermouth render: removed %zu frame(s) of another render from %s (--force)", have.foreign.size(),
                     job.out.c_str()));
  }
  for (const char* sub : {"frames", "mask", "meta"}) dirs.make_dir(job.out / sub);  // and a killed run's leftovers go

  // Vulkan: the whole chain crop -> search -> blend -> Poisson -> paste on
  // the device (pipeline/frame_chain.h), one read-back a frame. CPU: the
  // references stage by stage (the same bytes but for the Poisson step).
  std::unique_ptr<MouthDb> db;
  std::unique_ptr<HostChain> host;
  std::unique_ptr<FrameChain> chain;
  const int todo = int(std::count_if(frames.begin(), frames.end(), [&](int f) { return !have.complete.count(f); }));
  if (job.detail && todo > 0) {
    int w = 0, h = 0;
    if (job.cpu) {  // the CPU search reads the database in place: it stays loaded
      db = std::make_unique<MouthDb>(load_mouth_db(files.mouth_db));
      host = std::make_unique<HostChain>(nullptr, *db, job.search);
      w = host->width(), h = host->height();
    } else {  // the database streamed onto the device, never whole on the host
      chain = std::make_unique<FrameChain>(ctx, files.mouth_db, job.search);
      w = chain->width(), h = chain->height();
    }
    if (w != in->db_width || h != in->db_height)
      throw InputError(where(files.mouth_db.string(), "width", "the database's images changed size while loading"));
  }
  std::unique_ptr<preview::Scene> scene;
  if (todo > 0)
    scene = std::make_unique<preview::Scene>(ctx, in->anim, in->teeth, in->tongue_db, in->plan, in->wall,
                                             in->scene_options(job.width, job.height));
  tell(say, format("innermouth render: %zu frame(s) of %s (%d complete already), %dx%d on %s; ready in %.1f s",
                   frames.size(), files.animation.c_str(), int(frames.size()) - todo, job.width, job.height,
                   ctx.device_name().c_str(), std::chrono::duration<double>(Clock::now() - t0).count()));

  // Host threads: writers (any order) and the video encoder (frame order).
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int writers = job.threads > 0 ? job.threads : int(std::min(4u, cores));
  FirstError err;
  BoundedQueue<std::shared_ptr<const Finished>> write_q(size_t(writers) + 1);
  BoundedQueue<std::pair<int, std::shared_ptr<const Finished>>> video_q(4);
  std::vector<std::thread> pool;
  for (int i = 0; i < writers; ++i)
    pool.emplace_back([&] {
      while (auto f = write_q.pop()) {
        if (err.any()) continue;
        try {
          write_frame(job.out, key, job.format, **f);
        } catch (...) {
          err.set(std::current_exception());
        }
      }
    });
  std::unique_ptr<video::Mp4Writer> mp4;
  std::thread encoder;
  if (!job.video.empty()) {
    video::EncodeOptions eo;
    eo.fps = in->anim.fps();
    eo.audio = job.audio;
    mp4 = std::make_unique<video::Mp4Writer>(job.video, job.width, job.height, eo);
    encoder = std::thread([&] {
      while (auto item = video_q.pop()) {
        if (err.any()) continue;
        try {
          if (item->second) {
            mp4->add(item->second->colour, frame_file(item->first, job.format));
          } else {  // complete before this run: read back
            const fs::path p = job.out / frame_file(item->first, job.format);
            mp4->add(job.format == FrameFormat::Exr ? read_exr_colour(p) : read_image(p), p.string());
          }
        } catch (...) {
          err.set(std::current_exception());
        }
      }
    });
  }
  auto stop_threads = [&] {
    write_q.close();
    video_q.close();
    for (auto& t : pool) t.join();
    if (encoder.joinable()) encoder.join();
  };

  // Fault injection for the tests (docs/render.md): a validation error at
  // this frame.
  const char* fault_env = std::getenv("INNERMOUTH_FAULT_VALIDATION_AT");
  const int fault_at = fault_env && *fault_env ? std::atoi(fault_env) : -1;
  RenderSummary sum;
  sum.total = int(frames.size());
  sum.device = ctx.device_name();
  const auto tl = Clock::now();
  struct {
    int frame = -2;
    std::shared_ptr<const Finished> done;  // its output (shared with the writers, never changed)
    bool raster_is_output = false;
    Rgba8Image raster;  // its raster, unless that is the output
    std::vector<uint8_t> mask;
  } prev;  // the frame rendered last in this run
  try {
    for (size_t k = 0; k < frames.size(); ++k) {
      const int f = frames[k];
      RenderProgress pr;
      pr.frame = f;
      if (have.complete.count(f)) {
        ++sum.skipped;
        pr.skipped = true;
        if (mp4) video_q.push({f, nullptr});
      } else try {
        auto fin = std::make_shared<Finished>();
        fin->frame = f;
        json& st = fin->stats;
        auto t = Clock::now();
        preview::SceneFrame sf = scene->render(f, job.view);
        st["raster_ms"] = ms_since(t);
        st["raster_gpu_ms"] = sf.raster.gpu_ms;
        st["mask_pixels"] = sf.mask_pixels;
        detail_frame(sf, chain.get(), host.get(), job.detail_options, *fin);
        // Flicker against the frame before, when this run rendered it
        // (pipeline/flicker.h); a frame after a skipped one has none. No
        // copies: detail_frame leaves the raster in `sf` unless the output
        // is the raster itself, and the output stays shared with the writers.
        const bool raster_is_output = sf.raster.colour.px.empty();
        const Rgba8Image& raster_now = raster_is_output ? fin->colour : sf.raster.colour;
        if (prev.done && prev.frame == f - 1) {
          const FlickerPair fp = flicker_pair(prev.raster_is_output ? prev.done->colour : prev.raster,
                                              prev.done->colour, prev.mask, raster_now, fin->colour, sf.mask);
          if (fp.pixels > 0) {
            st["flicker_output"] = fp.output;
            st["flicker_raster"] = fp.raster;
            st["flicker_pixels"] = fp.pixels;
          }
        }
        // Fidelity to the speaker's teeth (pipeline/fidelity.h), when the
        // frame shows teeth and the output is not the raster itself.
        if (!raster_is_output) {
          const Fidelity fd = fidelity(raster_now, fin->colour, sf.raster.ids, sf.mask, photo_lab);
          st["teeth_pixels"] = fd.output.pixels;
          if (fd.output.pixels > 0) {
            st["teeth_lab"] = {fd.output.L, fd.output.a, fd.output.b};
            st["teeth_lab_raster"] = {fd.raster.L, fd.raster.a, fd.raster.b};
            st["teeth_de_raster"] = fd.de_raster;
            st["teeth_dl_raster"] = fd.dl_raster;
            st["teeth_da_raster"] = fd.da_raster;
            st["teeth_de_photo"] = fd.de_photo;
            st["teeth_da_photo"] = fd.da_photo;
          }
          st["seam_output"] = fd.seam_output.gradient;
          st["seam_raster"] = fd.seam_raster.gradient;
          st["seam_ratio"] = fd.seam_ratio;
        }
        prev.frame = f;
        prev.raster_is_output = raster_is_output;
        prev.raster = raster_is_output ? Rgba8Image() : std::move(sf.raster.colour);
        prev.mask = std::move(sf.mask);
        if (!job.detail) st["detail"] = false;
        if (job.format == FrameFormat::Exr) {
          fin->ids = std::move(sf.raster.ids);
          fin->depth = std::move(sf.raster.depth);
        }
        if (fault_at == f) make_a_validation_error(ctx);
        check_validation(ctx);  // a validation error stops the run here, after the frames before it
        ++sum.rendered;
        std::shared_ptr<const Finished> done = std::move(fin);
        prev.done = done;
        write_q.push(done);
        if (mp4) video_q.push({f, done});
      } catch (const vk::VulkanError& e) {  // the same kind of error, naming the frame
        throw vk::VulkanError("frame " + std::to_string(f) + ": " + e.what());
      } catch (const InputError& e) {
        throw InputError("frame " + std::to_string(f) + ": " + e.what());
      } catch (const UsageError&) {
        throw;
      } catch (const std::exception& e) {
        throw std::runtime_error("frame " + std::to_string(f) + ": " + e.what());
      }
      err.rethrow();
      const double secs = std::chrono::duration<double>(Clock::now() - tl).count();
      pr.done = int(k + 1);
      pr.total = sum.total;
      pr.fps = sum.rendered > 0 && secs > 0 ? sum.rendered / secs : 0;
      const int left = int(std::count_if(frames.begin() + long(k) + 1, frames.end(),
                                         [&](int g) { return !have.complete.count(g); }));
      pr.eta_s = pr.fps > 0 ? left / pr.fps : (left == 0 ? 0 : -1);
      if (progress) progress(pr);
    }
  } catch (...) {
    stop_threads();  // every frame finished so far reaches its files
    throw;
  }
  stop_threads();
  err.rethrow();
  if (mp4) mp4->finish();
  sum.seconds = std::chrono::duration<double>(Clock::now() - tl).count();
  sum.fps = sum.rendered > 0 && sum.seconds > 0 ? sum.rendered / sum.seconds : 0;
  check_validation(ctx);
  write_render_json(job.out, key, job, ctx, in->anim, sum);
  dirs.commit();
  return sum;
}

}  // namespace im::pipeline
