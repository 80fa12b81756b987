#include "phonetics/align.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>

extern "C" {
#include <flite/flite.h>
#include <flite/cst_synth.h>
#include <flite/cst_utt_utils.h>
}
#include <pocketsphinx.h>
#include <sphinxbase/fsg_model.h>

#include "core/error.h"
#include "phonetics/flite_timing.h"
#include "phonetics/flite_voice.h"
#include "phonetics/textgrid.h"

namespace im::phon {
namespace {

// ---------------------------------------------------------------- WAV ------

std::uint32_t le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
         (std::uint32_t(p[3]) << 24);
}
std::uint16_t le16(const unsigned char* p) { return std::uint16_t(p[0] | (p[1] << 8)); }

constexpr int kModelRate = 16000;

// Linear resampling to 16 kHz; when downsampling, each output sample is the
// mean of the input over its own period (a box filter) before interpolation.
std::vector<std::int16_t> resample(const std::vector<float>& in, int rate) {
  if (rate == kModelRate) {
    std::vector<std::int16_t> out(in.size());
    for (size_t i = 0; i < in.size(); ++i) out[i] = static_cast<std::int16_t>(std::lround(in[i]));
    return out;
  }
  std::vector<float> src = in;
  const double ratio = static_cast<double>(rate) / kModelRate;  // input samples per output sample
  if (ratio > 1.0) {
    // Box filter of width `ratio` (centred) through a prefix sum.
    std::vector<double> pre(in.size() + 1, 0.0);
    for (size_t i = 0; i < in.size(); ++i) pre[i + 1] = pre[i] + in[i];
    const long half = static_cast<long>(std::floor(ratio / 2.0));
    const long n = static_cast<long>(in.size());
    for (long i = 0; i < n; ++i) {
      const long a = std::max(0L, i - half), b = std::min(n, i + half + 1);
      src[i] = static_cast<float>((pre[b] - pre[a]) / static_cast<double>(b - a));
    }
  }
  const size_t n_out = static_cast<size_t>(std::floor(static_cast<double>(in.size()) / ratio));
  std::vector<std::int16_t> out(n_out);
  for (size_t j = 0; j < n_out; ++j) {
    const double x = static_cast<double>(j) * ratio;
    const size_t i = static_cast<size_t>(x);
    const double f = x - static_cast<double>(i);
    const float a = src[std::min(i, src.size() - 1)], b = src[std::min(i + 1, src.size() - 1)];
    const double v = std::clamp(a + (b - a) * f, -32768.0, 32767.0);
    out[j] = static_cast<std::int16_t>(std::lround(v));
  }
  return out;
}

// ------------------------------------------------------------- flite -------





// -------------------------------------------------------- pocketsphinx ------

std::once_flag g_ps_once;
ps_decoder_t* g_ps = nullptr;
std::string g_ps_error;
std::mutex g_ps_mutex;

std::filesystem::path model_dir() {
  if (const char* e = std::getenv("INNERMOUTH_PS_MODEL_DIR"); e && *e) return e;
  return "/usr/share/pocketsphinx/model";
}

void init_ps() {
  const std::filesystem::path dir = model_dir();
  const std::string hmm = (dir / "en-us" / "en-us").string();
  const std::string dict = (dir / "en-us" / "cmudict-en-us.dict").string();
  if (!std::filesystem::is_directory(hmm) || !std::filesystem::is_regular_file(dict)) {
    g_ps_error = "pocketsphinx model not found (expected " + hmm + " and " + dict +
                 "; install pocketsphinx-en-us or set INNERMOUTH_PS_MODEL_DIR)";
    return;
  }
  // The config is owned by the decoder (ps_init retains it). -remove_silence
  // no: pocketsphinx's voice activity detector drops leading silence from the
  // frames it counts, and it did so only from the second utterance a decoder
  // saw, so word times came out 0.15 s early on every call after the first.
  // Aligning needs the recording's own clock, so every frame is kept.
  cmd_ln_t* config = cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", hmm.c_str(), "-dict", dict.c_str(), "-logfn",
                                 "/dev/null", "-samprate", "16000", "-remove_silence", "no", nullptr);
  if (!config) {
    g_ps_error = "pocketsphinx: bad configuration";
    return;
  }
  g_ps = ps_init(config);
  cmd_ln_free_r(config);
  if (!g_ps) g_ps_error = "pocketsphinx: cannot load the model " + hmm;
}

// "he(2)" -> "he".
std::string base_word(const char* w) {
  std::string s = w ? w : "";
  if (!s.empty() && s.back() == ')') {
    const auto p = s.rfind('(');
    if (p != std::string::npos && p > 0) s.resize(p);
  }
  return s;
}

std::vector<AlignedWord> align(const std::filesystem::path& wav, const std::vector<FliteWord>& words) {
  const std::string file = wav.string();
  std::vector<std::int16_t> pcm = read_wav_16k(wav);
  std::call_once(g_ps_once, init_ps);
  if (!g_ps) throw InputError(where(file, "", g_ps_error));
  std::lock_guard<std::mutex> lock(g_ps_mutex);

  for (const FliteWord& w : words) {
    char* pron = ps_lookup_word(g_ps, w.word.c_str());
    if (pron) {
      ckd_free(pron);
      continue;
    }
    if (ps_add_word(g_ps, w.word.c_str(), w.phones.c_str(), FALSE) < 0)
      throw InputError(where(file, "", "word \"" + w.word + "\" is not in the pocketsphinx dictionary and its "
                                       "flite phones \"" + w.phones + "\" could not be added"));
  }

  // Grammar: state i --word i--> state i+1; optional fillers are added by
  // the search (-fsgusefiller) and alternate pronunciations (-fsgusealtpron).
  const int m = static_cast<int>(words.size());
  cmd_ln_t* cfg = ps_get_config(g_ps);
  fsg_model_t* fsg = fsg_model_init("align", ps_get_logmath(g_ps), cmd_ln_float32_r(cfg, "-lw"), m + 1);
  fsg->start_state = 0;
  fsg->final_state = m;
  for (int i = 0; i < m; ++i) {
    const int wid = fsg_model_word_add(fsg, words[static_cast<size_t>(i)].word.c_str());
    fsg_model_trans_add(fsg, i, i + 1, 0, wid);
  }
  const int rs = ps_set_fsg(g_ps, "align", fsg);
  fsg_model_free(fsg);  // the search holds its own reference
  if (rs < 0 || ps_set_search(g_ps, "align") < 0)
    throw InputError(where(file, "", "pocketsphinx: cannot build the alignment grammar"));

  if (ps_start_utt(g_ps) < 0) throw InputError(where(file, "", "pocketsphinx: cannot start decoding"));
  const int rp = ps_process_raw(g_ps, pcm.data(), pcm.size(), FALSE, TRUE);
  const int re = ps_end_utt(g_ps);
  if (rp < 0 || re < 0) throw InputError(where(file, "", "pocketsphinx: decoding failed"));

  int frate = cmd_ln_int32_r(cfg, "-frate");
  if (frate <= 0) frate = 100;
  std::vector<AlignedWord> out;
  int32 score = 0;
  if (ps_get_hyp(g_ps, &score)) {
    for (ps_seg_t* seg = ps_seg_iter(g_ps); seg; seg = ps_seg_next(seg)) {
      if (out.size() == words.size()) {
        ps_seg_free(seg);
        break;
      }
      const std::string w = base_word(ps_seg_word(seg));
      if (w != words[out.size()].word) continue;  // <sil>, <s>, </s>, fillers
      int sf = 0, ef = 0;
      ps_seg_frames(seg, &sf, &ef);
      out.push_back({w, static_cast<double>(sf) / frate, static_cast<double>(ef + 1) / frate});
    }
  }
  if (out.size() != words.size())
    throw InputError(where(file, "", "could not align the text to the recording (" + std::to_string(out.size()) +
                                         " of " + std::to_string(words.size()) + " words found)"));
  return out;
}

}  // namespace

std::vector<std::int16_t> read_wav_16k(const std::filesystem::path& wav, int* rate_in) {
  const std::string file = wav.string();
  std::ifstream f(wav, std::ios::binary);
  if (!f) throw InputError(where(file, "", "cannot open the WAV file"));
  std::vector<unsigned char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (b.size() < 12) throw InputError(where(file, "RIFF header", "expected 12 bytes, the file has " +
                                                                     std::to_string(b.size())));
  if (std::memcmp(b.data(), "RIFF", 4) != 0 || std::memcmp(b.data() + 8, "WAVE", 4) != 0)
    throw InputError(where(file, "RIFF header", "expected \"RIFF....WAVE\" (a WAV file)"));
  bool have_fmt = false;
  int channels = 0, rate = 0, bits = 0;
  const unsigned char* data = nullptr;
  size_t data_size = 0;
  size_t pos = 12;
  while (pos + 8 <= b.size()) {
    const std::string id(reinterpret_cast<const char*>(b.data() + pos), 4);
    const std::uint32_t size = le32(b.data() + pos + 4);
    const size_t body = pos + 8;
    if (size > b.size() - body)
      throw InputError(where(file, "chunk \"" + id + "\"",
                             "expected " + std::to_string(size) + " bytes, the file ends after " +
                                 std::to_string(b.size() - body) + " (truncated WAV)"));
    if (id == "fmt ") {
      if (size < 16) throw InputError(where(file, "fmt", "expected at least 16 bytes, got " + std::to_string(size)));
      const unsigned char* p = b.data() + body;
      int tag = le16(p);
      if (tag == 0xFFFE && size >= 40) tag = le16(p + 24);  // WAVE_FORMAT_EXTENSIBLE: sub-format GUID
      if (tag != 1)
        throw InputError(where(file, "fmt: format", "expected PCM (1), got " + std::to_string(tag)));
      channels = le16(p + 2);
      rate = static_cast<int>(le32(p + 4));
      bits = le16(p + 14);
      have_fmt = true;
    } else if (id == "data") {
      data = b.data() + body;
      data_size = size;
      break;
    }
    pos = body + size + (size & 1u);
  }
  if (!have_fmt) throw InputError(where(file, "fmt", "expected a \"fmt \" chunk before the data"));
  if (bits != 16) throw InputError(where(file, "fmt: bits per sample", "expected 16, got " + std::to_string(bits)));
  if (channels != 1 && channels != 2)
    throw InputError(where(file, "fmt: channels", "expected 1 (mono) or 2, got " + std::to_string(channels)));
  if (rate < 8000 || rate > 192000)
    throw InputError(where(file, "fmt: sample rate",
                           "expected 8000 to 192000 Hz (16000 preferred), got " + std::to_string(rate)));
  if (!data) throw InputError(where(file, "data", "expected a \"data\" chunk (truncated WAV?)"));
  const size_t frame_bytes = static_cast<size_t>(2 * channels);
  const size_t n = data_size / frame_bytes;
  if (n == 0) throw InputError(where(file, "data", "expected samples, the data chunk is empty"));
  std::vector<float> mono(n);
  for (size_t i = 0; i < n; ++i) {
    const unsigned char* p = data + i * frame_bytes;
    float v = static_cast<float>(static_cast<std::int16_t>(le16(p)));
    if (channels == 2) v = 0.5f * (v + static_cast<float>(static_cast<std::int16_t>(le16(p + 2))));
    mono[i] = v;
  }
  if (rate_in) *rate_in = rate;
  std::vector<std::int16_t> out = resample(mono, rate);
  if (out.empty()) throw InputError(where(file, "data", "expected samples, the recording is too short"));
  return out;
}

std::vector<AlignedWord> align_words(const std::filesystem::path& wav, const std::string& text) {
  return align(wav, flite_words(text));
}

std::vector<SyllableLine> syllables_from_audio(const std::filesystem::path& wav, const std::string& text,
                                               double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError(where("--fps", "", "expected a positive number"));
  const std::vector<FliteWord> words = flite_words(text);
  const std::vector<AlignedWord> spans = align(wav, words);
  std::vector<SyllableLine> out;
  for (size_t k = 0; k < words.size(); ++k) {
    const FliteWord& w = words[k];
    const double span = w.end_s - w.begin_s;
    for (const FliteSyllable& s : w.syls) {
      const double r = span > 0.0 ? std::clamp((s.begin_s - w.begin_s) / span, 0.0, 1.0) : 0.0;
      const double t = spans[k].start_s + r * (spans[k].end_s - spans[k].start_s);
      const double f = std::round(t * fps);
      if (!(f >= 0.0) || f > static_cast<double>(INT_MAX / 2))
        throw InputError(where(wav.string(), "", "syllable \"" + s.text + "\" falls past the frame range"));
      SyllableLine line;
      line.text = s.text;
      line.frame = static_cast<int>(f);
      if (!out.empty() && line.frame <= out.back().frame) line.frame = out.back().frame + 1;
      line.line = static_cast<int>(out.size()) + 1;
      out.push_back(std::move(line));
    }
  }
  return out;
}

}  // namespace im::phon
