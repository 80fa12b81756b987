// Frames out of a video (src/video/decoder.h): Mp4Writer's files read back
// at their rate and padded size, in order, within the codec's loss; the
// audio stream seen; a real AVI Debian ships (opencv-doc) decoded whole and
// matched against the ffmpeg command line; clean refusals of what is no
// video; and a video's speech carried into a new MP4 (EncodeOptions::audio).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "test_support.h"
#include "video/decoder.h"
#include "video/encoder.h"

namespace fs = std::filesystem;
using im::Rgba8Image;
using im::video::VideoReader;

namespace {

// Smooth colour fields with a soft green blob moving right 9 px a frame, so
// neighbouring frames differ clearly where the blob is (frame k of a video).
Rgba8Image pattern(int w, int h, int k) {
  Rgba8Image img(w, h);
  const double cx = 20 + 9.0 * k, cy = h * 0.5, s2 = 2 * 12.0 * 12.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double blob = std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / s2);
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(40 + (x * 150) / w + 4 * k);
      p[1] = uint8_t(30 + (y * 100) / h + std::lround(110 * blob));
      p[2] = uint8_t(200 - (x + y) * 100 / (w + h) - 3 * k);
      p[3] = 255;
    }
  return img;
}

// Mean absolute error per colour channel of `got` against `ref` over ref's
// size (got may be larger: the padding is not compared).
double mae(const Rgba8Image& got, const Rgba8Image& ref) {
  double sum = 0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      for (int c = 0; c < 3; ++c) sum += std::abs(int(got.at(x, y)[c]) - int(ref.at(x, y)[c]));
  return sum / (double(ref.width) * ref.height * 3);
}

// `n` pattern frames of w x h -> `out` (with `audio` as its speech when given).
void write_video(const fs::path& out, int w, int h, int n, double fps, const fs::path& audio = {}) {
  im::video::EncodeOptions o;
  o.fps = fps;
  o.audio = audio;
  im::video::Mp4Writer wr(out, w, h, o);
  for (int k = 0; k < n; ++k) wr.add(pattern(w, h, k));
  wr.finish();
}

// Every frame of a file (at most `limit`).
std::vector<Rgba8Image> decode_all(const fs::path& p, size_t limit = 100000) {
  VideoReader r(p);
  std::vector<Rgba8Image> frames;
  Rgba8Image f;
  while (frames.size() < limit && r.next(f)) frames.push_back(f);
  return frames;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace

TEST(VideoDecode, RoundTripGivesTheFramesInOrderAtTheirRateAndPaddedSize) {
  im::test::TempDir t("vdec");
  const int w = 161, h = 97, n = 12;
  const fs::path mp4 = t.path() / "a.mp4";
  write_video(mp4, w, h, n, 24000.0 / 1001);
  VideoReader r(mp4);
  const im::video::VideoInfo& info = r.info();
  EXPECT_EQ(info.width, 162);  // yuv420p: odd sides padded to even
  EXPECT_EQ(info.height, 98);
  EXPECT_NEAR(info.fps(), 24000.0 / 1001, 1e-3) << info.fps_num << "/" << info.fps_den;
  EXPECT_EQ(info.frames, n);
  EXPECT_NEAR(info.duration_s, n * 1001.0 / 24000, 1e-3);
  EXPECT_FALSE(info.has_audio);
  EXPECT_EQ(info.codec, "h264");

  std::vector<Rgba8Image> src;
  for (int k = 0; k < n; ++k) src.push_back(pattern(w, h, k));
  Rgba8Image f;
  double worst = 0;
  while (r.next(f)) {
    const int k = int(r.decoded()) - 1;
    ASSERT_LT(k, n) << "more frames than were written";
    ASSERT_EQ(f.width, 162);
    ASSERT_EQ(f.height, 98);
    const double e = mae(f, src[size_t(k)]);
    worst = std::max(worst, e);
    // Measured: 0.79 to 0.94 levels (x264 crf 18, BT.601 limited range both ways).
    EXPECT_LT(e, 2.0) << "frame " << k << ": mean absolute error per channel";
    // In order: frame k is nearer its own source than any other frame's
    // (measured: the nearest other is 3.6 to 3.7 levels off).
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      EXPECT_GT(mae(f, src[size_t(j)]), e + 1.0) << "decoded frame " << k << " looks like source " << j;
    }
    // The padding repeats the last column and row.
    EXPECT_LE(std::abs(int(f.at(161, 40)[0]) - int(f.at(160, 40)[0])), 6);
    EXPECT_LE(std::abs(int(f.at(80, 97)[1]) - int(f.at(80, 96)[1])), 6);
    for (int x = 0; x < f.width; x += 7) EXPECT_EQ(f.at(x, 50)[3], 255);
  }
  EXPECT_EQ(r.decoded(), n);
  EXPECT_FALSE(r.next(f)) << "next() after the end";
  std::printf("[ info ] 161x97 x264 crf 18 round trip: worst frame's MAE %.3f levels\n", worst);
}

TEST(VideoDecode, HasAudioOnlyWhenTheWriterWasGivenSpeech) {
  im::test::TempDir t("vdec2");
  im::test::write_wav(t.path() / "s.wav", 16000, 0.5);
  write_video(t.path() / "with.mp4", 64, 48, 12, 24, t.path() / "s.wav");
  write_video(t.path() / "without.mp4", 64, 48, 12, 24);
  VideoReader with(t.path() / "with.mp4"), without(t.path() / "without.mp4");
  EXPECT_TRUE(with.info().has_audio);
  EXPECT_FALSE(without.info().has_audio);
  // The audio stream is skipped, not mistaken for frames.
  Rgba8Image f;
  while (with.next(f)) {
  }
  EXPECT_EQ(with.decoded(), 12);
  EXPECT_EQ(with.info().fps_num, 24);
  EXPECT_EQ(with.info().fps_den, 1);
}

// Frame `n` of a video as ffmpeg's command line decodes it to RGBA with the
// swscale flags VideoReader uses (every frame once: -vsync passthrough).
Rgba8Image ffmpeg_frame(const fs::path& video, int n, int w, int h, const fs::path& scratch) {
  const fs::path raw = scratch / ("frame" + std::to_string(n) + ".rgba");
  std::string out;
  const int rc = im::test::run_shell("ffmpeg -v error -y -i \"" + video.string() + "\" -vf \"select=eq(n\\," +
                                         std::to_string(n) + ")\" -vsync passthrough -frames:v 1 -sws_flags " +
                                         "bicubic+accurate_rnd+full_chroma_int -f rawvideo -pix_fmt rgba \"" +
                                         raw.string() + "\"",
                                     out);
  EXPECT_EQ(rc, 0) << out;
  const std::string bytes = im::test::slurp(raw);
  Rgba8Image img(w, h);
  EXPECT_EQ(bytes.size(), img.px.size()) << "ffmpeg's frame " << n;
  std::copy_n(bytes.begin(), std::min(bytes.size(), img.px.size()), img.px.begin());
  return img;
}

// Debian's opencv-doc ships a short film clip: MPEG-4 Part 2 in AVI with an
// AC-3 soundtrack. `ffprobe -v error -count_frames -show_streams` on it says
// 720x528, r_frame_rate 2997/125 (23.976), nb_frames 270 and nb_read_frames
// 270 (all decoded), and a second stream, ac3 at 48 kHz.
TEST(VideoDecode, DecodesTheMegamindAviDebianShips) {
  const fs::path avi = "/usr/share/doc/opencv-doc/examples/data/Megamind.avi";
  if (!fs::exists(avi)) GTEST_SKIP() << avi << " missing (package opencv-doc)";
  im::test::TempDir t("vdec-mm");
  VideoReader r(avi);
  const im::video::VideoInfo& info = r.info();
  EXPECT_EQ(info.width, 720);
  EXPECT_EQ(info.height, 528);
  EXPECT_NEAR(info.fps(), 24000.0 / 1001, 1e-3) << info.fps_num << "/" << info.fps_den;
  EXPECT_EQ(info.frames, 270);
  EXPECT_NEAR(info.duration_s, 11.26, 0.01);
  EXPECT_TRUE(info.has_audio);
  EXPECT_EQ(info.codec, "mpeg4");
  // Frames 100 and 269 (the last, held by the decoder until it is drained)
  // as the ffmpeg command line gives them: measured identical.
  const Rgba8Image want100 = ffmpeg_frame(avi, 100, 720, 528, t.path());
  const Rgba8Image want269 = ffmpeg_frame(avi, 269, 720, 528, t.path());
  Rgba8Image f;
  double first_mean = -1, mean_sum = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (r.next(f)) {
    ASSERT_EQ(f.width, 720);
    ASSERT_EQ(f.height, 528);
    const int64_t k = r.decoded() - 1;
    if (k == 100 || k == 269) {
      EXPECT_LT(mae(f, k == 100 ? want100 : want269), 0.05) << "frame " << k << " against ffmpeg's";
    }
    double sum = 0;
    for (size_t i = 0; i < f.px.size(); i += 4) sum += f.px[i] + f.px[i + 1] + f.px[i + 2];
    const double mean = sum / (double(f.px.size()) / 4 * 3);
    if (first_mean < 0) first_mean = mean;
    mean_sum += mean;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.decoded(), 270);
  // The clip opens on black; overall a dark film (measured mean 36 levels).
  EXPECT_LT(first_mean, 1.0);
  EXPECT_GT(mean_sum / 270, 20.0);
  EXPECT_LT(mean_sum / 270, 60.0);
  std::printf("[ info ] Megamind.avi 720x528 mpeg4: %lld frames in %.2f s, %.0f frames/s\n",
              static_cast<long long>(r.decoded()), secs, double(r.decoded()) / secs);
}

TEST(VideoDecode, RefusesMissingNotAVideoAndTruncatedFiles) {
  im::test::TempDir t("vdec3");
  using im::test::expect_input_error;
  expect_input_error([&] { VideoReader r(t.path() / "nothere.mp4"); }, {"nothere.mp4"}, "a missing file");
  im::write_text_atomic(t.path() / "notes.mp4", "these are notes, not a video\n");
  expect_input_error([&] { VideoReader r(t.path() / "notes.mp4"); }, {"notes.mp4"}, "a text file named .mp4");
  im::test::write_wav(t.path() / "s.wav", 16000, 0.5);
  expect_input_error([&] { VideoReader r(t.path() / "s.wav"); }, {"s.wav", "no video stream"}, "a WAV");

  const fs::path good = t.path() / "good.mp4";
  write_video(good, 96, 64, 12, 24);
  const std::string bytes = im::test::slurp(good);
  ASSERT_GT(bytes.size(), 1000u);
  // Cut inside the header (the moov atom comes first: +faststart): refused.
  write_bytes(t.path() / "head.mp4", bytes.substr(0, 200));
  expect_input_error([&] { VideoReader r(t.path() / "head.mp4"); }, {"head.mp4", "cut short"}, "an MP4 cut in its header");
  // The first 30%: cut mid-stream. Refused when opened, refused mid-stream
  // naming the frame, or fewer frames: never a crash, never all 12.
  const fs::path cut = t.path() / "cut.mp4";
  write_bytes(cut, bytes.substr(0, bytes.size() * 3 / 10));
  int64_t got = -1;
  try {
    VideoReader r(cut);
    Rgba8Image f;
    while (r.next(f)) EXPECT_EQ(f.width, 96);
    got = r.decoded();
    EXPECT_FALSE(r.next(f));
  } catch (const im::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cut.mp4"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    std::printf("[ info ] the first 30%% of a 12-frame MP4: %s\n", msg.c_str());
  }
  if (got >= 0) {
    EXPECT_LT(got, 12);
    std::printf("[ info ] the first 30%% of a 12-frame MP4: %lld frames\n", static_cast<long long>(got));
  }
}

// The speech of an input video carried into a new one: Mp4Writer reads the
// audio stream of any file libavformat opens, a video included.
TEST(VideoDecode, WriterTakesTheSpeechFromAVideo) {
  im::test::TempDir t("vdec4");
  im::test::write_wav(t.path() / "s.wav", 16000, 0.5);
  write_video(t.path() / "in.mp4", 64, 48, 12, 24, t.path() / "s.wav");
  write_video(t.path() / "out.mp4", 80, 60, 12, 24, t.path() / "in.mp4");
  VideoReader r(t.path() / "out.mp4");
  EXPECT_TRUE(r.info().has_audio);
  EXPECT_EQ(r.info().width, 80);
  // Its frames are the new ones, not the input video's.
  const std::vector<Rgba8Image> frames = decode_all(t.path() / "out.mp4");
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_LT(mae(frames[3], pattern(80, 60, 3)), 2.0);
}

TEST(VideoDecode, VideoFilesAreKnownByTheirExtension) {
  using im::video::is_video_file;
  for (const char* p : {"a.mp4", "b.MOV", "c/d.mkv", "e.Avi", "f.webm", "g.M4V"}) EXPECT_TRUE(is_video_file(p)) << p;
  for (const char* p : {"a.png", "b.wav", "mp4", "c.mp4.txt", "d", ".mp4x"}) EXPECT_FALSE(is_video_file(p)) << p;
}
