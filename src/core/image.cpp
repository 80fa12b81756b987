#include "core/image.h"

#include <algorithm>
#include <fstream>
#include <OpenImageIO/imageio.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <unistd.h>

#include "core/error.h"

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

}  // namespace

ImageSize read_image_size(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(where(path.string(), "", "no such file"));
  // OpenImageIO opens without decoding, so a file that declares a huge size
  // is refused before any pixel memory is allocated.
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw InputError(where(path.string(), "", "cannot decode image (corrupt or unsupported format)"));
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxImageSide || spec.height > kMaxImageSide ||
      int64_t(spec.width) * spec.height > kMaxImagePixels)
    throw InputError(where(path.string(), "size",
                           "image declares " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                               " pixels; at most " + std::to_string(kMaxImageSide) + " a side and " +
                               std::to_string(kMaxImagePixels) + " pixels are accepted"));
  const ImageSize size{spec.width, spec.height};
  in->close();
  return size;
}

namespace {
// The pixels, once the header has been checked.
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
  read_image_size(path);  // the header's limits first
  return decode_file(path);
}

Rgba8Image read_image(const fs::path& path, const std::function<bool(const ImageSize&)>& accept) {
  return accept(read_image_size(path)) ? decode_file(path) : Rgba8Image();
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
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, int(size), CV_8U, const_cast<uint8_t*>(bytes)), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw InputError(where(name, "", "cannot decode image (corrupt or unsupported format)"));
  return mat_to_rgba8(m, name);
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
  fs::path t = path;
  t += ".tmp-" + std::to_string(::getpid()) + path.extension().string();
  return t;
}

// cv::imwrite to a temporary name beside `path`, then rename.
static void imwrite_atomic(const fs::path& path, const cv::Mat& m) {
  fs::path tmp = temp_beside(path);
  bool ok = false;
  try {
    ok = cv::imwrite(tmp.string(), m);
  } catch (const cv::Exception&) {
    ok = false;
  }
  std::error_code ec;
  if (!ok) {
    fs::remove(tmp, ec);
    throw InputError(where(path.string(), "", "cannot write image"));
  }
  fs::rename(tmp, path, ec);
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
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.flush();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(where(path.string(), "", "cannot write file"));
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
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
    if (e.is_regular_file(ec) && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                                  ext == ".tif" || ext == ".tiff"))
      v.push_back(e.path());
  }
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace im
