// The glTF / GLB animation loader, from memory (load_animation_bytes), then
// the evaluations every command makes of a loaded animation. The input is
// named in.glb inside an empty folder, so a uri it names is looked up there
// (and one outside is refused).
#include <vector>

#include "formats/animation.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return im::fuzz::run([&] {
    std::vector<unsigned char> bytes(data, data + size);
    const im::Animation a = im::load_animation_bytes(std::move(bytes), im::fuzz::scratch() / "in.glb", {});
    for (int f : {0, a.frames() / 2, a.frames() - 1}) {
      (void)a.positions(f);
      (void)a.landmarks(f);
      (void)a.mouth_open_area(f);
      (void)a.head_yaw_deg(f);
      if (a.has_camera()) (void)a.camera_world(f);
    }
  });
}
