// `innermouth encode`: a folder of frames -> an H.264 MP4 with the speech as
// AAC (src/video/encoder.h does the work; farm runs encode their chunks'
// frames with it).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "video/encoder.h"

namespace im::cli {

Runner setup_encode(CLI::App& app) {
  struct Args {
    std::string frames, audio, out;
    double fps = 30;
    int crf = 18;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "encode", "Encode a folder of frames (image files in name order, one size) as an MP4: H.264 yuv420p (odd "
                "sides padded by one repeated column/row), the --audio recording muxed in as AAC");
  c->add_option("--frames", a->frames, "Folder of frames (PNG, JPEG or TIFF; e.g. render's frames/)")->required();
  c->add_option("--audio", a->audio, "Speech recording to mux in (WAV or anything FFmpeg reads)");
  c->add_option("--fps", a->fps, "Frame rate (the animation's: 30; fractional allowed, e.g. 23.976)")
      ->capture_default_str();
  c->add_option("--crf", a->crf, "x264 quality, 0 (lossless) .. 51; 18 looks lossless")->capture_default_str();
  c->add_option("--out", a->out, "MP4 file to write (temp, then rename)")->required();
  c->add_flag("-q,--quiet", a->quiet, "No summary on stderr");
  return [c, a]() -> int {
    if (!*c) return -1;
    if (a->crf < 0 || a->crf > 51) throw UsageError("--crf: expected 0..51");
    video::EncodeOptions o;
    o.fps = a->fps;
    o.audio = a->audio;
    o.crf = a->crf;
    const video::EncodeSummary s = video::encode_directory(a->frames, a->out, o);
    if (!a->quiet)
      std::fprintf(stderr, "innermouth encode: %d frames %dx%d at %g fps%s -> %s\n", s.frames, s.width, s.height,
                   a->fps, s.audio ? " with AAC audio" : "", a->out.c_str());
    return kExitOk;
  };
}

}  // namespace im::cli
