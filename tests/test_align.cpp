// Syllable timings from a real recording (issue 4 item 4, --audio WAV --text):
// pocketsphinx forced alignment of the known text (phonetics/align.h) on a
// LibriVox recording shipped with pocketsphinx's test data.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.h"
#include "phonetics/align.h"
#include "phonetics/flite_timing.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using im::InputError;
using im::SyllableLine;

const fs::path kWav = "/usr/share/pocketsphinx/test/data/librivox/sense_and_sensibility_01_austen_64kb-0880.wav";
const std::string kText = "he was not an ill disposed young man";
const fs::path kModel = "/usr/share/pocketsphinx/model/en-us/en-us";

bool have_data() { return fs::exists(kWav) && fs::exists(kModel); }

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_bytes(const fs::path& p, const std::vector<char>& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(b.data(), static_cast<std::streamsize>(b.size()));
}

void put16(std::vector<char>& b, unsigned v) {
  b.push_back(static_cast<char>(v & 0xff));
  b.push_back(static_cast<char>((v >> 8) & 0xff));
}
void put32(std::vector<char>& b, std::uint32_t v) {
  put16(b, v & 0xffff);
  put16(b, v >> 16);
}
// A canonical 44-byte-header WAV; `data` is the raw sample bytes.
std::vector<char> make_wav(unsigned format, unsigned channels, std::uint32_t rate, unsigned bits,
                           const std::vector<char>& data) {
  std::vector<char> b = {'R', 'I', 'F', 'F'};
  put32(b, static_cast<std::uint32_t>(36 + data.size()));
  for (char c : std::string("WAVEfmt ")) b.push_back(c);
  put32(b, 16);
  put16(b, format);
  put16(b, channels);
  put32(b, rate);
  put32(b, rate * channels * bits / 8);
  put16(b, channels * bits / 8);
  put16(b, bits);
  for (char c : std::string("data")) b.push_back(c);
  put32(b, static_cast<std::uint32_t>(data.size()));
  b.insert(b.end(), data.begin(), data.end());
  return b;
}
std::vector<char> samples_bytes(const std::vector<std::int16_t>& s) {
  std::vector<char> b;
  b.reserve(s.size() * 2);
  for (std::int16_t v : s) put16(b, static_cast<std::uint16_t>(v));
  return b;
}

// The message of the InputError `f` throws ("" when it throws none).
template <class F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Align, ReadsTheLibriVoxWav) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " or " << kModel << " (tools/setup.sh installs pocketsphinx-testdata and pocketsphinx-en-us)";
  int rate = 0;
  const auto pcm = im::phon::read_wav_16k(kWav, &rate);
  EXPECT_EQ(rate, 16000);
  const double dur = static_cast<double>(pcm.size()) / 16000.0;
  EXPECT_GT(dur, 2.0);
  EXPECT_LT(dur, 4.0);
}

TEST(Align, WordsOfALibriVoxRecording) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  const double dur = static_cast<double>(im::phon::read_wav_16k(kWav).size()) / 16000.0;
  const auto words = im::phon::align_words(kWav, kText);
  const std::vector<std::string> expect = {"he", "was", "not", "an", "ill", "disposed", "young", "man"};
  ASSERT_EQ(words.size(), expect.size());
  for (size_t i = 0; i < words.size(); ++i) {
    EXPECT_EQ(words[i].word, expect[i]);
    EXPECT_LT(words[i].start_s, words[i].end_s) << words[i].word;
    if (i > 0) {
      EXPECT_GE(words[i].start_s, words[i - 1].end_s - 1e-9) << words[i].word;
    }
  }
  // Speech starts after a short lead-in and ends before the file does; the
  // three-syllable-long "disposed" takes longer than "he".
  EXPECT_GT(words.front().start_s, 0.05);
  EXPECT_LT(words.front().start_s, 0.6);
  EXPECT_LE(words.back().end_s, dur + 1e-9);
  EXPECT_GT(words[5].end_s - words[5].start_s, words[0].end_s - words[0].start_s);
}

TEST(Align, SyllablesOfALibriVoxRecording) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  const double fps = 30.0;
  const double dur = static_cast<double>(im::phon::read_wav_16k(kWav).size()) / 16000.0;
  const auto t0 = std::chrono::steady_clock::now();
  const auto syl = im::phon::syllables_from_audio(kWav, kText, fps);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ timing   ] syllables_from_audio on a %.2f s recording: %.1f ms\n", dur, ms);

  const auto ref = im::phon::syllables_from_text(kText, fps);
  ASSERT_EQ(syl.size(), ref.size());
  for (size_t i = 0; i < syl.size(); ++i) {
    EXPECT_EQ(syl[i].text, ref[i].text) << i;
    EXPECT_EQ(syl[i].line, static_cast<int>(i) + 1);
    if (i > 0) {
      EXPECT_GT(syl[i].frame, syl[i - 1].frame) << i;
    }
  }
  EXPECT_GT(syl.front().frame, 0);
  EXPECT_LT(syl.back().frame, static_cast<int>(std::ceil(dur * fps)));

  // Each word's syllables lie where pocketsphinx put the word: the first at
  // its start, the others inside it (syllable counts per word from flite).
  const auto words = im::phon::align_words(kWav, kText);
  size_t k = 0;
  for (const auto& w : words) {
    const size_t n = im::phon::syllables_from_text(w.word, fps).size();
    ASSERT_LE(k + n, syl.size()) << w.word;
    EXPECT_NEAR(syl[k].frame, w.start_s * fps, 1.01) << w.word;
    for (size_t j = k; j < k + n; ++j) {
      EXPECT_GE(syl[j].frame, std::floor(w.start_s * fps) - 1) << w.word << " " << syl[j].text;
      EXPECT_LE(syl[j].frame, std::ceil(w.end_s * fps) + 1) << w.word << " " << syl[j].text;
    }
    k += n;
  }
  EXPECT_EQ(k, syl.size());
  // "disposed" has two syllables; the second starts inside the word.
  EXPECT_EQ(syl[5].text, ref[5].text);
  EXPECT_GT(syl[6].frame, syl[5].frame);
}

TEST(Align, ResampledAndStereoGiveTheSameWords) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  im::test::TempDir dir("align");
  const auto pcm = im::phon::read_wav_16k(kWav);
  const auto ref = im::phon::align_words(kWav, kText);
  // 48 kHz stereo: each 16 kHz sample interpolated to three, the right
  // channel the left at half amplitude.
  std::vector<std::int16_t> st;
  for (size_t i = 0; i < pcm.size(); ++i) {
    const double a = pcm[i], b = i + 1 < pcm.size() ? pcm[i + 1] : pcm[i];
    for (int j = 0; j < 3; ++j) {
      const auto v = static_cast<std::int16_t>(std::lround(a + (b - a) * j / 3.0));
      st.push_back(v);
      st.push_back(static_cast<std::int16_t>(v / 2));
    }
  }
  const fs::path p48 = dir.path() / "48k.wav";
  write_bytes(p48, make_wav(1, 2, 48000, 16, samples_bytes(st)));
  int rate = 0;
  EXPECT_NEAR(static_cast<double>(im::phon::read_wav_16k(p48, &rate).size()), static_cast<double>(pcm.size()), 3.0);
  EXPECT_EQ(rate, 48000);
  const auto w48 = im::phon::align_words(p48, kText);
  ASSERT_EQ(w48.size(), ref.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    EXPECT_NEAR(w48[i].start_s, ref[i].start_s, 0.05) << ref[i].word;
    EXPECT_NEAR(w48[i].end_s, ref[i].end_s, 0.05) << ref[i].word;
  }
}

TEST(Align, WavErrorsNameTheFile) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  im::test::TempDir dir("align");
  const std::vector<char> silence(3200, 0);
  struct Case {
    std::string name;
    std::vector<char> bytes;
    std::string expect;
  };
  std::vector<char> real = read_bytes(kWav);
  std::vector<char> truncated(real.begin(), real.begin() + static_cast<long>(real.size() / 2));
  std::vector<char> extensible_float = make_wav(0xFFFE, 1, 16000, 16, silence);
  const std::vector<Case> cases = {
      {"rate.wav", make_wav(1, 1, 4000, 16, silence), "sample rate"},
      {"float.wav", make_wav(3, 1, 16000, 32, silence), "format: expected PCM (1), got 3"},
      {"8bit.wav", make_wav(1, 1, 16000, 8, silence), "bits per sample: expected 16, got 8"},
      {"surround.wav", make_wav(1, 6, 16000, 16, silence), "channels"},
      {"truncated.wav", truncated, "truncated"},
      {"header.wav", std::vector<char>(real.begin(), real.begin() + 30), "truncated"},
      {"tiny.wav", std::vector<char>(real.begin(), real.begin() + 8), "RIFF header"},
      {"notwav.txt", std::vector<char>(64, 'x'), "RIFF header"},
      {"empty-data.wav", make_wav(1, 1, 16000, 16, {}), "data"},
  };
  for (const Case& c : cases) {
    const fs::path p = dir.path() / c.name;
    write_bytes(p, c.bytes);
    const std::string msg = input_error([&] { im::phon::syllables_from_audio(p, kText, 30.0); });
    EXPECT_NE(msg.find(p.string()), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": " << msg;
  }
  const fs::path missing = dir.path() / "missing.wav";
  const std::string msg = input_error([&] { im::phon::syllables_from_audio(missing, kText, 30.0); });
  EXPECT_NE(msg.find(missing.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
}

TEST(Align, TextErrors) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  for (const std::string t : {"", "   \n\t"}) {
    const std::string msg = input_error([&] { im::phon::syllables_from_audio(kWav, t, 30.0); });
    EXPECT_NE(msg.find("--text"), std::string::npos) << msg;
    EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
  }
  EXPECT_NE(input_error([&] { im::phon::syllables_from_audio(kWav, kText, 0.0); }).find("--fps"),
            std::string::npos);
  // A text that is not what is said: the grammar cannot reach its end.
  const std::string msg = input_error(
      [&] { im::phon::syllables_from_audio(kWav, "the quick brown fox jumps over the lazy dog again and again", 30.0); });
  EXPECT_NE(msg.find(kWav.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("could not align the text to the recording"), std::string::npos) << msg;
  EXPECT_NE(msg.find("of 12 words found"), std::string::npos) << msg;
}

TEST(Align, WordMissingFromTheDictionaryGetsFlitesPhones) {
  ASSERT_TRUE(have_data()) << "missing " << kWav << " (tools/setup.sh installs pocketsphinx-testdata)";
  // "dispozed" is not in the CMU dictionary; flite's letter-to-sound rules
  // give it phones (those of "disposed"), so it is added and aligned where
  // "disposed" is said.
  const auto ref = im::phon::align_words(kWav, kText);
  const auto w = im::phon::align_words(kWav, "he was not an ill dispozed young man");
  ASSERT_EQ(w.size(), ref.size());
  EXPECT_EQ(w[5].word, "dispozed");
  EXPECT_NEAR(w[5].start_s, ref[5].start_s, 0.05);
  EXPECT_NEAR(w[5].end_s, ref[5].end_s, 0.05);
}

}  // namespace
