// `innermouth render` end to end (issue 11), through the real binary with the
// validation layer required: the outputs, the paste leaving the raster's
// pixels alone outside the mask's footprint, resume after a kill, refusing to
// mix renders, the same bytes whatever the threads and the range split, EXR,
// the video, and one-line errors. Small: a 40-image mouth database, 320x180.
#include <gtest/gtest.h>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "pipeline/render_files.h"
#include "test_support.h"

namespace fs = std::filesystem;
using im::test::run_cli;
using im::test::slurp;

namespace {

const fs::path& dataset() { return im::test::render_dataset(); }

// `render --dataset D` with `args`, into `out`.
im::test::CliResult render(const std::string& args, const fs::path& out, const fs::path& scratch) {
  return run_cli("render -q --dataset \"" + dataset().string() + "\" --size 320x180 --view 33,0 --out \"" +
                     out.string() + "\" " + args,
                 scratch);
}

std::string frame(const fs::path& out, int f, const char* ext = ".png") {
  return slurp(out / "frames" / (im::pipeline::frame_stem(f) + ext));
}

void expect_same_frames(const fs::path& a, const fs::path& b, int first, int last, const std::string& what) {
  for (int f = first; f <= last; ++f) {
    const std::string fa = frame(a, f), fb = frame(b, f);
    EXPECT_FALSE(fa.empty()) << what << ": frame " << f << " missing in " << a;
    EXPECT_TRUE(fa == fb) << what << ": frame " << f << " differs";
    EXPECT_TRUE(slurp(a / "mask" / (im::pipeline::frame_stem(f) + ".png")) ==
                slurp(b / "mask" / (im::pipeline::frame_stem(f) + ".png")))
        << what << ": mask " << f << " differs";
  }
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(slurp(p)); }

}  // namespace

TEST(Render, WritesFramesMasksSidecarsAndRenderJson) {
  im::test::TempDir t("render1");
  auto r = render("--frames 30-31", t.path() / "out", t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (int f : {30, 31}) {
    EXPECT_TRUE(fs::exists(t.path() / "out" / "frames" / (im::pipeline::frame_stem(f) + ".png")));
    EXPECT_TRUE(fs::exists(t.path() / "out" / "mask" / (im::pipeline::frame_stem(f) + ".png")));
    EXPECT_TRUE(fs::exists(t.path() / "out" / "meta" / (im::pipeline::frame_stem(f) + ".json")));
  }
  EXPECT_FALSE(fs::exists(t.path() / "out" / "frames" / "0029.png"));
  const nlohmann::json j = read_json(t.path() / "out" / "render.json");
  EXPECT_EQ(j["format"], "innermouth-render");
  EXPECT_EQ(j["validation"]["enabled"], true);
  EXPECT_EQ(j["validation"]["errors"], 0);
  for (const char* in : {"animation", "teeth", "syllables", "tongue_db", "wall", "mouth_db"}) {
    EXPECT_GT(j["inputs"][in]["bytes"].get<uint64_t>(), 0u) << in;
    EXPECT_EQ(j["inputs"][in]["xxh3"].get<std::string>().size(), 16u) << in;
  }
  EXPECT_EQ(j["options"]["size"], nlohmann::json({320, 180}));
  EXPECT_FALSE(j["device"]["name"].get<std::string>().empty());
  ASSERT_EQ(j["frames"].size(), 2u);
  for (const auto& e : j["frames"]) {
    const auto& s = e["stats"];
    EXPECT_GT(s["mask_pixels"].get<int>(), 0);
    EXPECT_GT(s["searched_patches"].get<int>(), 0);
    EXPECT_GE(s["poisson_cycles"].get<int>(), 3);
    EXPECT_GE(s["poisson_error_estimate"].get<double>(), 0.0);
    EXPECT_LT(s["poisson_error_estimate"].get<double>(), 0.5);
    for (const char* k : {"raster_gpu_ms", "search_gpu_ms", "blend_gpu_ms", "poisson_gpu_ms"})
      EXPECT_GT(s[k].get<double>(), 0.0) << k;
  }
}

// Outside the inner-mouth mask grown by the paste filter's footprint the
// frame is the raster's, byte for byte; inside it, Detailization changed it.
TEST(Render, OutsideTheMasksFootprintTheFrameIsTheRasters) {
  im::test::TempDir t("render2");
  ASSERT_EQ(render("--frames 31,45", t.path() / "full", t.path()).code, 0);
  auto r = render("--frames 31,45 --no-detail", t.path() / "raster", t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (int f : {31, 45}) {
    const std::string stem = im::pipeline::frame_stem(f);
    const im::Rgba8Image out = im::read_image(t.path() / "full" / "frames" / (stem + ".png"));
    const im::Rgba8Image ras = im::read_image(t.path() / "raster" / "frames" / (stem + ".png"));
    const std::vector<uint8_t> alpha = im::read_mask(t.path() / "full" / "mask" / (stem + ".png"), 320, 180);
    const std::vector<uint8_t> mask = im::read_mask(t.path() / "raster" / "mask" / (stem + ".png"), 320, 180);
    // The footprint: 1 database pixel is 1/scale frame pixels; at 320x180 the
    // mouth is magnified about 4x into the database frame, so 2 frame pixels
    // cover it with room.
    const int grow = 2;
    int changed = 0, inside = 0;
    for (int y = 0; y < 180; ++y)
      for (int x = 0; x < 320; ++x) {
        bool near = false;
        for (int dy = -grow; dy <= grow && !near; ++dy)
          for (int dx = -grow; dx <= grow && !near; ++dx) {
            const int xx = x + dx, yy = y + dy;
            near = xx >= 0 && yy >= 0 && xx < 320 && yy < 180 && mask[size_t(yy) * 320 + xx] > 127;
          }
        const size_t i = size_t(y) * 320 + x;
        const bool same = std::equal(out.at(x, y), out.at(x, y) + 4, ras.at(x, y));
        if (!near) {
          ASSERT_TRUE(same) << "frame " << f << " pixel " << x << "," << y << " outside the footprint changed";
          ASSERT_EQ(alpha[i], 0) << "frame " << f << " pixel " << x << "," << y;
        }
        if (alpha[i] == 0) {
          ASSERT_TRUE(same) << "frame " << f << " pixel " << x << "," << y << " has alpha 0";
        }
        if (mask[i] > 127) {
          inside++;
          changed += !same;
        }
      }
    EXPECT_GT(changed, inside / 2) << "frame " << f << ": Detailization changed too little of the mask";
  }
}

// Killed half way (a sidecar missing, a frame cut short, a frame gone, a
// temporary left behind), a second run renders only what is not complete
// and ends with the bytes of an uninterrupted run.
TEST(Render, ResumeSkipsCompleteFramesAndEndsWithTheSameBytes) {
  im::test::TempDir t("render3");
  const fs::path a = t.path() / "a", b = t.path() / "b";
  ASSERT_EQ(render("--frames 28-33", a, t.path()).code, 0);
  ASSERT_EQ(render("--frames 28-33", b, t.path()).code, 0);
  fs::remove(b / "meta" / "0029.json");
  fs::resize_file(b / "frames" / "0030.png", 100);
  fs::remove(b / "frames" / "0031.png");
  { std::ofstream(b / "frames" / "0032.png.tmp-99999.png") << "partial"; }
  auto r = run_cli("render --dataset \"" + dataset().string() + "\" --size 320x180 --view 33,0 --frames 28-33 --out \"" +
                       b.string() + "\"",
                   t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("3 frame(s) rendered, 3 complete already"), std::string::npos) << r.err;
  expect_same_frames(a, b, 28, 33, "resumed");
  EXPECT_EQ(read_json(b / "render.json")["frames"].size(), 6u);
  // Nothing left to do: everything skipped, nothing rewritten.
  const auto before = fs::last_write_time(b / "frames" / "0028.png");
  r = run_cli("render --dataset \"" + dataset().string() + "\" --size 320x180 --view 33,0 --frames 28-33 --out \"" +
                  b.string() + "\"",
              t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("0 frame(s) rendered, 6 complete already"), std::string::npos) << r.err;
  EXPECT_EQ(fs::last_write_time(b / "frames" / "0028.png"), before);
}

// Another option (or input) never mixes with the old frames: refused with
// the difference named, replaced with --force.
TEST(Render, AnotherRenderIsRefusedThenReplacedWithForce) {
  im::test::TempDir t("render4");
  const fs::path o = t.path() / "o";
  ASSERT_EQ(render("--frames 30-31", o, t.path()).code, 0);
  const std::string old30 = frame(o, 30);
  auto r = run_cli("render -q --dataset \"" + dataset().string() + "\" --size 320x180 --view 20,0 --frames 30 --out \"" +
                       o.string() + "\"",
                   t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("2 frame(s)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("options.view"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(frame(o, 30), old30);
  r = run_cli("render -q --force --dataset \"" + dataset().string() +
                  "\" --size 320x180 --view 20,0 --frames 30 --out \"" + o.string() + "\"",
              t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(frame(o, 30), old30);
  EXPECT_FALSE(fs::exists(o / "frames" / "0031.png")) << "the other render's frame 31 must go, not stay mixed in";
  EXPECT_EQ(read_json(o / "render.json")["frames"].size(), 1u);
}

// The same bytes with 1 or 2 writer threads, and rendered as one range or
// as three ranges run in another order into one folder.
TEST(Render, SameBytesWhateverTheThreadsAndTheSplit) {
  im::test::TempDir t("render5");
  ASSERT_EQ(render("--frames 24-35 --threads 1", t.path() / "one", t.path()).code, 0);
  ASSERT_EQ(render("--frames 24-35 --threads 2", t.path() / "two", t.path()).code, 0);
  for (const char* part : {"32-35", "24-27", "28-31"})
    ASSERT_EQ(render(std::string("--frames ") + part, t.path() / "split", t.path()).code, 0) << part;
  expect_same_frames(t.path() / "one", t.path() / "two", 24, 35, "1 vs 2 threads");
  expect_same_frames(t.path() / "one", t.path() / "split", 24, 35, "one run vs a 3-way split");
  EXPECT_EQ(read_json(t.path() / "split" / "render.json")["frames"].size(), 12u);
}

// The exact search's modes give the same frames (and the same run key, so
// one resumes another's folder); each frame's sidecar says which ran.
TEST(Render, SearchModesGiveTheSameFrames) {
  im::test::TempDir t("render-search");
  for (const char* m : {"exhaustive", "pruned", "auto"})
    ASSERT_EQ(render(std::string("--frames 26-33 --search ") + m, t.path() / m, t.path()).code, 0) << m;
  ASSERT_EQ(render("--frames 26-29 --exhaustive --cpu", t.path() / "cpu-ex", t.path()).code, 0);
  ASSERT_EQ(render("--frames 26-29 --search pruned --cpu", t.path() / "cpu-pr", t.path()).code, 0);
  expect_same_frames(t.path() / "exhaustive", t.path() / "pruned", 26, 33, "pruned vs exhaustive");
  expect_same_frames(t.path() / "exhaustive", t.path() / "auto", 26, 33, "auto vs exhaustive");
  expect_same_frames(t.path() / "cpu-ex", t.path() / "cpu-pr", 26, 29, "CPU pruned vs exhaustive");
  int pruned_frames = 0;
  for (int f = 26; f <= 33; ++f) {
    const auto st = read_json(t.path() / "pruned" / "meta" / (im::pipeline::frame_stem(f) + ".json"))["stats"];
    if (st.value("searched_patches", 0) == 0) continue;
    EXPECT_EQ(st["search"], "pruned") << f;
    EXPECT_GT(st["search_evaluated_fraction"].get<double>(), 0.0) << f;
    EXPECT_LE(st["search_evaluated_fraction"].get<double>(), 1.01) << f;
    EXPECT_EQ(read_json(t.path() / "exhaustive" / "meta" / (im::pipeline::frame_stem(f) + ".json"))["stats"]["search"],
              "exhaustive");
    ++pruned_frames;
  }
  EXPECT_GT(pruned_frames, 3);
  EXPECT_EQ(read_json(t.path() / "pruned" / "render.json")["options"]["search"], "pruned");
  EXPECT_EQ(read_json(t.path() / "pruned" / "render.json")["key"], read_json(t.path() / "auto" / "render.json")["key"]);
  const auto r = render("--frames 26 --exhaustive --search pruned", t.path() / "bad", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--exhaustive"), std::string::npos) << r.err;
}

// The flicker figures (pipeline/flicker.h): per frame after a frame of the
// same run, and the sequence's score in render.json; --no-detail's output is
// its raster, so its score is exactly 1.
TEST(Render, FlickerFiguresPerFrameAndForTheSequence) {
  im::test::TempDir t("render-flicker");
  ASSERT_EQ(render("--frames 24-35", t.path() / "full", t.path()).code, 0);
  ASSERT_EQ(render("--frames 24-35 --no-detail", t.path() / "raster", t.path()).code, 0);
  const auto full = read_json(t.path() / "full" / "render.json");
  const auto raster = read_json(t.path() / "raster" / "render.json");
  EXPECT_GT(full["flicker"]["pairs"].get<int>(), 5);
  EXPECT_LE(full["flicker"]["pairs"].get<int>(), 11);  // 12 frames: at most 11 pairs
  EXPECT_GT(full["flicker"]["score"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(raster["flicker"]["score"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(raster["flicker"]["raster_mean_abs_dY"].get<double>(),
                   full["flicker"]["raster_mean_abs_dY"].get<double>());
  const auto first = read_json(t.path() / "full" / "meta" / "0024.json")["stats"];
  EXPECT_FALSE(first.contains("flicker_output")) << "frame 24 has no frame before it in this run";
}

TEST(Render, ExrCarriesLinearColourMaskIdsAndDepth) {
  im::test::TempDir t("render6");
  ASSERT_EQ(render("--frames 31", t.path() / "png", t.path()).code, 0);
  auto r = render("--frames 31 --format exr", t.path() / "exr", t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path exr = t.path() / "exr" / "frames" / "0031.exr";
  auto in = OIIO::ImageInput::open(exr.string());
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& s = in->spec();
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 180);
  ASSERT_EQ(s.nchannels, 7);
  // EXR keeps channels in name order after R, G, B, A: look them up by name.
  const int ci[7] = {s.channelindex("R"), s.channelindex("G"), s.channelindex("B"), s.channelindex("A"),
                     s.channelindex("mask"), s.channelindex("id"), s.channelindex("Z")};
  for (int c = 0; c < 7; ++c) ASSERT_GE(ci[c], 0) << "channel " << c << " missing";
  EXPECT_EQ(s.channelformat(ci[0]), OIIO::TypeDesc::HALF);
  EXPECT_EQ(s.channelformat(ci[4]), OIIO::TypeDesc::HALF);
  EXPECT_EQ(s.channelformat(ci[5]), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(s.channelformat(ci[6]), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(s.z_channel, ci[6]);
  std::vector<float> px(size_t(320) * 180 * 7);
  ASSERT_TRUE(in->read_image(0, 0, 0, 7, OIIO::TypeDesc::FLOAT, px.data()));
  const std::vector<uint8_t> alpha = im::read_mask(t.path() / "exr" / "mask" / "0031.png", 320, 180);
  int teeth = 0, face = 0;
  for (size_t i = 0; i < alpha.size(); ++i) {
    EXPECT_NEAR(px[i * 7 + ci[4]], alpha[i] / 255.0f, 1e-3f);
    const float id = px[i * 7 + ci[5]];
    EXPECT_EQ(id, std::floor(id));
    teeth += id == 2.0f || id == 3.0f;
    face += id == 1.0f;
    EXPECT_GE(px[i * 7 + ci[6]], 0.0f);
    EXPECT_LE(px[i * 7 + ci[6]], 1.0f);
  }
  EXPECT_GT(teeth, 0);
  EXPECT_GT(face, 1000);
  // The colour decodes back to the PNG's bytes exactly.
  const im::Rgba8Image back = im::pipeline::read_exr_colour(exr);
  const im::Rgba8Image png = im::read_image(t.path() / "png" / "frames" / "0031.png");
  EXPECT_TRUE(back.px == png.px);
}

TEST(Render, SrgbCodesSurviveHalfFloatLinear) {
  for (int v = 0; v < 256; ++v) {
    const float lin = im::pipeline::srgb_to_linear(uint8_t(v));
    // Through half: what the EXR stores.
    const float h = float(Imath::half(lin));
    EXPECT_EQ(int(im::pipeline::linear_to_srgb8(h)), v) << "code " << v;
  }
}

TEST(Render, VideoHoldsEveryFrameAndMatchesEncode) {
  im::test::TempDir t("render7");
  auto r = render("--frames 20-27 --video \"" + (t.path() / "v.mp4").string() + "\"", t.path() / "o", t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  std::string out;
  ASSERT_EQ(im::test::run_shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                "stream=nb_read_frames,width,height,r_frame_rate -of csv=p=0 \"" +
                                    (t.path() / "v.mp4").string() + "\"",
                                out),
            0)
      << out;
  EXPECT_NE(out.find("320,180,30/1,8"), std::string::npos) << out;
  // The farm's way (frames, then encode) gives the same file.
  r = run_cli("encode -q --frames \"" + (t.path() / "o" / "frames").string() + "\" --out \"" +
                  (t.path() / "e.mp4").string() + "\"",
              t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(slurp(t.path() / "v.mp4") == slurp(t.path() / "e.mp4"));
  // Resumed: the complete frames are read back into the video.
  fs::remove(t.path() / "o" / "meta" / "0024.json");
  r = render("--frames 20-27 --video \"" + (t.path() / "w.mp4").string() + "\"", t.path() / "o", t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(slurp(t.path() / "v.mp4") == slurp(t.path() / "w.mp4"));
}

TEST(Render, BadInputsGetOneLineErrorsAndExitCodes) {
  im::test::TempDir t("render8");
  auto r = render("--frames 500", t.path() / "o", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--frames"), std::string::npos) << r.err;
  r = render("--format tiff", t.path() / "o", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  r = render("--video out.avi", t.path() / "o", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--video"), std::string::npos) << r.err;
  { std::ofstream(t.path() / "file") << "x"; }
  r = render("--frames 1", t.path() / "file", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  r = run_cli("render -q --dataset \"" + dataset().string() + "\" --mouth-db \"" + (t.path() / "nodb").string() +
                  "\" --frames 1 --size 320x180 --out \"" + (t.path() / "o2").string() + "\"",
              t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("nodb"), std::string::npos) << r.err;
  r = run_cli("render -q --animation \"" + (dataset() / "animation.glb").string() + "\" --teeth \"" +
                  (dataset() / "teeth.png").string() + "\" --tongue-db \"" + (dataset() / "tongue-db").string() +
                  "\" --wall \"" + (dataset() / "wall.png").string() + "\" --out \"" + (t.path() / "o3").string() + "\"",
              t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("timing"), std::string::npos) << r.err;
  for (const std::string& e : {r.err})
    EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1) << "one line: " << e;
}

// A validation error (injected at frame 24) stops the run with exit 3 and
// leaves every frame finished before it complete; the next run resumes.
TEST(Render, ValidationErrorStopsWithExit3AndKeepsFinishedFrames) {
  im::test::TempDir t("render9");
  const fs::path o = t.path() / "o";
  auto r = run_cli("render -q --dataset \"" + dataset().string() + "\" --size 320x180 --view 33,0 --frames 20-27 --out \"" +
                       o.string() + "\"",
                   t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path p = t.path() / "p";
  // The fault variable (render_job.cpp) set for this run only.
  std::string out;
  const int rc = im::test::run_shell("INNERMOUTH_VALIDATION=1 VK_LAYER_DUPLICATE_MESSAGE_LIMIT=0 INNERMOUTH_FAULT_VALIDATION_AT=24 " +
                                         std::string(INNERMOUTH_CLI) + " render -q --dataset \"" + dataset().string() +
                                         "\" --size 320x180 --view 33,0 --frames 20-27 --out \"" + p.string() + "\"",
                                     out);
  EXPECT_EQ(rc, 3) << out;
  EXPECT_NE(out.find("frame 24"), std::string::npos) << out;
  EXPECT_NE(out.find("validation"), std::string::npos) << out;
  for (int f = 20; f <= 23; ++f) {
    EXPECT_TRUE(fs::exists(p / "meta" / (im::pipeline::frame_stem(f) + ".json"))) << f;
    EXPECT_TRUE(frame(p, f) == frame(o, f)) << "frame " << f << " finished before the error";
  }
  for (int f = 24; f <= 27; ++f) EXPECT_FALSE(fs::exists(p / "meta" / (im::pipeline::frame_stem(f) + ".json"))) << f;
  r = run_cli("render --dataset \"" + dataset().string() + "\" --size 320x180 --view 33,0 --frames 20-27 --out \"" +
                  p.string() + "\"",
              t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("4 frame(s) rendered, 4 complete already"), std::string::npos) << r.err;
  expect_same_frames(o, p, 20, 27, "resumed after the validation error");
}

// The timing from text aligned to a recording (pocketsphinx), the inputs one
// by one, and the speech muxed into the video as AAC.
TEST(Render, TextAlignedToSpeechAndTheSpeechInTheVideo) {
  im::test::TempDir t("render10");
  const std::string wav =
      "/usr/share/pocketsphinx/test/data/librivox/sense_and_sensibility_01_austen_64kb-0880.wav";
  const fs::path& d = dataset();
  auto r = run_cli("render -q --animation \"" + (d / "animation.glb").string() + "\" --landmarks \"" +
                       (d / "landmarks.json").string() + "\" --teeth \"" + (d / "teeth.png").string() +
                       "\" --teeth-landmarks \"" + (d / "teeth-landmarks.json").string() + "\" --tongue-db \"" +
                       (d / "tongue-db").string() + "\" --mouth-db \"" + (d / "mouth-db").string() + "\" --wall \"" +
                       (d / "wall.png").string() + "\" --text \"he was not an ill disposed young man\" --audio " + wav +
                       " --size 320x180 --view 33,0 --frames 0-5 --out \"" + (t.path() / "o").string() +
                       "\" --video \"" + (t.path() / "v.mp4").string() + "\"",
                   t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string syl = slurp(t.path() / "o" / "syllables.txt");
  EXPECT_NE(syl.find(":"), std::string::npos) << syl;
  std::string out;
  ASSERT_EQ(im::test::run_shell("ffprobe -v error -show_entries stream=codec_name,codec_type -of csv=p=0 \"" +
                                    (t.path() / "v.mp4").string() + "\"",
                                out),
            0)
      << out;
  EXPECT_NE(out.find("h264,video"), std::string::npos) << out;
  EXPECT_NE(out.find("aac,audio"), std::string::npos) << out;
  EXPECT_EQ(read_json(t.path() / "o" / "render.json")["frames"].size(), 6u);
}
