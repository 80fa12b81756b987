// 8-bit RGBA images in memory, row-major, 4 bytes a pixel, no padding.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace im {

struct Rgba8Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> px;  // width * height * 4 bytes: R, G, B, A

  Rgba8Image() = default;
  Rgba8Image(int w, int h) : width(w), height(h), px(size_t(w) * size_t(h) * 4, 0) {}
  uint8_t* at(int x, int y) { return px.data() + (size_t(y) * width + x) * 4; }
  const uint8_t* at(int x, int y) const { return px.data() + (size_t(y) * width + x) * 4; }
  bool empty() const { return px.empty(); }
};

// Rec. 601 luma Y = 0.299 R + 0.587 G + 0.114 B of 8-bit R, G, B (not rounded):
// the luminance every measure and the tongue database use.
inline double luma601(const uint8_t* rgb) { return 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]; }

// Largest image read_image accepts (checked from the header, before decoding).
constexpr int kMaxImageSide = 16384;
constexpr int64_t kMaxImagePixels = int64_t(64) << 20;  // 64 Mpixel = 256 MB of RGBA8

// Reads PNG/JPEG/... as RGBA (alpha 255 where the file has none). Throws
// InputError naming the file when it is missing, unreadable or corrupt.
Rgba8Image read_image(const std::filesystem::path& path);

// The size an image file declares, from its header alone (nothing decoded):
// for checking a size known in advance before any pixel memory is taken
// (issue 15). Throws InputError like read_image (missing, unreadable, over
// the limits above).
struct ImageSize {
  int width = 0, height = 0;
};
ImageSize read_image_size(const std::filesystem::path& path);
// read_image with a look at the header before decoding: `accept` sees the
// declared size (after the limits above); when it returns false nothing is
// decoded and an empty image comes back. One header read either way.
Rgba8Image read_image(const std::filesystem::path& path, const std::function<bool(const ImageSize&)>& accept);
// read_image when the size is known: InputError "FILE: size: expected WxH,
// got WxH" from the header, before decoding.
Rgba8Image read_image_sized(const std::filesystem::path& path, int expect_w, int expect_h);

// The image files (.png .jpg .jpeg .bmp .tif .tiff, any case) directly in
// `dir`, in name order: a frame sequence (a write_*_atomic temporary,
// NAME.tmp-PID.EXT, is not one). Empty when there are none or `dir` is not a
// readable directory.
std::vector<std::filesystem::path> image_files_in(const std::filesystem::path& dir);

// Decodes an image held in memory (PNG, JPEG, ...) as RGBA like read_image.
// The caller checks the declared size first (no header limit is applied
// here). Throws InputError "NAME: ..." when it cannot be decoded.
Rgba8Image decode_image(const uint8_t* bytes, size_t size, const std::string& name);

// Single-channel mask read as 8-bit grey (colour files are converted). Throws
// InputError like read_image.
std::vector<uint8_t> read_mask(const std::filesystem::path& path, int expect_w, int expect_h);

// Writes the image to a temporary name beside `path`, then renames it, so a
// crash never leaves a half-written file. The format follows the extension.
// Throws InputError when it cannot be written.
void write_image_atomic(const std::filesystem::path& path, const Rgba8Image& img);

// Writes a single-channel 8-bit image (e.g. a mask) the same way.
void write_grey_atomic(const std::filesystem::path& path, int width, int height, const uint8_t* grey);

// Writes a single-channel 16-bit image (PNG) the same way.
void write_grey16_atomic(const std::filesystem::path& path, int width, int height, const uint16_t* grey);

// The temporary name the write_*_atomic functions use beside `path`:
// .NAME.tmp-PID.EXT (hidden; the extension kept, so format-by-extension
// writers work; image_files_in skips such names, and remove_stale_leftovers
// in core/staged_dir.h a killed run's). For other writers of whole files.
std::filesystem::path temp_beside(const std::filesystem::path& path);

// Writes text the same way (temp + rename).
void write_text_atomic(const std::filesystem::path& path, const std::string& text);

}  // namespace im
