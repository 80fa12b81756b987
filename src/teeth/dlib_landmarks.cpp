// dlib's 68-point face landmarks (HOG frontal face detector + the shape
// predictor of libdlib-data). The only translation unit that includes dlib:
// the rest of the project sees glm points.
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_processing/shape_predictor.h>

#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "core/error.h"
#include "teeth/teeth.h"

namespace im::teeth {
namespace {

// The detector and the deserialised predictor (about 1 s to load), kept for
// the process; one per predictor file. Detection itself runs under the lock
// too (dlib's objects are not documented as safe for concurrent use).
struct Models {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
};

std::mutex& models_mutex() {
  static std::mutex m;
  return m;
}

// Caller holds models_mutex().
Models& models_for(const std::filesystem::path& predictor_path, const std::string& image_name) {
  static std::map<std::string, std::unique_ptr<Models>> cache;
  const std::string key = predictor_path.string();
  auto it = cache.find(key);
  if (it != cache.end()) return *it->second;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(predictor_path, ec))
    throw InputError(where(key, "landmarks",
                           "the dlib 68-point shape predictor is missing (install libdlib-data, or give a landmarks "
                           "file for " + image_name + ")"));
  auto m = std::make_unique<Models>();
  try {
    std::ifstream f(predictor_path, std::ios::binary);
    if (!f) throw InputError(where(key, "landmarks", "cannot open the dlib shape predictor"));
    dlib::deserialize(m->predictor, f);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(where(key, "landmarks", "not a dlib shape predictor (" + what + ")"));
  }
  if (m->predictor.num_parts() != 68)
    throw InputError(where(key, "landmarks",
                           "expected the 68-point shape predictor, got " + std::to_string(m->predictor.num_parts()) +
                               " parts"));
  return *cache.emplace(key, std::move(m)).first->second;
}

}  // namespace

std::vector<glm::vec2> detect_face_landmarks(const Rgba8Image& image, const std::filesystem::path& image_path,
                                             const std::filesystem::path& predictor) {
  const std::string name = image_path.string();
  if (image.empty() || image.width <= 0 || image.height <= 0)
    throw InputError(where(name, "landmarks", "no face found (empty image)"));
  std::optional<std::vector<glm::vec2>> pts = find_face_landmarks(image, image_path, predictor);
  if (!pts)
    throw InputError(where(name, "landmarks",
                           "no face found by dlib's frontal face detector (give a landmarks file with the 68 iBUG "
                           "points)"));
  return std::move(*pts);
}

std::optional<std::vector<glm::vec2>> find_face_landmarks(const Rgba8Image& image,
                                                          const std::filesystem::path& image_path,
                                                          const std::filesystem::path& predictor) {
  const std::string name = image_path.string();
  if (image.empty() || image.width <= 0 || image.height <= 0) return std::nullopt;
  dlib::array2d<dlib::rgb_pixel> img(image.height, image.width);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const uint8_t* p = image.at(x, y);
      img[y][x] = dlib::rgb_pixel(p[0], p[1], p[2]);
    }

  std::lock_guard<std::mutex> lock(models_mutex());
  Models& m = models_for(predictor, name);
  std::vector<dlib::rectangle> faces = m.detector(img, 0);
  double scale = 1.0;
  if (faces.empty()) {
    // Small faces: dlib's HOG window is 80x80; upsample once.
    dlib::array2d<dlib::rgb_pixel> up;
    dlib::pyramid_up(img, up, dlib::pyramid_down<2>());
    faces = m.detector(up, 0);
    scale = 0.5;  // pyramid_up doubles the size
    for (auto& r : faces)
      r = dlib::rectangle(long(r.left() * scale), long(r.top() * scale), long(r.right() * scale),
                          long(r.bottom() * scale));
  }
  if (faces.empty()) return std::nullopt;
  const dlib::rectangle* best = &faces[0];
  for (const auto& r : faces)
    if (r.area() > best->area()) best = &r;
  const dlib::full_object_detection shape = m.predictor(img, *best);
  std::vector<glm::vec2> pts;
  pts.reserve(shape.num_parts());
  // dlib's part coordinates are integer pixel indices; +0.5 puts them at the
  // pixel centre in this project's continuous convention.
  for (unsigned long i = 0; i < shape.num_parts(); ++i)
    pts.emplace_back(float(shape.part(i).x()) + 0.5f, float(shape.part(i).y()) + 0.5f);
  return pts;
}

}  // namespace im::teeth
