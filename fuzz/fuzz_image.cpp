// Images from outside (PNG, JPEG and whatever else the decoders take): the
// header check that refuses a size before decoding (read_image_size, and
// read_image with a size expected, as database images, queries and masks are
// read), then the decode from a file and from memory (embedded glTF images).
#include "core/image.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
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
