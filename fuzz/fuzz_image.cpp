// Images from outside (PNG, JPEG and whatever else the decoders take): the
// header check that refuses a size before decoding (read_image_size, and
// read_image with a size expected, as database images, queries and masks are
// read), then the decode from a file and from memory (embedded glTF images).
#include <cstring>
#include <zlib.h>

#include <vector>

#include "core/image.h"
#include "fuzz_util.h"

namespace {
// Inputs of even size that look like PNGs get every chunk's CRC made right
// first (as fuzz_pack seals its checksums), so that mutations reach the
// decoder's inflate and filters behind the structure walk; odd sizes keep
// their CRCs, so the walk is fuzzed too.
std::vector<uint8_t> seal_png(const uint8_t* data, size_t size) {
  std::vector<uint8_t> b(data, data + size);
  if (size % 2 != 0 || size < 8 || std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) != 0) return b;
  for (size_t at = 8; size - at >= 12;) {
    const size_t len = size_t(b[at]) << 24 | size_t(b[at + 1]) << 16 | size_t(b[at + 2]) << 8 | b[at + 3];
    if (len > size - at - 12) break;
    const uLong c = crc32(0, b.data() + at + 4, uInt(len + 4));
    for (int k = 0; k < 4; ++k) b[at + 8 + len + size_t(k)] = uint8_t(c >> (24 - 8 * k));
    at += 12 + len;
  }
  return b;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* raw, size_t raw_size) {
  const std::vector<uint8_t> bytes = seal_png(raw, raw_size);
  const uint8_t* data = bytes.data();
  const size_t size = bytes.size();
  const auto path = im::fuzz::write_file("in.img", data, size);
  im::fuzz::run([&] { (void)im::read_image_size(path); });
  im::fuzz::run([&] { (void)im::read_image_sized(path, 64, 48); });
  im::fuzz::run([&] { (void)im::read_image(path); });
  im::fuzz::run([&] { (void)im::read_mask(path, 64, 48); });
  im::fuzz::run([&] {
    const im::ImageSize s = im::read_image_size(path);  // the caller's check, as animation.cpp makes it
    if (s.width <= 4096 && s.height <= 4096) (void)im::decode_image(data, size, "in.img");
  });
  return 0;
}
