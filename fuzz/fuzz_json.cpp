// The JSON files a user hands over, chosen by the input's first byte: a
// mouth database manifest, a tongue database manifest (text alone, as a
// pack's stored manifest is read), the teeth photo's landmark file (against
// a 640x480 photo) and an animation's landmark sidecar (against a minimal
// valid glTF with one 68-vertex mesh).
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/problems.h"
#include "formats/animation.h"
#include "formats/teeth.h"
#include "fuzz_util.h"
#include "mouthdb/mouth_db.h"
#include "tonguedb/tongue_db.h"

namespace {

const std::filesystem::path& photo() {
  static const std::filesystem::path p = [] {
    const std::filesystem::path q = im::fuzz::scratch() / "photo.png";
    cv::imwrite(q.string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 200, 200)));
    return q;
  }();
  return p;
}

// A glTF (JSON, buffer as a data: uri) of 68 vertices in one triangle list.
const std::filesystem::path& tiny_gltf() {
  static const std::filesystem::path p = [] {
    std::string pos;
    for (int i = 0; i < 68; ++i) {
      float v[3] = {float(i % 9) * 0.01f, float(i / 9) * 0.01f, 0.f};
      pos.append(reinterpret_cast<const char*>(v), sizeof v);
    }
    static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string enc;
    for (size_t i = 0; i < pos.size(); i += 3) {
      uint32_t n = uint8_t(pos[i]) << 16 | (i + 1 < pos.size() ? uint8_t(pos[i + 1]) << 8 : 0) |
                   (i + 2 < pos.size() ? uint8_t(pos[i + 2]) : 0);
      enc += b64[n >> 18 & 63];
      enc += b64[n >> 12 & 63];
      enc += i + 1 < pos.size() ? b64[n >> 6 & 63] : '=';
      enc += i + 2 < pos.size() ? b64[n & 63] : '=';
    }
    const std::string j = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":816,"uri":"data:application/octet-stream;base64,)" +
                          enc + R"("}],"bufferViews":[{"buffer":0,"byteLength":816}],"accessors":[{"bufferView":0,"componentType":5126,"count":68,"type":"VEC3","min":[0,0,0],"max":[0.08,0.07,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
    const std::filesystem::path q = im::fuzz::scratch() / "tiny.gltf";
    im::fuzz::write_file("tiny.gltf", reinterpret_cast<const uint8_t*>(j.data()), j.size());
    return q;
  }();
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 4;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  return im::fuzz::run([&] {
    im::Problems p(im::Problems::Mode::kThrowFirst);
    switch (which) {
      case 0:
        (void)im::parse_mouth_manifest(text, "manifest.json", p);
        break;
      case 1:
        (void)im::parse_tongue_manifest(text, im::fuzz::scratch() / "manifest.json", p);
        break;
      case 2: {
        const auto lm = im::fuzz::write_file("teeth-landmarks.json", data + 1, size - 1);
        (void)im::load_teeth(photo(), lm);
        break;
      }
      default: {
        const auto lm = im::fuzz::write_file("landmarks.json", data + 1, size - 1);
        const im::Animation a = im::load_animation(tiny_gltf(), lm);
        (void)a.landmarks(0);
        break;
      }
    }
  });
}
