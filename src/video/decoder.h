// Frames out of a video file (the other direction of encoder.h): any
// container and codec this FFmpeg's libavformat and libavcodec read (MP4,
// MOV, MKV, AVI, WebM; H.264, MPEG-4 Part 2, VP9, ...), one RGBA8 frame at a
// time, so a long video never has to fit in memory.
//
// Conventions:
// - Frames come out in presentation order (the decoder reorders B-frames),
//   every decoded frame once: nothing is dropped or repeated to a nominal
//   rate. A variable-frame-rate stream therefore gives its frames in order,
//   and frame k is *not* necessarily shown at k / fps s; info().fps is the
//   stream's (average) rate, for planning only.
// - Every frame is RGBA8 of the stream's full coded-and-cropped size,
//   info().width x info().height (a frame of another size mid-stream is
//   scaled to it), alpha 255. YUV -> RGB uses the matrix and range the stream
//   declares (BT.709, BT.2020, full range, ...) and BT.601 limited range where
//   it declares none, as encoder.h writes; chroma is upsampled bicubically
//   (swscale, accurate rounding, full chroma interpolation).
// - Deterministic: decoder and converter run their bit-exact paths, so one
//   file gives the same pixels on any machine (a farm's nodes differ).
// - At the end of the file the decoder is drained, so the frames it still
//   holds (B-frame reordering, frame threads) are not lost.
// - Errors are InputError naming the file on one line; a failure mid-stream
//   also names the frame it was decoding: "FILE: frame 37: ...". After one,
//   next() returns false.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "core/image.h"

namespace im::video {

struct VideoInfo {
  int width = 0, height = 0;
  int fps_num = 0, fps_den = 1;  // 0/1 when the file gives no rate
  double fps() const { return fps_num > 0 && fps_den > 0 ? double(fps_num) / fps_den : 0.0; }
  int64_t frames = -1;           // the container's count, or estimated from duration * fps; -1 unknown
  double duration_s = 0;         // the video stream's (or the file's) duration; 0 unknown
  bool has_audio = false;        // the file has an audio stream (what EncodeOptions::audio reads)
  std::string codec;             // libavcodec's short name: "h264", "mpeg4", ...
};

class VideoReader {
 public:
  // Opens the file and its best video stream. Throws InputError naming the
  // file when it is missing or unreadable, not a video, has no video stream
  // (a cover picture is none), frames of no size or over the image limits of
  // core/image.h, or a codec this FFmpeg cannot decode.
  explicit VideoReader(const std::filesystem::path& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  const VideoInfo& info() const;

  // Decodes the next frame into `out` (resized when it is not the video's
  // size, reused otherwise). False at the end of the video. Throws
  // InputError "FILE: frame K: ..." when the file cannot be read or a packet
  // cannot be decoded, K being the index of the frame it would have returned.
  bool next(Rgba8Image& out);

  int64_t decoded() const;  // frames returned so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A video by its extension: .mp4 .mov .mkv .avi .webm .m4v (any case).
bool is_video_file(const std::filesystem::path& p);

}  // namespace im::video
