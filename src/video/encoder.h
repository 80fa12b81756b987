// MP4 video out of rendered frames (issue 11 point 3; `innermouth encode`):
// H.264 (libx264 through FFmpeg's libavcodec, yuv420p, BT.601 limited range)
// in an MP4 container (libavformat, moov atom first: "+faststart"), with the
// speech muxed in as AAC (FFmpeg's own encoder) when a recording is given,
// both streams on their own exact clocks so any player keeps them in sync.
//
// Conventions:
// - Frames are RGBA8 of one size; alpha is ignored. yuv420p needs even sides:
//   an odd width or height is padded by repeating the last column or row
//   (nothing is cropped), so a W x H frame gives a 2ceil(W/2) x 2ceil(H/2) video.
// - Frame k is shown at k / fps s; fps may be fractional (23.976 -> 24000/1001).
// - Deterministic: the same frames, audio and options give the same bytes
//   (x264 runs on one thread: with frame threads its bytes varied run to run).
// - The file is written to OUT.partial-PID and renamed into place by
//   finish(); destroyed unfinished (an error), the partial file is removed.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"

namespace im::video {

struct EncodeOptions {
  double fps = 30;                  // (0, 240]
  std::filesystem::path audio;      // optional: any audio file libavformat reads (WAV, ...)
  int crf = 18;                     // x264 constant rate factor: 18 is visually lossless
  std::string preset = "medium";    // x264 preset
};

class Mp4Writer {
 public:
  // Throws InputError naming `audio` when it cannot be read or has no audio
  // stream, UsageError for a bad fps or size, InputError naming `out` when it
  // cannot be written.
  Mp4Writer(const std::filesystem::path& out, int width, int height, const EncodeOptions& opt);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  // Appends the next frame (InputError when its size is not the writer's).
  void add(const Rgba8Image& frame, const std::string& name = "frame");
  // Flushes both encoders, writes the index and renames the file into place.
  void finish();

  int frames() const;
  int video_width() const;   // even
  int video_height() const;  // even
  bool has_audio() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct EncodeSummary {
  int frames = 0, width = 0, height = 0;  // the video's (even) size
  bool audio = false;
};

// Every image file of `dir` in name order (at least one, all one size) -> `out`.
EncodeSummary encode_directory(const std::filesystem::path& dir, const std::filesystem::path& out,
                               const EncodeOptions& opt);

}  // namespace im::video
