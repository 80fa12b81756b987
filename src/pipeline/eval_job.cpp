// `innermouth eval` (see eval_job.h).
#include "pipeline/eval_job.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/manifest_util.h"
#include "core/problems.h"
#include "formats/teeth.h"
#include "mouthdb/mouth_db.h"
#include "phonetics/planner.h"
#include "phonetics/syllables.h"
#include "pipeline/device.h"
#include "pipeline/render_files.h"
#include "pipeline/restore_job.h"
#include "teeth/teeth.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"
#include "vk/context.h"

namespace im::pipeline {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

constexpr int kApproaches = 5;
const char* const kNames[kApproaches] = {"full", "other_teeth", "still_tongue", "no_detail", "telea"};
const char* const kTitles[kApproaches] = {"(1) our method", "(2) someone else's teeth", "(3) tongue held still",
                                          "(4) before Detailization", "OpenCV inpaint (Telea)"};
const double kPaper[kApproaches] = {15.65, 14.46, 13.39, 15.19, std::numeric_limits<double>::quiet_NaN()};

struct Target {
  fs::path image, landmarks, syllables;
  int frame = 0;
};
struct Person {
  std::string name, subject;
  fs::path teeth, teeth_landmarks, other, other_landmarks;
  std::vector<Target> targets;
};
struct Protocol {
  fs::path file, mouth_db, tongue_db, wall;
  double upscale = 1;
  std::vector<Person> people;
};

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Protocol read_protocol(const fs::path& p) {
  const std::string name = p.string();
  std::ifstream f(p, std::ios::binary);
  if (!f) throw InputError(where(name, "", "cannot open the protocol"));
  std::stringstream ss;
  ss << f.rdbuf();
  nlohmann::json m;
  if (const std::string deep = json_nesting_problem(ss.str()); !deep.empty()) throw InputError(where(name, "", deep));
  try {
    m = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where(name, "", "invalid JSON: " + one_line(e.what())));
  }
  if (!m.is_object()) throw InputError(where(name, "", "expected a JSON object at the top level"));
  Problems problems(Problems::Mode::kThrowFirst);
  check_format_version(m, name, "innermouth-eval-protocol", {1}, problems);
  const fs::path base = p.parent_path();
  auto path_of = [&](const nlohmann::json& o, const std::string& key, const std::string& field, bool required) -> fs::path {
    auto it = o.find(key);
    if (it == o.end() || it->is_null()) {
      if (required) throw InputError(where(name, field, "missing; expected a file name"));
      return {};
    }
    if (!it->is_string() || it->get<std::string>().empty())
      throw InputError(where(name, field, "expected a file name as a string, got " + describe(*it)));
    const fs::path v = it->get<std::string>();
    return v.is_absolute() ? v : base / v;
  };
  Protocol pr;
  pr.file = p;
  pr.mouth_db = path_of(m, "mouth_db", "mouth_db", true);
  pr.tongue_db = path_of(m, "tongue_db", "tongue_db", true);
  pr.wall = path_of(m, "wall", "wall", true);
  if (m.contains("upscale")) {
    if (!m["upscale"].is_number() || !(m["upscale"].get<double>() >= 1) || !(m["upscale"].get<double>() <= 8))
      throw InputError(where(name, "upscale", "expected a number in [1, 8]"));
    pr.upscale = m["upscale"].get<double>();
  }
  if (!m.contains("people") || !m["people"].is_array() || m["people"].empty())
    throw InputError(where(name, "people", "expected a non-empty array of people"));
  for (size_t i = 0; i < m["people"].size(); ++i) {
    const nlohmann::json& o = m["people"][i];
    const std::string at = "people[" + std::to_string(i) + "]";
    if (!o.is_object()) throw InputError(where(name, at, "expected an object"));
    Person ps;
    if (!o.contains("name") || !o["name"].is_string() || o["name"].get<std::string>().empty())
      throw InputError(where(name, at + ".name", "expected the person's name as a string"));
    ps.name = o["name"].get<std::string>();
    ps.subject = o.contains("subject") && o["subject"].is_string() ? o["subject"].get<std::string>() : ps.name;
    ps.teeth = path_of(o, "teeth", at + ".teeth", true);
    ps.teeth_landmarks = path_of(o, "teeth_landmarks", at + ".teeth_landmarks", false);
    ps.other = path_of(o, "other_teeth", at + ".other_teeth", true);
    ps.other_landmarks = path_of(o, "other_teeth_landmarks", at + ".other_teeth_landmarks", false);
    if (!o.contains("targets") || !o["targets"].is_array() || o["targets"].empty())
      throw InputError(where(name, at + ".targets", "expected a non-empty array of target photos"));
    for (size_t k = 0; k < o["targets"].size(); ++k) {
      const nlohmann::json& t = o["targets"][k];
      const std::string tat = at + ".targets[" + std::to_string(k) + "]";
      if (!t.is_object()) throw InputError(where(name, tat, "expected an object"));
      Target tg;
      tg.image = path_of(t, "image", tat + ".image", true);
      tg.landmarks = path_of(t, "landmarks", tat + ".landmarks", false);
      tg.syllables = path_of(t, "syllables", tat + ".syllables", false);
      if (t.contains("frame")) {
        if (!t["frame"].is_number_integer() || t["frame"].get<int>() < 0)
          throw InputError(where(name, tat + ".frame", "expected a frame number >= 0"));
        tg.frame = t["frame"].get<int>();
      }
      std::error_code ec;
      const bool same_file = fs::equivalent(tg.image, ps.teeth, ec);
      if (same_file || (fs::exists(tg.image, ec) && hash_path(tg.image) == hash_path(ps.teeth)))
        throw InputError(where(name, tat + ".image",
                               "is the person's teeth photo (" + ps.teeth.string() +
                                   "); the teeth photo must not be one of the targets"));
      ps.targets.push_back(tg);
    }
    pr.people.push_back(std::move(ps));
  }
  return pr;
}

Rgba8Image resample(const Rgba8Image& img, double s) {
  if (s == 1) return img;
  cv::Mat src(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data())), dst;
  cv::resize(src, dst, cv::Size(int(std::lround(img.width * s)), int(std::lround(img.height * s))), 0, 0,
             cv::INTER_CUBIC);
  Rgba8Image out(dst.cols, dst.rows);
  std::copy(dst.data, dst.data + out.px.size(), out.px.begin());
  return out;
}

// A teeth photo (and its landmarks, when given) resampled like the targets.
std::unique_ptr<RestoreTeeth> scaled_teeth(const fs::path& photo, const fs::path& landmarks, double s) {
  TeethInput in = load_teeth(photo, landmarks);
  in.image = resample(in.image, s);
  for (auto& q : in.points) q = {float(q[0] * s), float(q[1] * s)};
  return load_restore_teeth(in);
}

Rgba8Image telea(const Rgba8Image& cut, const std::vector<uint8_t>& mask) {
  cv::Mat rgba(cut.height, cut.width, CV_8UC4, const_cast<uint8_t*>(cut.px.data())), rgb, res;
  cv::cvtColor(rgba, rgb, cv::COLOR_RGBA2RGB);
  cv::Mat m(cut.height, cut.width, CV_8UC1, const_cast<uint8_t*>(mask.data()));
  cv::inpaint(rgb, m, res, 3.0, cv::INPAINT_TELEA);
  Rgba8Image out = cut;
  for (int i = 0; i < cut.width * cut.height; ++i) std::copy_n(res.data + size_t(i) * 3, 3, &out.px[size_t(i) * 4]);
  return out;
}

// The tongue database's image of median mean luminance over its tongue pixels.
int still_tongue_image(const TongueDb& db) {
  std::vector<std::pair<double, int>> v;
  for (int i = 0; i < db.image_count(); ++i) v.emplace_back(db.image_mean_luma(i), i);
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2].second;
}

struct Stat {
  double mean = 0, sd = 0;
  int n = 0;
};
Stat stat(const std::vector<double>& x) {
  Stat s;
  s.n = int(x.size());
  if (x.empty()) return s;
  s.mean = std::accumulate(x.begin(), x.end(), 0.0) / double(x.size());
  double v = 0;
  for (double a : x) v += (a - s.mean) * (a - s.mean);
  s.sd = x.size() > 1 ? std::sqrt(v / double(x.size() - 1)) : 0.0;
  return s;
}

// The mouth region of a frame (the polygon's box, doubled, square), scaled to `side` px.
Rgba8Image mouth_view(const Rgba8Image& img, const std::vector<glm::vec2>& lm, int side) {
  glm::vec2 lo(1e9f), hi(-1e9f);
  for (int i = 48; i < 68; ++i) lo = glm::min(lo, lm[i]), hi = glm::max(hi, lm[i]);
  const glm::vec2 c = 0.5f * (lo + hi);
  const float half = 0.75f * std::max(hi.x - lo.x, hi.y - lo.y);  // 1.5 times the box's larger half side
  cv::Mat src(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data())), dst;
  const float s = float(side) / (2 * half);
  cv::Matx23f M(s, 0, side * 0.5f - s * c.x, 0, s, side * 0.5f - s * c.y);
  cv::warpAffine(src, dst, M, cv::Size(side, side), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  Rgba8Image out(side, side);
  std::copy(dst.data, dst.data + out.px.size(), out.px.begin());
  return out;
}

Rgba8Image to_rgba(const cv::Mat& bgr) {
  cv::Mat rgba;
  cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
  Rgba8Image out(rgba.cols, rgba.rows);
  std::copy(rgba.data, rgba.data + out.px.size(), out.px.begin());
  return out;
}

struct Row {
  std::string label;
  Rgba8Image real, cut, restored;
  double psnr = 0;
};

// A contact sheet: a row per target, real | cut | restored, with a caption.
Rgba8Image sheet(const std::string& title, const std::vector<Row>& rows, int side) {
  const int cap = 26, head = 36, pad = 6;
  const int W = 3 * side + 4 * pad, H = head + int(rows.size()) * (side + cap + pad) + pad;
  cv::Mat m(H, W, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::putText(m, title, {pad, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = head + int(r) * (side + cap + pad);
    const Rgba8Image* im3[3] = {&rows[r].real, &rows[r].cut, &rows[r].restored};
    for (int k = 0; k < 3; ++k) {
      cv::Mat src(side, side, CV_8UC4, const_cast<uint8_t*>(im3[k]->px.data())), bgr;
      cv::cvtColor(src, bgr, cv::COLOR_RGBA2BGR);
      bgr.copyTo(m(cv::Rect(pad + k * (side + pad), y, side, side)));
    }
    char b[160];
    std::snprintf(b, sizeof b, "%s   real | cut | restored   %.2f dB", rows[r].label.c_str(), rows[r].psnr);
    cv::putText(m, b, {pad, y + side + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(220, 220, 220), 1,
                cv::LINE_AA);
  }
  return to_rgba(m);
}

Rgba8Image table_image(const Stat* st, int targets) {
  const int W = 760, H = 60 + 30 * (kApproaches + 1) + 40;
  cv::Mat m(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  char b[200];
  std::snprintf(b, sizeof b, "Table 6 on this protocol: mean PSNR (dB) over %d targets", targets);
  cv::putText(m, b, {14, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const int c1 = 14, c2 = 360, c3 = 520, c4 = 650;
  int y = 70;
  cv::putText(m, "approach", {c1, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(m, "here (sd)", {c2, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(m, "paper", {c3, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(m, "n", {c4, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::line(m, {c1, y + 8}, {W - 14, y + 8}, cv::Scalar(0, 0, 0));
  for (int a = 0; a < kApproaches; ++a) {
    y += 30;
    cv::putText(m, kTitles[a], {c1, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    std::snprintf(b, sizeof b, "%.2f (%.2f)", st[a].mean, st[a].sd);
    cv::putText(m, b, {c2, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (std::isnan(kPaper[a]))
      std::snprintf(b, sizeof b, "-");
    else
      std::snprintf(b, sizeof b, "%.2f", kPaper[a]);
    cv::putText(m, b, {c3, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(m, std::to_string(st[a].n), {c4, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  cv::putText(m, "PSNR: eq. (4) over the inner-lip polygon, Rec. 601 luminance of 8-bit sRGB", {c1, H - 16},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  return to_rgba(m);
}

}  // namespace

double masked_luma_psnr(const Rgba8Image& a, const Rgba8Image& b, const std::vector<uint8_t>& mask) {
  if (a.width != b.width || a.height != b.height || mask.size() != size_t(a.width) * a.height)
    throw InputError("psnr: the images and the mask differ in size");
  double se = 0;
  int64_t n = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] <= 127) continue;
    const double d = luma601(&a.px[i * 4]) - luma601(&b.px[i * 4]);
    se += d * d;
    ++n;
  }
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  if (se == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(double(n) * 255.0 * 255.0 / se);
}

EvalSummary run_eval(const EvalJob& job, const Say& say) {
  if (job.protocol.empty()) throw UsageError("--protocol: required");
  if (job.out.empty()) throw UsageError("--out: required");
  std::error_code ec;
  if (fs::exists(job.out / "eval.json", ec) && !job.force)
    throw UsageError(where(job.out.string(), "", "holds an evaluation already (eval.json); give --force or another --out"));
  const Protocol pr = read_protocol(job.protocol);
  const std::string pname = job.protocol.string();

  // The mouth database must not know the people evaluated.
  const MouthDb manifest = load_mouth_db_manifest(pr.mouth_db);
  for (size_t i = 0; i < pr.people.size(); ++i)
    for (const MouthDbEntry& e : manifest.entries) {
      const std::string s = lower(e.subject);
      if (!s.empty() && (s == lower(pr.people[i].subject) || s == lower(pr.people[i].name)))
        throw InputError(where(pname, "people[" + std::to_string(i) + "].subject",
                               "the mouth database " + pr.mouth_db.string() + " holds an image of " +
                                   pr.people[i].name + " (" + e.file + ", subject \"" + e.subject +
                                   "\"); evaluate with a database that does not know the person"));
    }

  for (int a = 0; a < kApproaches; ++a) fs::create_directories(job.out / "restored" / kNames[a], ec);
  if (ec) throw InputError(where(job.out.string(), "", "cannot create the output directory: " + ec.message()));

  const TongueDb tongue_db = load_tongue_db_any(pr.tongue_db);
  const Rgba8Image wall = load_wall(pr.wall);
  const int still = still_tongue_image(tongue_db);
  vk::Context ctx(context_options(job.device));
  Restorer restorer(ctx, tongue_db, wall, pr.mouth_db, job.cpu, job.search, true);
  const teeth::ExtractOptions xo;

  json targets = json::array();
  std::vector<double> psnr[kApproaches];
  std::vector<Row> rows[kApproaches];
  json skipped = json::array();
  EvalSummary sum;
  constexpr int kSide = 180;
  for (size_t pi = 0; pi < pr.people.size(); ++pi) {
    const Person& ps = pr.people[pi];
    const auto own = scaled_teeth(ps.teeth, ps.teeth_landmarks, pr.upscale);
    const auto other = scaled_teeth(ps.other, ps.other_landmarks, pr.upscale);
    const size_t n = job.max_targets > 0 ? std::min<size_t>(ps.targets.size(), size_t(job.max_targets))
                                         : ps.targets.size();
    for (size_t ti = 0; ti < n; ++ti) {
      const Target& tg = ps.targets[ti];
      const std::string label = ps.name + "-" + std::to_string(ti);
      const Rgba8Image real = resample(read_image(tg.image), pr.upscale);
      std::optional<std::vector<glm::vec2>> lm;
      if (!tg.landmarks.empty()) {
        const Rgba8Image orig = read_image(tg.image);
        std::vector<glm::vec2> v;
        for (const auto& q : load_face_landmarks(tg.landmarks, tg.image, orig))
          v.emplace_back(float(q[0] * pr.upscale), float(q[1] * pr.upscale));
        lm = v;
      } else {
        lm = teeth::find_face_landmarks(real, tg.image, xo.predictor);
      }
      if (!lm) {
        skipped.push_back({{"target", label}, {"image", tg.image.string()}, {"reason", "no face found"}});
        ++sum.skipped;
        continue;
      }
      int mp = 0;
      const std::vector<uint8_t> mask = inner_lip_mask(*lm, real.width, real.height, &mp);
      RestoreOptions ro = job.restore;
      if (mp < ro.min_mouth_pixels) {
        skipped.push_back({{"target", label}, {"image", tg.image.string()},
                           {"reason", "mouth shut (" + std::to_string(mp) + " px inside the inner lips)"}});
        ++sum.skipped;
        continue;
      }
      // The cut: the inner mouth removed (grey), what every approach starts from.
      Rgba8Image cut = real;
      for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) cut.px[i * 4] = cut.px[i * 4 + 1] = cut.px[i * 4 + 2] = 128;
      TongueFrame tf;
      if (!tg.syllables.empty()) {
        tf = tongue_frame(plan_timing(tg.syllables, tg.frame + 1, tongue_db), tongue_db, tg.frame);
      }
      TongueFrame still_tf;
      still_tf.image = still;
      Rgba8Image res[kApproaches];
      RestoreOptions nodetail = ro;
      nodetail.detail = false;
      RestoredFrame full = restorer.restore(cut, *lm, *own, tf, ro);
      if (!full.restored) {
        skipped.push_back({{"target", label}, {"image", tg.image.string()}, {"reason", full.reason}});
        ++sum.skipped;
        continue;
      }
      res[0] = std::move(full.out);
      res[1] = restorer.restore(cut, *lm, *other, tf, ro).out;
      res[2] = restorer.restore(cut, *lm, *own, still_tf, ro).out;
      res[3] = restorer.restore(cut, *lm, *own, tf, nodetail).out;
      res[4] = telea(cut, mask);
      json e;
      e["target"] = label;
      e["image"] = tg.image.string();
      e["size"] = {real.width, real.height};
      e["mask_pixels"] = mp;
      e["landmarks"] = tg.landmarks.empty() ? "dlib" : tg.landmarks.string();
      e["tongue_image"] = tf.image;
      e["pose"] = full.stats["pose"];
      const Rgba8Image real_v = mouth_view(real, *lm, kSide), cut_v = mouth_view(cut, *lm, kSide);
      for (int a = 0; a < kApproaches; ++a) {
        const double p = masked_luma_psnr(real, res[a], mask);
        e["psnr"][kNames[a]] = p;
        psnr[a].push_back(p);
        write_image_atomic(job.out / "restored" / kNames[a] / (label + ".png"), res[a]);
        rows[a].push_back({label, real_v, cut_v, mouth_view(res[a], *lm, kSide), p});
      }
      targets.push_back(e);
      ++sum.targets;
      tell(say, format("eval: %s: full %.2f, other teeth %.2f, still tongue %.2f, no detail %.2f, Telea %.2f dB",
                       label.c_str(), e["psnr"]["full"].get<double>(), e["psnr"]["other_teeth"].get<double>(),
                       e["psnr"]["still_tongue"].get<double>(), e["psnr"]["no_detail"].get<double>(),
                       e["psnr"]["telea"].get<double>()));
    }
  }
  if (sum.targets == 0) throw InputError(where(pname, "people", "no target could be evaluated (see the reasons above)"));

  Stat st[kApproaches];
  json means;
  for (int a = 0; a < kApproaches; ++a) {
    st[a] = stat(psnr[a]);
    sum.mean_psnr[a] = st[a].mean;
    means[kNames[a]] = {{"mean_db", st[a].mean}, {"sd_db", st[a].sd}, {"n", st[a].n},
                        {"paper_db", std::isnan(kPaper[a]) ? json(nullptr) : json(kPaper[a])}};
  }
  // The paper's ordering (1) > (4) > (2) > (3) as its three steps, and (1)
  // against (2) and (3) (the paper's claims for the teeth and the tongue):
  // each gap per target, with its spread over targets.
  json gaps = json::array();
  const std::pair<int, int> order[] = {{0, 3}, {3, 1}, {1, 2}, {0, 1}, {0, 2}};
  for (auto [hi, lo] : order) {
    std::vector<double> d;
    for (size_t i = 0; i < psnr[hi].size(); ++i) d.push_back(psnr[hi][i] - psnr[lo][i]);
    const Stat s = stat(d);
    const int wins = int(std::count_if(d.begin(), d.end(), [](double x) { return x > 0; }));
    gaps.push_back({{"higher", kNames[hi]}, {"lower", kNames[lo]}, {"mean_db", s.mean}, {"sd_db", s.sd},
                    {"targets_in_paper_direction", wins}, {"targets", s.n},
                    {"paper_db", kPaper[hi] - kPaper[lo]}, {"paper_direction_holds", s.mean > 0}});
  }
  json j;
  j["format"] = "innermouth-eval";
  j["version"] = 1;
  j["protocol"] = pname;
  j["mouth_db"] = pr.mouth_db.string();
  j["tongue_db"] = pr.tongue_db.string();
  j["wall"] = pr.wall.string();
  j["upscale"] = pr.upscale;
  j["still_tongue_image"] = still;
  j["psnr_definition"] = "eq. (4) over the inner-lip polygon (landmarks 60-67): 10 log10(sum 255^2 / sum (y - s)^2), "
                         "y and s the Rec. 601 luminance 0.299 R + 0.587 G + 0.114 B of 8-bit sRGB, not rounded";
  j["backend"] = job.cpu ? "cpu" : "vulkan";
  j["options"] = detail_options_json(job.restore.chain);
  j["device"] = ctx.device_name();
  j["validation"] = {{"enabled", ctx.validation_enabled()}, {"errors", ctx.validation_errors()}};
  j["approaches"] = means;
  j["gaps"] = gaps;
  j["targets"] = targets;
  j["skipped"] = skipped;
  write_image_atomic(job.out / "table.png", table_image(st, sum.targets));
  for (int a = 0; a < kApproaches; ++a)
    write_image_atomic(job.out / (std::string("sheet-") + kNames[a] + ".png"), sheet(kTitles[a], rows[a], kSide));
  write_text_atomic(job.out / "eval.json", j.dump(1) + "\n");
  return sum;
}

}  // namespace im::pipeline
