#include "core/image.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <fstream>
#include <OpenImageIO/imageio.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include <png.h>

#include "core/error.h"
#include "core/fault.h"
#include "core/manifest_util.h"

// libpng's default handlers print "libpng error: ..." and "libpng warning:
// ..." on stderr, and OpenCV's PNG decoder installs none: a PNG whose chunks
// are whole and whose CRCs are right but whose compressed data is damaged
// (the walk below cannot see that without inflating it) gave two lines, and
// an accepted PNG with an odd iCCP profile a warning line. This definition
// in the program takes the place of libpng's for every caller that passes
// no handlers of its own (OpenImageIO passes its own and keeps them): the
// error is kept for our message and ends in libpng's longjmp as before, the
// warning is dropped. Found in the issue 15 review; the corpus has the cases.
namespace {
thread_local char png_message[160];
}  // namespace
extern "C" {
static void im_png_error(png_structp p, png_const_charp msg) {
  std::snprintf(png_message, sizeof png_message, "%s", msg ? msg : "");
  png_longjmp(p, 1);
}
static void im_png_warning(png_structp, png_const_charp) {}
png_structp png_create_read_struct(png_const_charp version, png_voidp error_ptr, png_error_ptr error_fn,
                                   png_error_ptr warn_fn) {
  return png_create_read_struct_2(version, error_ptr, error_fn ? error_fn : im_png_error,
                                  warn_fn ? warn_fn : im_png_warning, nullptr, nullptr, nullptr);
}
}

namespace im {
namespace fs = std::filesystem;

namespace {

// 8-bit RGBA from what OpenCV decoded (BGR order, 1/3/4 channels, 8 or 16 bit).
Rgba8Image mat_to_rgba8(cv::Mat m, const std::string& name) {
  if (m.depth() != CV_8U) {
    cv::Mat t;
    m.convertTo(t, CV_8U, m.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
    m = t;
  }
  cv::Mat rgba;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgba, cv::COLOR_GRAY2RGBA); break;
    case 3: cv::cvtColor(m, rgba, cv::COLOR_BGR2RGBA); break;
    case 4: cv::cvtColor(m, rgba, cv::COLOR_BGRA2RGBA); break;
    default: throw InputError(where(name, "channels", "expected 1, 3 or 4 channels"));
  }
  Rgba8Image img(rgba.cols, rgba.rows);
  for (int y = 0; y < rgba.rows; ++y)
    std::copy(rgba.ptr<uint8_t>(y), rgba.ptr<uint8_t>(y) + size_t(rgba.cols) * 4, img.at(0, y));
  return img;
}

std::string one_line_type(const std::string& t) {
  std::string o;
  for (unsigned char c : t) o += std::isalpha(c) ? char(c) : '?';
  return o;
}

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

uint32_t crc32(const uint8_t* p, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

bool is_png(const uint8_t* b, size_t n) { return n >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0; }
bool is_jpeg(const uint8_t* b, size_t n) { return n >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff; }

// The other formats an image may be in, told by their first bytes, and the
// OpenImageIO plugin that reads each one's header. Anything else is refused
// before any library sees it: OpenImageIO, given a file it cannot place,
// tries every plugin it has (camera raw, movies, a dozen more), and its WebP
// plugin took 62 bytes of a bare VP8L bitstream declaring 7968x15485 and
// allocated the 493 MB of pixels at open, before its size could be refused
// (fuzz_image, 2026-12-23). OpenEXR is not among them: its header reader
// allocated 1.6 GB for an attribute a 37-byte file declared (fuzz_image).
const char* other_format(const uint8_t* b, size_t n) {
  if (n >= 4 && (std::memcmp(b, "II*\0", 4) == 0 || std::memcmp(b, "MM\0*", 4) == 0)) return "tiff";
  if (n >= 2 && b[0] == 'B' && b[1] == 'M') return "bmp";
  if (n >= 12 && std::memcmp(b, "RIFF", 4) == 0 && std::memcmp(b + 8, "WEBP", 4) == 0) return "webp";
  if (n >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return "pnm";
  return nullptr;
}
constexpr const char* kFormats = "cannot decode image (not a PNG, JPEG, TIFF, BMP, WebP or PNM file)";

// A PNG's chunks, walked before libpng sees them: each length inside the
// file, each CRC right, IHDR first, IEND reached. libpng would print its own
// line for a truncated or damaged file ("libpng error: ...") and OpenCV then
// fail or, for some damage, decode a partial image.
ImageSize check_png(const uint8_t* b, size_t n, const std::string& name) {
  ImageSize s;
  size_t at = 8;
  bool first = true;
  while (true) {
    if (n - at < 12)
      throw InputError(where(name, "", "truncated PNG: the file ends at byte " + std::to_string(n) +
                                           " before its IEND chunk"));
    const uint32_t len = be32(b + at);
    if (len > n - at - 12)
      throw InputError(where(name, "", "truncated PNG: the chunk at byte " + std::to_string(at) + " declares " +
                                           std::to_string(len) + " bytes, past the end of the file"));
    const std::string type(reinterpret_cast<const char*>(b + at + 4), 4);
    if (crc32(b + at + 4, size_t(len) + 4) != be32(b + at + 8 + len))
      throw InputError(where(name, "", "damaged PNG: chunk " + one_line_type(type) + " at byte " + std::to_string(at) +
                                           " fails its CRC"));
    if (first) {
      if (type != "IHDR" || len != 13) throw InputError(where(name, "", "damaged PNG: the first chunk is not IHDR"));
      s.width = int(std::min<uint32_t>(be32(b + at + 8), uint32_t(INT32_MAX)));
      s.height = int(std::min<uint32_t>(be32(b + at + 12), uint32_t(INT32_MAX)));
      first = false;
    }
    at += 12 + size_t(len);
    if (type == "IEND") return s;
  }
}

// A JPEG's markers, walked to its end-of-image marker: libjpeg only warns
// ("Premature end of JPEG file") for a truncated file and fills the rest
// with grey. The size is the first frame header's (SOFn).
ImageSize check_jpeg(const uint8_t* b, size_t n, const std::string& name) {
  ImageSize s;
  auto truncated = [&] {
    return InputError(where(name, "", "truncated JPEG: the file ends at byte " + std::to_string(n) +
                                          " before its end-of-image marker"));
  };
  size_t at = 2;
  while (true) {
    while (at < n && b[at] != 0xff) ++at;  // entropy-coded data after a scan
    while (at < n && b[at] == 0xff) ++at;  // fill bytes
    if (at >= n) throw truncated();
    const uint8_t m = b[at++];
    if (m == 0x00 || (m >= 0xd0 && m <= 0xd7) || m == 0x01) continue;  // stuffed byte, restart marker, TEM
    if (m == 0xd9) {
      if (s.width == 0) throw InputError(where(name, "", "damaged JPEG: no frame header before the end-of-image marker"));
      return s;
    }
    if (n - at < 2) throw truncated();
    const size_t len = size_t(b[at]) << 8 | b[at + 1];
    if (len < 2) throw InputError(where(name, "", "damaged JPEG: a segment at byte " + std::to_string(at) + " is shorter than its length field"));
    if (len > n - at) throw truncated();
    const bool sof = m >= 0xc0 && m <= 0xcf && m != 0xc4 && m != 0xc8 && m != 0xcc;
    if (sof && s.width == 0) {
      if (len < 7) throw InputError(where(name, "", "damaged JPEG: a frame header of " + std::to_string(len) + " bytes"));
      s.height = int(size_t(b[at + 3]) << 8 | b[at + 4]);
      s.width = int(size_t(b[at + 5]) << 8 | b[at + 6]);
    }
    at += len;
  }
}

// PNG and JPEG files are read whole (at most kMaxImageFileBytes) and checked
// by the walks above; the other formats of other_format's have their header
// read by OpenImageIO and their pixels decoded by OpenCV.
constexpr uintmax_t kMaxImageFileBytes = uintmax_t(1) << 30;

struct FileBytes {
  std::vector<uint8_t> bytes;  // a PNG or JPEG: the whole file, walked; other formats: empty
  ImageSize size;              // from the header, not yet checked against the limits
};

// A PNG or JPEG is read whole and walked; a file of another format of
// other_format's has its header read by that format's OpenImageIO plugin
// alone (it opens without decoding); anything else is refused.
FileBytes read_checked(const fs::path& path) {
  FileBytes f;
  const std::string name = path.string();
  std::error_code ec;
  const uintmax_t n = fs::file_size(path, ec);
  if (ec) throw InputError(where(name, "", "cannot read: " + ec.message()));
  uint8_t head[12] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(head), sizeof head);
  const size_t got = size_t(in.gcount());
  if (!is_png(head, got) && !is_jpeg(head, got)) {
    const char* format = other_format(head, got);
    if (!format) throw InputError(where(name, "", kFormats));
    auto oi = OIIO::ImageInput::create(format);
    OIIO::ImageSpec spec;
    if (!oi || !oi->open(name, spec)) throw InputError(where(name, "", "cannot decode image (corrupt or unsupported format)"));
    f.size = {spec.width, spec.height};
    oi->close();
    return f;
  }
  if (n > kMaxImageFileBytes)
    throw InputError(where(name, "", "file is " + std::to_string(n) + " bytes; at most " +
                                         std::to_string(kMaxImageFileBytes) + " are read as an image"));
  f.bytes.resize(size_t(n));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(f.bytes.data()), std::streamsize(n));
  if (size_t(in.gcount()) != n) throw InputError(where(name, "", "cannot read the whole file"));
  f.size = is_png(head, got) ? check_png(f.bytes.data(), f.bytes.size(), name) : check_jpeg(f.bytes.data(), f.bytes.size(), name);
  return f;
}

void check_limits(const ImageSize& s, const std::string& name) {
  if (s.width <= 0 || s.height <= 0 || s.width > kMaxImageSide || s.height > kMaxImageSide ||
      int64_t(s.width) * s.height > kMaxImagePixels)
    throw InputError(where(name, "size",
                           "image declares " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                               " pixels; at most " + std::to_string(kMaxImageSide) + " a side and " +
                               std::to_string(kMaxImagePixels) + " pixels are accepted"));
}

Rgba8Image decode_memory(const uint8_t* bytes, size_t size, const std::string& name) {
  cv::Mat m;
  png_message[0] = '\0';
  try {
    m = cv::imdecode(cv::Mat(1, int(size), CV_8U, const_cast<uint8_t*>(bytes)), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty() && png_message[0])
    throw InputError(where(name, "", "damaged PNG: its compressed pixels do not decode (libpng: " + one_line(png_message) + ")"));
  if (m.empty()) throw InputError(where(name, "", "cannot decode image (corrupt or unsupported format)"));
  return mat_to_rgba8(m, name);
}

}  // namespace

ImageSize read_image_size(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(where(path.string(), "", "no such file"));
  const FileBytes f = read_checked(path);
  check_limits(f.size, path.string());
  return f.size;
}

namespace {
// The pixels of a file in another format, once the header has been checked.
Rgba8Image decode_file(const fs::path& path) {
  cv::Mat m;
  try {
    m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw InputError(where(path.string(), "", "cannot decode image (corrupt or unsupported format)"));
  return mat_to_rgba8(m, path.string());
}
}  // namespace

Rgba8Image read_image(const fs::path& path) {
  return read_image(path, [](const ImageSize&) { return true; });
}

Rgba8Image read_image(const fs::path& path, const std::function<bool(const ImageSize&)>& accept) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(where(path.string(), "", "no such file"));
  const FileBytes f = read_checked(path);  // a PNG or JPEG: read once, walked, decoded from memory
  check_limits(f.size, path.string());
  if (!accept(f.size)) return Rgba8Image();
  Rgba8Image img = f.bytes.empty() ? decode_file(path) : decode_memory(f.bytes.data(), f.bytes.size(), path.string());
  if (img.width != f.size.width || img.height != f.size.height)
    throw InputError(where(path.string(), "", "decoded to a size other than its header's"));
  return img;
}

Rgba8Image read_image_sized(const fs::path& path, int expect_w, int expect_h) {
  return read_image(path, [&](const ImageSize& s) {
    if (s.width != expect_w || s.height != expect_h)
      throw InputError(where(path.string(), "size",
                             "expected " + std::to_string(expect_w) + "x" + std::to_string(expect_h) + ", got " +
                                 std::to_string(s.width) + "x" + std::to_string(s.height)));
    return true;
  });
}

Rgba8Image decode_image(const uint8_t* bytes, size_t size, const std::string& name) {
  if (size > size_t(INT32_MAX)) throw InputError(where(name, "", "an image of more than 2 GB"));
  if (is_png(bytes, size))
    check_png(bytes, size, name);
  else if (is_jpeg(bytes, size))
    check_jpeg(bytes, size, name);
  else if (!other_format(bytes, size))
    throw InputError(where(name, "", kFormats));
  return decode_memory(bytes, size, name);
}

std::vector<uint8_t> read_mask(const fs::path& path, int expect_w, int expect_h) {
  const Rgba8Image img = read_image_sized(path, expect_w, expect_h);
  std::vector<uint8_t> m(size_t(img.width) * img.height);
  for (size_t i = 0; i < m.size(); ++i) {
    const uint8_t* p = img.px.data() + i * 4;
    // Grey value of the mask; colour masks use their luminance.
    m[i] = uint8_t((299u * p[0] + 587u * p[1] + 114u * p[2] + 500u) / 1000u);
  }
  return m;
}

fs::path temp_beside(const fs::path& path) {
  // Hidden (a leading dot), so that a listing of the folder does not show
  // it as an output; a killed run's is removed by remove_stale_leftovers.
  return path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                               path.extension().string());
}

// cv::imwrite to a temporary name beside `path`, then rename.
namespace {
// `n` bytes to a new file `tmp`, checking every write and the close, so a
// full disk (ENOSPC, EFBIG) is one message naming `path` and errno's reason.
void write_file_bytes(const fs::path& tmp, const fs::path& path, const void* data, size_t n) {
  const auto fail = [&](int err) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError(where(path.string(), "", std::string("cannot write: ") + std::strerror(err)));
  };
  if (fault_now(Fault::kWrite)) fail(ENOSPC);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(errno);
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int err = w < 0 ? errno : ENOSPC;
      ::close(fd);
      fail(err);
    }
    p += w;
    n -= size_t(w);
  }
  if (::close(fd) != 0) fail(errno);
}
}  // namespace

// Encoded in memory (OpenCV), then written by write_file_bytes to a
// temporary name beside `path`, then renamed: libpng never writes to the
// file itself, so a full disk cannot make it print its own line.
static void imwrite_atomic(const fs::path& path, const cv::Mat& m) {
  fs::path tmp = temp_beside(path);
  std::vector<uint8_t> buf;
  bool ok = false;
  try {
    const std::string ext = path.extension().string();
    ok = cv::imencode(ext.empty() ? ".png" : ext, m, buf);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError(where(path.string(), "", "cannot encode the image"));
  write_file_bytes(tmp, path, buf.data(), buf.size());
  std::error_code ec;
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(where(path.string(), "", "cannot rename temporary file into place"));
  }
}

void write_image_atomic(const fs::path& path, const Rgba8Image& img) {
  cv::Mat rgba(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data()));
  cv::Mat bgra;
  cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
  // Keep alpha only when it carries information.
  bool opaque = true;
  for (size_t i = 3; i < img.px.size(); i += 4)
    if (img.px[i] != 255) { opaque = false; break; }
  cv::Mat out = bgra;
  if (opaque) cv::cvtColor(bgra, out, cv::COLOR_BGRA2BGR);
  imwrite_atomic(path, out);
}

void write_grey_atomic(const fs::path& path, int width, int height, const uint8_t* grey) {
  imwrite_atomic(path, cv::Mat(height, width, CV_8UC1, const_cast<uint8_t*>(grey)));
}

void write_grey16_atomic(const fs::path& path, int width, int height, const uint16_t* grey) {
  imwrite_atomic(path, cv::Mat(height, width, CV_16UC1, const_cast<uint16_t*>(grey)));
}

void write_text_atomic(const fs::path& path, const std::string& text) {
  fs::path tmp = temp_beside(path);
  write_file_bytes(tmp, path, text.data(), text.size());
  std::error_code ec;
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(where(path.string(), "", "cannot rename temporary file into place"));
  }
}

std::vector<std::filesystem::path> image_files_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> v;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    // NAME.tmp-PID.EXT: a write_*_atomic still under way (or killed): not a frame.
    if (e.path().filename().string().find(".tmp-") != std::string::npos) continue;
    if (e.path().filename().string().rfind(".", 0) == 0) continue;  // hidden files are not frames
    if (e.is_regular_file(ec) && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                                  ext == ".tif" || ext == ".tiff"))
      v.push_back(e.path());
  }
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace im
