// Shared by the GPU tests: one Vulkan context with the Khronos validation
// layer required (a missing layer fails the test) and a fixture that fails
// any test during which the layer reported an error.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/error.h"
#include "formats/animation.h"
#include "mouthdb/mouth_db.h"
#include "synth/head_gltf.h"
#include "synth/rng.h"
// INNERMOUTH_HOST_TESTS: the tests of the host layers alone
// (innermouth-host-tests, built in the sanitizer tree), without Vulkan, the
// detail layer or the CLI.
#ifndef INNERMOUTH_HOST_TESTS
#include "detail/grid.h"
#include "vk/context.h"
#endif

namespace im::test {

// A fresh directory under the system temp dir, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "t") {
    static std::atomic<int> counter{0};
    auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = std::filesystem::temp_directory_path() /
            ("im-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(stamp) + "-" +
             std::to_string(counter++));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A whole file as bytes ("" when it cannot be read).
// A 16-bit PCM mono WAV: `seconds` of a 440 Hz tone at `rate` (speech
// stand-in for the video tests).
inline void write_wav(const std::filesystem::path& p, int rate, double seconds) {
  const uint32_t n = uint32_t(rate * seconds), bytes = n * 2;
  std::ofstream f(p, std::ios::binary);
  auto u32 = [&](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
  auto u16 = [&](uint16_t v) { f.write(reinterpret_cast<const char*>(&v), 2); };
  f.write("RIFF", 4);
  u32(36 + bytes);
  f.write("WAVEfmt ", 8);
  u32(16);
  u16(1);
  u16(1);
  u32(uint32_t(rate));
  u32(uint32_t(rate) * 2);
  u16(2);
  u16(16);
  f.write("data", 4);
  u32(bytes);
  for (uint32_t i = 0; i < n; ++i) u16(uint16_t(int16_t(8000 * std::sin(2 * std::numbers::pi * 440 * i / rate))));
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The synthetic head (synth::make_head's asset) written as DIR/animation.glb
// and DIR/landmarks.json, and loaded back.
inline im::Animation write_and_load_head(const std::filesystem::path& dir, const im::synth::HeadAsset& a) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream o(dir / "animation.glb", std::ios::binary);
    o.write(reinterpret_cast<const char*>(a.glb.data()), std::streamsize(a.glb.size()));
    std::ofstream l(dir / "landmarks.json", std::ios::binary);
    l << a.landmarks_json;
  }
  return im::load_animation(dir / "animation.glb", dir / "landmarks.json");
}

// Runs `f` and expects an im::InputError whose message is one line holding
// every one of `parts` (a file name, a field, ...). `what` names the call in
// the failure message.
inline void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& parts,
                               const std::string& what = "the call") {
  try {
    f();
    ADD_FAILURE() << what << " did not throw";
  } catch (const im::InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": wrong exception type: " << e.what();
  }
}

// A shell command's exit status (-1 when it could not run or was killed)
// and its stdout and stderr together.
inline int run_shell(const std::string& cmd, std::string& output) {
  output.clear();
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) output.append(buf, n);
  const int st = ::pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// The Khronos glTF validator (tools/gltf_validate.mjs with the npm package
// tools/setup.sh pins into build/npm, or INNERMOUTH_NODE_MODULES) on a file:
// success when it exits 0 and its report contains `expect` (" 0 errors" or
// " 0 errors, 0 warnings"). A missing node or validator is a failure, not a
// skip. `report` gets the validator's output.
inline ::testing::AssertionResult khronos_validate(const std::filesystem::path& file, std::string& report,
                                                   const std::string& expect = " 0 errors") {
  const std::filesystem::path src(INNERMOUTH_SOURCE_DIR);
  const char* env = std::getenv("INNERMOUTH_NODE_MODULES");
  const std::filesystem::path modules = env && *env ? std::filesystem::path(env) : src / "build" / "npm" / "node_modules";
  if (!std::filesystem::exists(modules / "gltf-validator" / "package.json"))
    return ::testing::AssertionFailure() << "the Khronos glTF validator is missing at " << modules
                                         << " (run tools/setup.sh)";
  if (run_shell("node --version", report) != 0)
    return ::testing::AssertionFailure() << "node is required for the validator test: " << report;
  const int rc = run_shell("node \"" + (src / "tools" / "gltf_validate.mjs").string() + "\" \"" + file.string() + "\"", report);
  if (rc != 0) return ::testing::AssertionFailure() << "validator exit " << rc << ": " << report;
  if (report.find(expect) == std::string::npos)
    return ::testing::AssertionFailure() << "the report lacks \"" << expect << "\": " << report;
  return ::testing::AssertionSuccess() << report;
}

// The real innermouth binary, run through the shell with the validation
// layer required (a validation error exits 3); stdout and stderr are
// captured in files under `scratch`.
struct CliResult {
  int code;
  std::string err, out;
};
inline CliResult run_cli(const std::string& args, const std::filesystem::path& scratch) {
  const auto e = scratch / "stderr.txt", o = scratch / "stdout.txt";
  const std::string cmd = std::string("INNERMOUTH_VALIDATION=1 VK_LAYER_DUPLICATE_MESSAGE_LIMIT=0 ") + INNERMOUTH_CLI +
                          " " + args + " >" + o.string() + " 2>" + e.string() + " </dev/null";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(e), slurp(o)};
}

// Big-endian 32 bits, as PNG stores lengths, sizes and CRCs.
inline std::string png_be32(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[size_t(i)] = char((v >> (24 - 8 * i)) & 0xff);
  return s;
}

// A PNG chunk, its length and CRC right.
inline std::string png_chunk(const std::string& type, const std::string& data) {
  uint32_t c = 0xffffffffu;
  for (unsigned char ch : type + data) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return png_be32(uint32_t(data.size())) + type + data + png_be32(c ^ 0xffffffffu);
}

// `png` with the data of its first IDAT chunk replaced by edit(data), the
// chunk's length and CRC made right again: damage the structure walk cannot
// see, only the decoder.
template <class Edit>
std::string png_with_idat(const std::string& png, Edit edit) {
  size_t at = 8;
  while (at + 12 <= png.size()) {
    const auto* b = reinterpret_cast<const unsigned char*>(png.data() + at);
    const size_t len = size_t(b[0]) << 24 | size_t(b[1]) << 16 | size_t(b[2]) << 8 | b[3];
    if (png.compare(at + 4, 4, "IDAT") == 0)
      return png.substr(0, at) + png_chunk("IDAT", edit(png.substr(at + 8, len))) + png.substr(at + 12 + len);
    at += 12 + len;
  }
  return png;
}

// The bytes of a well-formed PNG whose header declares w x h RGB pixels (an
// "image bomb" when large): IHDR with a correct CRC, a tiny IDAT, IEND.
inline std::string png_declaring(uint32_t w, uint32_t h) {
  const std::string ihdr = png_be32(w) + png_be32(h) + std::string("\x08\x02\x00\x00\x00", 5);
  const std::string idat("\x78\x9c\x63\x00\x00\x00\x01\x00\x01", 9);
  return std::string("\x89PNG\r\n\x1a\n", 8) + png_chunk("IHDR", ihdr) + png_chunk("IDAT", idat) + png_chunk("IEND", "");
}

#ifndef INNERMOUTH_HOST_TESTS
// The process-wide context, created on first use with Validation::Required.
vk::Context& ctx();
// One synthetic dataset (make-dataset, 40 mouth images, 1 subject) for every
// test process of this build, made once beside the binary in test-data/
// (make-dataset renames it into place whole, so a process that loses the
// race to make it uses the winner's).
const std::filesystem::path& render_dataset();

class VkTest : public ::testing::Test {
 protected:
  void SetUp() override { errors_before_ = ctx().validation_errors(); }
  void TearDown() override {
    EXPECT_TRUE(ctx().validation_enabled());
    EXPECT_EQ(ctx().validation_errors(), errors_before_)
        << "Vulkan validation error(s) during this test; last: " << ctx().last_validation_error();
  }
  int errors_before_ = 0;
};

#endif  // INNERMOUTH_HOST_TESTS

// Deterministic noise bytes (synth/rng.h): fast enough for the 794 MB
// databases of the N = 4,096 tests.
inline std::vector<uint8_t> noise(size_t bytes, uint64_t seed) { return synth::noise_bytes(bytes, seed); }

#ifndef INNERMOUTH_HOST_TESTS
// A nearest-neighbour field entry as text, for failure messages.
inline std::string describe(const NnfEntry& e) {
  return "{" + std::to_string(e.col) + "," + std::to_string(e.row) + " -> img " + std::to_string(e.image) + " @" +
         std::to_string(e.src_col) + "," + std::to_string(e.src_row) + " cost " + std::to_string(e.cost) + "}";
}

// Two fields equal entry for entry (the first 5 differences reported).
inline void expect_same_nnf(const std::vector<NnfEntry>& want, const std::vector<NnfEntry>& got,
                            const std::string& what) {
  ASSERT_EQ(want.size(), got.size()) << what;
  int shown = 0;
  for (size_t k = 0; k < want.size(); ++k)
    if (!(want[k] == got[k]) && shown++ < 5)
      ADD_FAILURE() << what << ": query " << k << " want " << describe(want[k]) << " got " << describe(got[k]);
}

// N RGBA8 images of W x H, one after another (a database in memory).
struct Images {
  int width = 0, height = 0, count = 0;
  std::vector<uint8_t> rgba;
  Images(int w, int h, int n) : width(w), height(h), count(n), rgba(size_t(w) * h * 4 * n, 0) {}
  size_t bytes() const { return size_t(width) * height * 4; }
  uint8_t* image(int i) { return rgba.data() + size_t(i) * bytes(); }
  uint8_t* px(int i, int x, int y) { return image(i) + (size_t(y) * width + x) * 4; }
  MouthDbView view() const { return {width, height, count, rgba.data()}; }
};

// Deterministic RGBA8 noise (alpha random too: it must be ignored).
inline std::vector<uint8_t> random_rgba(size_t pixels, uint64_t seed) { return noise(pixels * 4, seed); }

// Every grid patch, row-major.
inline std::vector<PatchPos> all_patches(const Grid& g) {
  std::vector<PatchPos> q;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) q.push_back({c, r});
  return q;
}

// w*h bytes: `value` inside the ellipse ((x-cx)/rx)^2 + ((y-cy)/ry)^2 <= 1, else 0.
inline std::vector<uint8_t> ellipse_mask(int w, int h, double cx, double cy, double rx, double ry,
                                         uint8_t value = 255) {
  std::vector<uint8_t> m(size_t(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double a = (x - cx) / rx, b = (y - cy) / ry;
      if (a * a + b * b <= 1.0) m[size_t(y) * w + x] = value;
    }
  return m;
}

#endif  // INNERMOUTH_HOST_TESTS

}  // namespace im::test
