#include "synth/dataset.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include "core/error.h"
#include "core/staged_dir.h"
#include "core/image.h"
#include "formats/animation.h"
#include "phonetics/syllables.h"
#include "mouthdb/mouth_db.h"
#include "phonetics/combinations.h"
#include "synth/head_gltf.h"
#include "synth/mouth_images.h"
#include "synth/rng.h"
#include "synth/sentence.h"
#include "synth/soft_render.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "synth/tongue_images.h"
#include "synth/wall.h"
#include "tonguedb/tongue_db.h"

namespace im::synth {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void write_bytes_atomic(const fs::path& p, const std::vector<uint8_t>& b) {
  write_text_atomic(p, std::string(b.begin(), b.end()));
}

// --- contact sheet ---------------------------------------------------------

cv::Mat to_mat(const Rgba8Image& im) {
  cv::Mat m(im.height, im.width, CV_8UC4, const_cast<uint8_t*>(im.px.data()));
  return m.clone();
}

// Draws `src` (RGBA) into `dst` at (x, y) scaled to height h (keeping the
// aspect), composited over dark grey where alpha < 255; returns its width.
int paste(cv::Mat& dst, const cv::Mat& src, int x, int y, int h) {
  const int w = std::max(1, int(std::lround(double(src.cols) * h / src.rows)));
  cv::Mat s;
  cv::resize(src, s, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  for (int r = 0; r < h && y + r < dst.rows; ++r)
    for (int c = 0; c < w && x + c < dst.cols; ++c) {
      const cv::Vec4b p = s.at<cv::Vec4b>(r, c);
      cv::Vec4b& d = dst.at<cv::Vec4b>(y + r, x + c);
      const int a = p[3];
      for (int k = 0; k < 3; ++k) d[k] = uint8_t((p[k] * a + d[k] * (255 - a) + 127) / 255);
      d[3] = 255;
    }
  return w;
}

void label(cv::Mat& dst, const std::string& text, int x, int y, double scale = 0.5) {
  cv::putText(dst, text, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(235, 235, 235, 255), 1,
              cv::LINE_AA);
}

// Hershey fonts are ASCII: spell θ as "th" in captions.
std::string ascii(const std::string& s) {
  std::string o;
  for (size_t i = 0; i < s.size(); ++i) {
    if (static_cast<unsigned char>(s[i]) == 0xCE && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0xB8) {
      o += "th";
      ++i;
    } else {
      o += s[i];
    }
  }
  return o;
}

Rgba8Image contact_sheet(const Animation& anim, const TeethPhoto& teeth, const Rgba8Image& wall,
                         const TongueDb& tongue, const MouthDb& mouth, uint64_t seed) {
  const int W = 1440;
  const int face = 260, row_gap = 34;
  const int tongue_h = 72, tongue_rows = 3;
  const int mouth_h = 100;
  std::map<std::string, std::map<std::string, std::vector<int>>> by;  // subject -> label -> images
  for (int i = 0; i < mouth.count(); ++i) by[mouth.entries[i].subject][mouth.entries[i].label].push_back(i);
  const int mouth_rows = int(std::min<size_t>(by.size(), 7));
  const int H = row_gap + face + row_gap + tongue_rows * (tongue_h + 6) + row_gap + mouth_rows * (mouth_h + 6) + 40;
  cv::Mat sheet(H, W, CV_8UC4, cv::Scalar(46, 46, 46, 255));

  int y = 22;
  label(sheet, "SYNTHETIC demo/test speaker (innermouth make-dataset --seed " + std::to_string(seed) +
                   ") - not real capture data", 10, y, 0.6);
  y = row_gap;
  // Animation frames: rest, the open /a/, the 33-degree turn, late.
  const auto syl = demo_sentence();
  const int frames[] = {0, syl[3].frame + 3, syl[5].frame + 2, anim.frames() - 1};
  int x = 10;
  for (int f : frames) {
    cv::Mat m = to_mat(render_frame(anim, std::min(f, anim.frames() - 1), face, face));
    x += paste(sheet, m, x, y, face) + 8;
    label(sheet, "animation.glb frame " + std::to_string(f), x - face - 8 + 4, y + face - 8, 0.45);
  }
  {
    cv::Mat m = to_mat(teeth.image);
    const int w = paste(sheet, m, x, y, face);
    label(sheet, "teeth.png", x + 4, y + face - 8, 0.45);
    x += w + 8;
  }
  {
    cv::Mat m = to_mat(wall);
    paste(sheet, m, x, y, face);
    label(sheet, "wall.png", x + 4, y + face - 8, 0.45);
  }
  y += face + row_gap;
  // Tongue sets: all frames of three combinations.
  label(sheet, "tongue-db: in | peak | out", 10, y - 10);
  const char* names[] = {"D-A(θe)-D", "C(pe)-A(te)-B(ta)", "D-A(re)-D"};
  for (int r = 0; r < tongue_rows; ++r) {
    const TongueDb::Set* s = tongue.find(names[r]);
    if (!s) continue;
    int tx = 10;
    label(sheet, ascii(s->name), tx, y + tongue_h / 2, 0.45);
    tx += 170;
    for (int i = 0; i < s->count() && tx + tongue_h * 2 < W; ++i) {
      Rgba8Image im(tongue.width, tongue.height);
      std::copy(tongue.image(s->first_image + i), tongue.image(s->first_image + i) + tongue.image_bytes(),
                im.px.begin());
      tx += paste(sheet, to_mat(im), tx, y, tongue_h) + 4;
      if (i + 1 == int(s->in.size()) || i + 1 == int(s->in.size() + s->peak.size())) tx += 10;
    }
    y += tongue_h + 6;
  }
  y += row_gap;
  // Mouth database: the middle frame of every label, one row per subject.
  label(sheet, "mouth-db (241x201): middle frame of each label, one row per subject", 10, y - 10);
  int r = 0;
  for (const auto& [subject, labels] : by) {
    if (r++ >= mouth_rows) break;
    int mx = 10;
    label(sheet, subject, mx, y + mouth_h / 2, 0.5);
    mx += 40;
    for (const std::string& l : mouth_labels()) {
      auto it = labels.find(l);
      if (it == labels.end() || it->second.empty()) continue;
      const int i = it->second[it->second.size() / 2];
      Rgba8Image im(mouth.width, mouth.height);
      std::copy(mouth.image(i), mouth.image(i) + mouth.image_bytes(), im.px.begin());
      const int w = paste(sheet, to_mat(im), mx, y, mouth_h);
      label(sheet, ascii(l), mx + 3, y + 14, 0.45);
      mx += w + 4;
    }
    y += mouth_h + 6;
  }
  Rgba8Image out(W, H);
  std::copy(sheet.data, sheet.data + out.px.size(), out.px.begin());
  return out;
}

}  // namespace

DatasetReport make_dataset(const DatasetOptions& o, const DatasetProgress& progress) {
  if (o.out.empty()) throw UsageError("--out: a directory is required");
  if (o.mouth_images < 1 || o.mouth_images > 100000)
    throw UsageError("--mouth-images: expected 1..100000, got " + std::to_string(o.mouth_images));
  if (o.subjects < 1 || o.subjects > 64) throw UsageError("--subjects: expected 1..64, got " + std::to_string(o.subjects));
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };

  DatasetReport rep;
  const auto t0 = Clock::now();
  StagedDir staged(o.out, o.force);  // refuses an existing --out unless force
  const fs::path stage = staged.path();

  const uint64_t seed = o.seed;
  const Speaker sp = make_speaker(seed);
  const auto sentence = demo_sentence();

  // Syllables (the paper's format).
  {
    std::vector<SyllableLine> v;
    for (const auto& s : sentence) v.push_back({s.text, s.frame, 0});
    v.push_back({"_", kSentenceEnd, 0});  // the speech ends (a pause) before the animation does
    write_syllables(stage / "syllables.txt", v,
                    "\"I take a yellow book and\" [ai teik a jelou buk end], " + std::to_string(kFps) +
                        " fps, " + std::to_string(kFrames) + " frames (synthetic speaker)");
  }

  // Animation.
  auto t = Clock::now();
  say("animation.glb");
  const HeadAsset head = make_head(seed_for(seed, 2), sp, sentence, kFrames, kFps);
  write_bytes_atomic(stage / "animation.glb", head.glb);
  write_text_atomic(stage / "landmarks.json", head.landmarks_json);
  rep.seconds_animation = since(t);
  rep.frames = kFrames;

  // Teeth photo.
  t = Clock::now();
  say("teeth.png");
  const TeethPhoto teeth = make_teeth_photo(seed_for(seed, 3), sp);
  write_image_atomic(stage / "teeth.png", teeth.image);
  write_text_atomic(stage / "teeth-landmarks.json", teeth_landmarks_json(teeth, "teeth.png"));
  rep.seconds_teeth = since(t);

  // Wall.
  t = Clock::now();
  const Rgba8Image wall = make_wall(seed_for(seed, 4), sp);
  write_image_atomic(stage / "wall.png", wall);
  rep.seconds_wall = since(t);

  // Tongue set database.
  t = Clock::now();
  say("tongue-db");
  const TongueDb tongue = make_tongue_db(seed_for(seed, 5), sp, o.threads);
  write_tongue_db(stage / "tongue-db", tongue);
  rep.tongue_sets = int(tongue.sets.size());
  rep.tongue_images = tongue.image_count();
  rep.seconds_tongue = since(t);

  // Mouth database.
  t = Clock::now();
  int last_pct = -1;
  const MouthDb mouth = make_mouth_db(seed_for(seed, 6), o.mouth_images, o.subjects, o.threads, [&](int done, int total) {
    const int pct = int(100LL * done / std::max(1, total));
    if (pct / 10 != last_pct / 10 || done == total) {
      last_pct = pct;
      say("mouth-db: rendered " + std::to_string(done) + "/" + std::to_string(total));
    }
  });
  say("mouth-db: writing " + std::to_string(mouth.count()) + " PNG files");
  write_mouth_db(stage / "mouth-db", mouth);
  rep.mouth_images = mouth.count();
  rep.seconds_mouth = since(t);

  // Contact sheet, from the files just written (the animation goes through
  // its loader, so a sheet that shows a face proves the file reads back).
  t = Clock::now();
  say("contact.png");
  const Animation anim = load_animation(stage / "animation.glb", stage / "landmarks.json");
  write_image_atomic(stage / "contact.png", contact_sheet(anim, teeth, wall, tongue, mouth, seed));
  rep.seconds_contact = since(t);

  write_text_atomic(stage / "README.txt",
                    "SYNTHETIC DATA. Generated by `innermouth make-dataset --seed " + std::to_string(seed) +
                        " --mouth-images " + std::to_string(o.mouth_images) + " --subjects " +
                        std::to_string(o.subjects) +
                        "`.\nA made-up speaker for demos and tests of innermouth; it is not a capture of a real "
                        "person and must never be presented as real data.\nFormats: docs/formats.md of the "
                        "innermouth sources. Open contact.png for a look at everything.\n");

  // Into place (an existing --out, with force, is moved aside first and
  // removed only once the new one is in).
  staged.commit();
  rep.seconds_total = since(t0);
  return rep;
}

}  // namespace im::synth
