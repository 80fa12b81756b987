// MP4 out of frames (src/video/encoder.h, `innermouth encode`): H.264
// yuv420p with odd sides padded, the speech as AAC, deterministic bytes, the
// pixels back within the codec's loss, and clean refusals. ffprobe / ffmpeg
// (Debian's ffmpeg, installed by tools/setup.sh) read the files back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "core/error.h"
#include "core/image.h"
#include "test_support.h"
#include "video/encoder.h"

namespace fs = std::filesystem;
using im::Rgba8Image;

namespace {

// Smooth moving colour fields (what a codec keeps well), frame k of n.
Rgba8Image pattern(int w, int h, int k) {
  Rgba8Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(40 + (x * 150) / w + 4 * k);
      p[1] = uint8_t(30 + (y * 170) / h);
      p[2] = uint8_t(200 - (x + y) * 100 / (w + h) - 3 * k);
      p[3] = 255;
    }
  return img;
}

void write_frames(const fs::path& dir, int w, int h, int n) {
  fs::create_directories(dir);
  for (int k = 0; k < n; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d.png", k);
    im::write_image_atomic(dir / name, pattern(w, h, k));
  }
}


nlohmann::json probe(const fs::path& mp4) {
  std::string out;
  const int rc = im::test::run_shell("ffprobe -v error -count_frames -show_streams -show_format -of json \"" +
                                         mp4.string() + "\"",
                                     out);
  EXPECT_EQ(rc, 0) << out;
  return nlohmann::json::parse(out.substr(out.find('{')));
}

}  // namespace

TEST(Video, OddFramesWithSpeechBecomeH264AndAacInSync) {
  im::test::TempDir t("video");
  write_frames(t.path() / "f", 65, 37, 12);
  im::test::write_wav(t.path() / "s.wav", 16000, 0.5);
  im::video::EncodeOptions o;
  o.fps = 24;
  o.audio = t.path() / "s.wav";
  const auto s = im::video::encode_directory(t.path() / "f", t.path() / "a.mp4", o);
  EXPECT_EQ(s.frames, 12);
  EXPECT_EQ(s.width, 66);
  EXPECT_EQ(s.height, 38);
  EXPECT_TRUE(s.audio);
  const nlohmann::json j = probe(t.path() / "a.mp4");
  ASSERT_EQ(j["streams"].size(), 2u) << j.dump();
  const auto& v = j["streams"][0]["codec_type"] == "video" ? j["streams"][0] : j["streams"][1];
  const auto& a = j["streams"][0]["codec_type"] == "video" ? j["streams"][1] : j["streams"][0];
  EXPECT_EQ(v["codec_name"], "h264");
  EXPECT_EQ(v["pix_fmt"], "yuv420p");
  EXPECT_EQ(v["width"], 66);
  EXPECT_EQ(v["height"], 38);
  EXPECT_EQ(v["r_frame_rate"], "24/1");
  EXPECT_EQ(v["nb_read_frames"], "12");
  EXPECT_NEAR(std::stod(v["duration"].get<std::string>()), 0.5, 1e-6);
  EXPECT_EQ(a["codec_name"], "aac");
  EXPECT_EQ(a["sample_rate"], "16000");
  EXPECT_NEAR(std::stod(a["duration"].get<std::string>()), 0.5, 0.07);  // AAC frames of 1024 samples
  EXPECT_NEAR(std::stod(a["start_time"].get<std::string>()), std::stod(v["start_time"].get<std::string>()), 0.07);
  EXPECT_FALSE(fs::exists(t.path() / ("a.mp4.partial-" + std::to_string(::getpid()) + ".mp4")));
}

TEST(Video, PixelsComeBackWithinTheCodecsLossAndBytesRepeat) {
  im::test::TempDir t("video2");
  write_frames(t.path() / "f", 96, 64, 8);
  im::video::EncodeOptions o;
  im::video::encode_directory(t.path() / "f", t.path() / "a.mp4", o);
  im::video::encode_directory(t.path() / "f", t.path() / "b.mp4", o);
  EXPECT_EQ(im::test::slurp(t.path() / "a.mp4"), im::test::slurp(t.path() / "b.mp4")) << "not deterministic";
  std::string out;
  ASSERT_EQ(im::test::run_shell("ffmpeg -v error -y -i \"" + (t.path() / "a.mp4").string() +
                                    "\" -vf \"select=eq(n\\,5)\" -frames:v 1 \"" + (t.path() / "back.png").string() +
                                    "\"",
                                out),
            0)
      << out;
  const Rgba8Image back = im::read_image(t.path() / "back.png");
  const Rgba8Image ref = pattern(96, 64, 5);
  ASSERT_EQ(back.width, 96);
  ASSERT_EQ(back.height, 64);
  double sum = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 96; ++x)
      for (int c = 0; c < 3; ++c) sum += std::abs(int(back.at(x, y)[c]) - int(ref.at(x, y)[c]));
  EXPECT_LT(sum / (96 * 64 * 3), 3.0) << "mean absolute error per channel";
}

// x264's AVX-512 code read uninitialised heap: what malloc handed out decided
// the bytes. MALLOC_PERTURB_ fills fresh allocations with other junk each run.
TEST(Video, BytesDoNotDependOnTheHeapsOldContents) {
  im::test::TempDir t("video4");
  write_frames(t.path() / "f", 96, 64, 8);
  std::string first;
  for (const char* perturb : {"0", "1", "165"}) {
    const fs::path out = t.path() / (std::string("o") + perturb + ".mp4");
    std::string log;
    ASSERT_EQ(im::test::run_shell(std::string("MALLOC_PERTURB_=") + perturb + " " + INNERMOUTH_CLI +
                                      " encode -q --frames \"" + (t.path() / "f").string() + "\" --out \"" +
                                      out.string() + "\"",
                                  log),
              0)
        << log;
    const std::string bytes = im::test::slurp(out);
    if (first.empty()) first = bytes;
    EXPECT_EQ(bytes == first, true) << "MALLOC_PERTURB_=" << perturb << " gave other bytes";
  }
}

TEST(Video, EncodeCommandRefusesBadInputsAndLeavesNothing) {
  im::test::TempDir t("video3");
  write_frames(t.path() / "f", 32, 24, 3);
  const std::string out = (t.path() / "o.mp4").string();
  auto r = im::test::run_cli("encode --frames " + (t.path() / "f").string() + " --out " + out + " --fps 30", t.path());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out));
  fs::remove(out);
  // A frame of another size: exit 1 naming it, no file left.
  im::write_image_atomic(t.path() / "f" / "0003.png", pattern(30, 24, 0));
  r = im::test::run_cli("encode --frames " + (t.path() / "f").string() + " --out " + out, t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("0003.png: size: expected 32x24"), std::string::npos) << r.err;
  fs::remove(t.path() / "f" / "0003.png");
  // Audio that is no audio, an empty folder, a bad rate.
  im::write_text_atomic(t.path() / "x.wav", "not a wav");
  r = im::test::run_cli("encode --frames " + (t.path() / "f").string() + " --audio " + (t.path() / "x.wav").string() +
                            " --out " + out,
                        t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("x.wav"), std::string::npos) << r.err;
  fs::create_directories(t.path() / "empty");
  r = im::test::run_cli("encode --frames " + (t.path() / "empty").string() + " --out " + out, t.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no image files"), std::string::npos) << r.err;
  r = im::test::run_cli("encode --frames " + (t.path() / "f").string() + " --out " + out + " --fps 0", t.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(t.path()))
    EXPECT_EQ(e.path().filename().string().find("partial"), std::string::npos) << e.path();
}
