#include "video/decoder.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/error.h"
#include "video/ffmpeg_util.h"

namespace im::video {

namespace fs = std::filesystem;

namespace {

using namespace ff;  // video/ffmpeg_util.h

// The deprecated full-range "J" formats as their plain twins (swscale warns
// on the J ones and their range is then set explicitly).
AVPixelFormat unjpeg(AVPixelFormat f, bool& full_range) {
  switch (f) {
    case AV_PIX_FMT_YUVJ420P: full_range = true; return AV_PIX_FMT_YUV420P;
    case AV_PIX_FMT_YUVJ422P: full_range = true; return AV_PIX_FMT_YUV422P;
    case AV_PIX_FMT_YUVJ444P: full_range = true; return AV_PIX_FMT_YUV444P;
    case AV_PIX_FMT_YUVJ440P: full_range = true; return AV_PIX_FMT_YUV440P;
    case AV_PIX_FMT_YUVJ411P: full_range = true; return AV_PIX_FMT_YUV411P;
    default: return f;
  }
}

}  // namespace

struct VideoReader::Impl {
  std::string file;
  AVFormatContext* in = nullptr;
  CodecPtr dec;
  int si = -1;                    // the video stream's index
  VideoInfo info;
  FramePtr frame;
  PacketPtr pkt;
  bool draining = false;          // the null packet was sent: only held frames remain
  bool done = false;              // the end was reached, or an error thrown
  int64_t decoded = 0;
  // The converter and what it was made for (rebuilt when a frame differs).
  std::unique_ptr<SwsContext, SwsDeleter> sws;
  int sws_w = 0, sws_h = 0, sws_fmt = -1, sws_space = -1;
  bool sws_full = false;

  [[noreturn]] void fail(const std::string& what, int err) const {
    throw InputError(where(file, "", what + " (" + av_message(err) + ")"));
  }
  // An error mid-stream: names the frame that was being decoded.
  [[noreturn]] void fail_frame(const std::string& what, int err) {
    done = true;
    throw InputError(where(file, "frame " + std::to_string(decoded), what + " (" + av_message(err) + ")"));
  }

  // The decoded frame -> `out` as RGBA8 of the video's size.
  void convert(Rgba8Image& out);

  ~Impl() { avformat_close_input(&in); }
};

VideoReader::VideoReader(const fs::path& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  // As in encoder.cpp: FFmpeg's errors become our one-line messages; its
  // chatter (and the warnings a damaged file gives) would fill the terminal.
  av_log_set_level(AV_LOG_ERROR);
  m.file = path.string();
  const std::string& file = m.file;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(where(file, "", "no such file (expected a video)"));
  if (fs::is_directory(path, ec)) throw InputError(where(file, "", "a directory, not a video"));
  int r = avformat_open_input(&m.in, file.c_str(), nullptr, nullptr);
  if (r < 0) m.fail("cannot open it as a video", r);
  if ((r = avformat_find_stream_info(m.in, nullptr)) < 0) m.fail("cannot read the video's streams", r);
  m.si = av_find_best_stream(m.in, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  // A cover picture (an audio file's artwork) is a "video" stream of one
  // still image, not a video. An MP4 cut inside its index (moov) opens as a
  // file of no streams or of streams of nothing known.
  if (m.si < 0 || (m.in->streams[m.si]->disposition & AV_DISPOSITION_ATTACHED_PIC))
    throw InputError(where(file, "", "no video stream (not a video, or one cut short in its header)"));
  AVStream* st = m.in->streams[m.si];
  const AVCodecParameters* par = st->codecpar;
  VideoInfo& info = m.info;
  info.codec = avcodec_get_name(par->codec_id);
  const AVCodec* codec = avcodec_find_decoder(par->codec_id);
  if (!codec) throw InputError(where(file, "", "this FFmpeg cannot decode its video codec '" + info.codec + "'"));
  m.dec.reset(avcodec_alloc_context3(codec));
  if (!m.dec) throw InputError(where(file, "", "cannot allocate a video decoder"));
  if ((r = avcodec_parameters_to_context(m.dec.get(), par)) < 0) m.fail("cannot set up the video decoder", r);
  m.dec->pkt_timebase = st->time_base;
  m.dec->thread_count = 0;                      // as many as the machine has (frames stay in order)
  m.dec->flags |= AV_CODEC_FLAG_BITEXACT;       // e.g. MPEG-4's IDCT: the same pixels on any CPU
  if ((r = avcodec_open2(m.dec.get(), codec, nullptr)) < 0)
    m.fail("cannot open its '" + info.codec + "' video decoder", r);

  info.width = m.dec->width;
  info.height = m.dec->height;
  if (info.width <= 0 || info.height <= 0) throw InputError(where(file, "", "the video stream has no frame size"));
  if (info.width > kMaxImageSide || info.height > kMaxImageSide ||
      int64_t(info.width) * info.height > kMaxImagePixels)
    throw InputError(where(file, "", "frames of " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                                         " (at most " + std::to_string(kMaxImageSide) + " a side and " +
                                         std::to_string(kMaxImagePixels >> 20) + " Mpixel)"));
  // libavformat's best guess from the stream's declared and average rates.
  const AVRational rate = av_guess_frame_rate(m.in, st, nullptr);
  if (rate.num > 0 && rate.den > 0) {
    info.fps_num = rate.num;
    info.fps_den = rate.den;
  }
  if (st->duration != AV_NOPTS_VALUE && st->duration > 0)
    info.duration_s = double(st->duration) * av_q2d(st->time_base);
  else if (m.in->duration != AV_NOPTS_VALUE && m.in->duration > 0)
    info.duration_s = double(m.in->duration) / AV_TIME_BASE;
  if (st->nb_frames > 0)
    info.frames = st->nb_frames;
  else if (info.duration_s > 0 && info.fps() > 0)
    info.frames = std::llround(info.duration_s * info.fps());
  info.has_audio = av_find_best_stream(m.in, AVMEDIA_TYPE_AUDIO, -1, -1, nullptr, 0) >= 0;
  // Only the video stream's packets are wanted: the demuxer skips the rest.
  for (unsigned i = 0; i < m.in->nb_streams; ++i)
    if (int(i) != m.si) m.in->streams[i]->discard = AVDISCARD_ALL;

  m.frame.reset(av_frame_alloc());
  m.pkt.reset(av_packet_alloc());
  if (!m.frame || !m.pkt) throw InputError(where(file, "", "cannot allocate a frame"));
}

VideoReader::~VideoReader() = default;

const VideoInfo& VideoReader::info() const { return impl_->info; }
int64_t VideoReader::decoded() const { return impl_->decoded; }

void VideoReader::Impl::convert(Rgba8Image& out) {
  AVFrame* f = frame.get();
  bool full = f->color_range == AVCOL_RANGE_JPEG;
  const AVPixelFormat fmt = unjpeg(AVPixelFormat(f->format), full);
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(fmt);
  if (!desc) fail_frame("the decoder gave frames of no known pixel format", AVERROR(EINVAL));
  // An unspecified matrix is BT.601 in sws_getCoefficients (SWS_CS_DEFAULT),
  // and AVColorSpace's values are the SWS_CS_ ones.
  const int space = f->colorspace;
  if (!sws || f->width != sws_w || f->height != sws_h || fmt != sws_fmt || space != sws_space || full != sws_full) {
    sws.reset(sws_getContext(f->width, f->height, fmt, info.width, info.height, AV_PIX_FMT_RGBA,
                             SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT | SWS_BITEXACT, nullptr, nullptr,
                             nullptr));
    if (!sws) fail_frame(std::string("cannot convert ") + desc->name + " to RGBA", AVERROR(EINVAL));
    if (!(desc->flags & AV_PIX_FMT_FLAG_RGB) && desc->nb_components >= 3)
      sws_setColorspaceDetails(sws.get(), sws_getCoefficients(space), full ? 1 : 0,
                               sws_getCoefficients(SWS_CS_DEFAULT), 1, 0, 1 << 16, 1 << 16);
    sws_w = f->width;
    sws_h = f->height;
    sws_fmt = fmt;
    sws_space = space;
    sws_full = full;
  }
  if (out.width != info.width || out.height != info.height || out.px.size() != size_t(info.width) * info.height * 4)
    out = Rgba8Image(info.width, info.height);
  uint8_t* planes[1] = {out.px.data()};
  const int strides[1] = {info.width * 4};
  sws_scale(sws.get(), f->data, f->linesize, 0, f->height, planes, strides);
  // A stream with alpha (yuva420p, ...) keeps it through swscale: opaque, as documented.
  if (desc->flags & AV_PIX_FMT_FLAG_ALPHA)
    for (size_t i = 3; i < out.px.size(); i += 4) out.px[i] = 255;
}

bool VideoReader::next(Rgba8Image& out) {
  Impl& m = *impl_;
  if (m.done) return false;
  for (;;) {
    int r = avcodec_receive_frame(m.dec.get(), m.frame.get());
    if (r == 0) {
      m.convert(out);
      av_frame_unref(m.frame.get());
      ++m.decoded;
      return true;
    }
    if (r == AVERROR_EOF) {
      m.done = true;
      return false;
    }
    if (r != AVERROR(EAGAIN)) m.fail_frame("cannot decode the video", r);
    if (m.draining) {  // a drained decoder wants no more input: the end
      m.done = true;
      return false;
    }
    // The decoder wants input: the next packet of the video stream.
    r = av_read_frame(m.in, m.pkt.get());
    if (r == AVERROR_EOF && !(m.in->pb && m.in->pb->error < 0)) {
      r = avcodec_send_packet(m.dec.get(), nullptr);  // drain the frames it holds
      if (r < 0) m.fail_frame("cannot decode the video", r);
      m.draining = true;
      continue;
    }
    if (r < 0) m.fail_frame("cannot read the video", r == AVERROR_EOF ? m.in->pb->error : r);
    if (m.pkt->stream_index == m.si) r = avcodec_send_packet(m.dec.get(), m.pkt.get());
    av_packet_unref(m.pkt.get());
    if (r < 0) m.fail_frame("corrupt video data", r);
  }
}

bool is_video_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".mp4" || ext == ".mov" || ext == ".mkv" || ext == ".avi" || ext == ".webm" || ext == ".m4v";
}

}  // namespace im::video
