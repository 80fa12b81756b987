#include "video/encoder.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswresample/swresample.h>
#include <libswscale/swscale.h>
}

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/fault.h"
#include "core/error.h"
#include "video/ffmpeg_util.h"

namespace im::video {

namespace fs = std::filesystem;

namespace {

using namespace ff;  // video/ffmpeg_util.h

// The whole recording decoded and resampled to planar float at its own rate
// (speech: a few MB a minute).
struct Audio {
  int rate = 0;
  AVChannelLayout layout{};
  std::vector<std::vector<float>> planes;  // one per channel
  size_t samples() const { return planes.empty() ? 0 : planes[0].size(); }
};

Audio read_audio(const fs::path& path) {
  const std::string file = path.string();
  AVFormatContext* in = nullptr;
  int r = avformat_open_input(&in, file.c_str(), nullptr, nullptr);
  if (r < 0) throw InputError(where(file, "", "cannot open the audio (" + av_message(r) + ")"));
  struct Closer {
    AVFormatContext** p;
    ~Closer() { avformat_close_input(p); }
  } closer{&in};
  if ((r = avformat_find_stream_info(in, nullptr)) < 0)
    throw InputError(where(file, "", "cannot read the audio's streams (" + av_message(r) + ")"));
  const AVCodec* dec_codec = nullptr;
  const int si = av_find_best_stream(in, AVMEDIA_TYPE_AUDIO, -1, -1, &dec_codec, 0);
  if (si < 0 || !dec_codec) throw InputError(where(file, "", "no audio stream that this FFmpeg decodes"));
  CodecPtr dec(avcodec_alloc_context3(dec_codec));
  avcodec_parameters_to_context(dec.get(), in->streams[si]->codecpar);
  if ((r = avcodec_open2(dec.get(), dec_codec, nullptr)) < 0)
    throw InputError(where(file, "", "cannot decode the audio (" + av_message(r) + ")"));
  if (dec->sample_rate <= 0 || dec->ch_layout.nb_channels <= 0)
    throw InputError(where(file, "", "the audio has no sample rate or no channels"));

  Audio a;
  a.rate = dec->sample_rate;
  av_channel_layout_copy(&a.layout, &dec->ch_layout);
  if (a.layout.order == AV_CHANNEL_ORDER_UNSPEC) av_channel_layout_default(&a.layout, a.layout.nb_channels);
  a.planes.resize(size_t(a.layout.nb_channels));
  SwrContext* swr = nullptr;
  if ((r = swr_alloc_set_opts2(&swr, &a.layout, AV_SAMPLE_FMT_FLTP, a.rate, &a.layout, dec->sample_fmt, a.rate, 0,
                               nullptr)) < 0 ||
      (r = swr_init(swr)) < 0) {
    swr_free(&swr);
    throw InputError(where(file, "", "cannot convert the audio's samples (" + av_message(r) + ")"));
  }
  struct SwrCloser {
    SwrContext** s;
    ~SwrCloser() { swr_free(s); }
  } swr_closer{&swr};
  PacketPtr pkt(av_packet_alloc());
  FramePtr frame(av_frame_alloc());
  std::vector<float*> out(a.planes.size());
  auto drain = [&]() {
    while (avcodec_receive_frame(dec.get(), frame.get()) == 0) {
      const int n = frame->nb_samples;
      const size_t at = a.samples();
      for (size_t c = 0; c < a.planes.size(); ++c) {
        a.planes[c].resize(at + size_t(n));
        out[c] = a.planes[c].data() + at;
      }
      const int got = swr_convert(swr, reinterpret_cast<uint8_t**>(out.data()), n,
                                  const_cast<const uint8_t**>(frame->extended_data), n);
      if (got < 0) throw InputError(where(file, "", "cannot convert the audio's samples"));
      for (auto& p : a.planes) p.resize(at + size_t(got));
      av_frame_unref(frame.get());
    }
  };
  while (av_read_frame(in, pkt.get()) >= 0) {
    if (pkt->stream_index == si && avcodec_send_packet(dec.get(), pkt.get()) == 0) drain();
    av_packet_unref(pkt.get());
  }
  avcodec_send_packet(dec.get(), nullptr);
  drain();
  if (a.samples() == 0) throw InputError(where(file, "", "the audio stream holds no samples"));
  return a;
}

}  // namespace

struct Mp4Writer::Impl {
  fs::path out, partial;
  int width = 0, height = 0;     // the frames'
  int vw = 0, vh = 0;            // the video's (even)
  AVRational rate{30, 1};        // frames per second
  AVFormatContext* oc = nullptr;
  bool io_open = false, header_written = false, finished = false;
  CodecPtr vc, ac;
  AVStream* vs = nullptr;
  AVStream* as = nullptr;
  std::unique_ptr<SwsContext, SwsDeleter> sws;
  FramePtr vframe, aframe;
  PacketPtr pkt;
  std::vector<uint8_t> padded;   // vw x vh RGBA
  int frames = 0;
  Audio audio;
  size_t audio_next = 0;         // next sample to encode

  [[noreturn]] void fail(const std::string& what, int err) const {
    throw InputError(where(out.string(), "", what + " (" + av_message(err) + ")"));
  }

  // Writes every packet the encoder has ready.
  void drain(AVCodecContext* c, AVStream* st) {
    for (;;) {
      const int r = avcodec_receive_packet(c, pkt.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) fail("encoding failed", r);
      av_packet_rescale_ts(pkt.get(), c->time_base, st->time_base);
      pkt->stream_index = st->index;
      const int w = fault_now(Fault::kWrite) ? AVERROR(ENOSPC) : av_interleaved_write_frame(oc, pkt.get());
      if (w < 0) fail("cannot write the video", w);
    }
  }

  // Encodes audio up to sample `until` (clamped to the recording's end).
  void encode_audio(size_t until) {
    if (!ac) return;
    until = std::min(until, audio.samples());
    const size_t fs_ = size_t(ac->frame_size);
    while (audio_next < until) {
      const size_t n = std::min(fs_, audio.samples() - audio_next);
      if (n < fs_ && until < audio.samples()) return;  // a short frame only at the very end
      aframe->nb_samples = int(n);
      int r = av_frame_make_writable(aframe.get());
      if (r < 0) fail("cannot allocate audio", r);
      for (size_t c = 0; c < audio.planes.size(); ++c)
        std::memcpy(aframe->data[c], audio.planes[c].data() + audio_next, n * sizeof(float));
      aframe->pts = int64_t(audio_next);
      if ((r = avcodec_send_frame(ac.get(), aframe.get())) < 0) fail("audio encoding failed", r);
      drain(ac.get(), as);
      audio_next += n;
    }
  }

  ~Impl() {
    if (oc) {
      if (io_open) avio_closep(&oc->pb);
      avformat_free_context(oc);
    }
    if (!finished && !partial.empty()) {
      std::error_code ec;
      fs::remove(partial, ec);
    }
    av_channel_layout_uninit(&audio.layout);
  }
};

Mp4Writer::Mp4Writer(const fs::path& out, int width, int height, const EncodeOptions& opt)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  // FFmpeg's and x264's own chatter (settings, statistics) would fill the
  // terminal; their errors are turned into our one-line messages instead.
  av_log_set_level(AV_LOG_ERROR);
  if (!(opt.fps > 0 && opt.fps <= 240)) throw UsageError("--fps: expected a rate in (0, 240] frames per second");
  if (width < 2 || height < 2 || width > 8192 || height > 8192)
    throw UsageError("encode: frames of " + std::to_string(width) + "x" + std::to_string(height) +
                     " (expected 2..8192 a side)");
  m.out = out;
  m.width = width;
  m.height = height;
  m.vw = (width + 1) & ~1;
  m.vh = (height + 1) & ~1;
  m.rate = av_d2q(opt.fps, 100000);
  if (!opt.audio.empty()) m.audio = read_audio(opt.audio);
  m.partial = fs::path(out.string() + ".partial-" + std::to_string(::getpid()) + ".mp4");
  const std::string file = out.string();

  int r = avformat_alloc_output_context2(&m.oc, nullptr, "mp4", m.partial.c_str());
  if (r < 0 || !m.oc) m.fail("cannot set up an MP4 file", r);
  const AVCodec* h264 = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!h264) throw InputError(where(file, "", "this FFmpeg has no H.264 encoder (libavcodec without libx264)"));
  m.vs = avformat_new_stream(m.oc, nullptr);
  m.vc.reset(avcodec_alloc_context3(h264));
  AVCodecContext* vc = m.vc.get();
  vc->width = m.vw;
  vc->height = m.vh;
  vc->pix_fmt = AV_PIX_FMT_YUV420P;
  vc->time_base = av_inv_q(m.rate);
  vc->framerate = m.rate;
  vc->color_range = AVCOL_RANGE_MPEG;
  vc->colorspace = AVCOL_SPC_SMPTE170M;  // swscale's default RGB -> YUV matrix is BT.601
  vc->color_primaries = AVCOL_PRI_SMPTE170M;
  vc->color_trc = AVCOL_TRC_SMPTE170M;
  vc->thread_count = 1;  // x264's bytes depend on its thread count: one thread, the same bytes on any machine
  if (m.oc->oformat->flags & AVFMT_GLOBALHEADER) vc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(vc->priv_data, "preset", opt.preset.c_str(), 0);
  av_opt_set(vc->priv_data, "crf", std::to_string(opt.crf).c_str(), 0);
  // Debian's x264 (core 164) on an AVX-512 CPU reads uninitialised memory in
  // its macroblock-tree code: the bytes changed with the heap's old contents
  // (MALLOC_PERTURB_), and a CI run failed on it. cpu-independent keeps to the
  // algorithms every CPU shares: the same bytes run to run and machine to
  // machine (a farm's nodes differ), at no measured cost (120 frames of
  // 1280x720: 2.51 s against 2.68 s).
  av_opt_set(vc->priv_data, "x264-params", "cpu-independent=1", 0);
  if ((r = avcodec_open2(vc, h264, nullptr)) < 0) m.fail("cannot open the H.264 encoder", r);
  avcodec_parameters_from_context(m.vs->codecpar, vc);
  m.vs->time_base = vc->time_base;
  m.vs->avg_frame_rate = m.rate;

  if (!opt.audio.empty()) {
    const AVCodec* aac = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!aac) throw InputError(where(file, "", "this FFmpeg has no AAC encoder"));
    m.as = avformat_new_stream(m.oc, nullptr);
    m.ac.reset(avcodec_alloc_context3(aac));
    AVCodecContext* ac = m.ac.get();
    ac->sample_fmt = AV_SAMPLE_FMT_FLTP;
    ac->sample_rate = m.audio.rate;
    av_channel_layout_copy(&ac->ch_layout, &m.audio.layout);
    ac->bit_rate = 64000 * std::min(2, m.audio.layout.nb_channels);
    ac->time_base = {1, m.audio.rate};
    if (m.oc->oformat->flags & AVFMT_GLOBALHEADER) ac->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if ((r = avcodec_open2(ac, aac, nullptr)) < 0)
      throw InputError(where(opt.audio.string(), "", "cannot encode this audio as AAC (" + av_message(r) + ")"));
    avcodec_parameters_from_context(m.as->codecpar, ac);
    m.as->time_base = ac->time_base;
    m.aframe.reset(av_frame_alloc());
    m.aframe->format = AV_SAMPLE_FMT_FLTP;
    m.aframe->sample_rate = ac->sample_rate;
    av_channel_layout_copy(&m.aframe->ch_layout, &ac->ch_layout);
    m.aframe->nb_samples = ac->frame_size;
    if ((r = av_frame_get_buffer(m.aframe.get(), 0)) < 0) m.fail("cannot allocate audio", r);
  }

  if ((r = avio_open(&m.oc->pb, m.partial.c_str(), AVIO_FLAG_WRITE)) < 0) m.fail("cannot create the file", r);
  m.io_open = true;
  AVDictionary* mux = nullptr;
  av_dict_set(&mux, "movflags", "+faststart", 0);
  m.oc->flags |= AVFMT_FLAG_BITEXACT;  // no library version strings: the same bytes from the same frames
  r = avformat_write_header(m.oc, &mux);
  av_dict_free(&mux);
  if (r < 0) m.fail("cannot write the MP4 header", r);
  m.header_written = true;

  m.sws.reset(sws_getContext(m.vw, m.vh, AV_PIX_FMT_RGBA, m.vw, m.vh, AV_PIX_FMT_YUV420P,
                             SWS_BILINEAR | SWS_ACCURATE_RND | SWS_BITEXACT, nullptr, nullptr, nullptr));
  if (!m.sws) throw InputError(where(file, "", "cannot convert RGBA to yuv420p"));
  m.vframe.reset(av_frame_alloc());
  m.vframe->format = AV_PIX_FMT_YUV420P;
  m.vframe->width = m.vw;
  m.vframe->height = m.vh;
  if ((r = av_frame_get_buffer(m.vframe.get(), 0)) < 0) m.fail("cannot allocate a frame", r);
  m.pkt.reset(av_packet_alloc());
  m.padded.resize(size_t(m.vw) * m.vh * 4);
}

Mp4Writer::~Mp4Writer() = default;

void Mp4Writer::add(const Rgba8Image& f, const std::string& name) {
  Impl& m = *impl_;
  if (f.width != m.width || f.height != m.height)
    throw InputError(where(name, "size", "expected " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                                             " (the first frame's), got " + std::to_string(f.width) + "x" +
                                             std::to_string(f.height)));
  // Pad to even sides by repeating the last column and row.
  for (int y = 0; y < m.vh; ++y) {
    const uint8_t* src = f.at(0, std::min(y, m.height - 1));
    uint8_t* dst = m.padded.data() + size_t(y) * m.vw * 4;
    std::memcpy(dst, src, size_t(m.width) * 4);
    if (m.vw > m.width) std::memcpy(dst + size_t(m.width) * 4, src + size_t(m.width - 1) * 4, 4);
  }
  int r = av_frame_make_writable(m.vframe.get());
  if (r < 0) m.fail("cannot allocate a frame", r);
  const uint8_t* planes[1] = {m.padded.data()};
  const int strides[1] = {m.vw * 4};
  sws_scale(m.sws.get(), planes, strides, 0, m.vh, m.vframe->data, m.vframe->linesize);
  m.vframe->pts = m.frames;
  if ((r = avcodec_send_frame(m.vc.get(), m.vframe.get())) < 0) m.fail("video encoding failed", r);
  m.drain(m.vc.get(), m.vs);
  ++m.frames;
  // The audio up to the end of this frame, so the file stays interleaved.
  if (m.ac)
    m.encode_audio(size_t(av_rescale_q(m.frames, av_inv_q(m.rate), AVRational{1, m.audio.rate})));
}

void Mp4Writer::finish() {
  Impl& m = *impl_;
  if (m.frames == 0) throw InputError(where(m.out.string(), "", "no frames to encode"));
  int r = avcodec_send_frame(m.vc.get(), nullptr);
  if (r < 0) m.fail("video encoding failed", r);
  m.drain(m.vc.get(), m.vs);
  if (m.ac) {
    m.encode_audio(m.audio.samples());
    avcodec_send_frame(m.ac.get(), nullptr);
    m.drain(m.ac.get(), m.as);
  }
  if ((r = av_write_trailer(m.oc)) < 0) m.fail("cannot finish the MP4 file", r);
  avio_closep(&m.oc->pb);
  m.io_open = false;
  std::error_code ec;
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(m.partial, m.out, ec);
  if (ec) throw InputError(where(m.out.string(), "", "cannot move the finished file into place: " + ec.message()));
  m.finished = true;
}

int Mp4Writer::frames() const { return impl_->frames; }
int Mp4Writer::video_width() const { return impl_->vw; }
int Mp4Writer::video_height() const { return impl_->vh; }
bool Mp4Writer::has_audio() const { return bool(impl_->ac); }

EncodeSummary encode_directory(const fs::path& dir, const fs::path& out, const EncodeOptions& opt) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(where(dir.string(), "", "not a directory (--frames)"));
  const std::vector<fs::path> files = image_files_in(dir);
  if (files.empty()) throw InputError(where(dir.string(), "", "no image files (--frames)"));
  Rgba8Image first = read_image(files[0]);
  Mp4Writer w(out, first.width, first.height, opt);
  w.add(first, files[0].string());
  for (size_t i = 1; i < files.size(); ++i) w.add(read_image(files[i]), files[i].string());
  w.finish();
  return {w.frames(), w.video_width(), w.video_height(), w.has_audio()};
}

}  // namespace im::video
