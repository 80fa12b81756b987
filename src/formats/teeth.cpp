#include "formats/teeth.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"
#include "core/manifest_util.h"

namespace im {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFormat = "innermouth-teeth-landmarks";
constexpr const char* kScheme = "ibug68";
constexpr uintmax_t kMaxJsonBytes = uintmax_t(4) << 20;

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Reads the whole file; records a problem and returns false when it cannot.
bool read_text(const fs::path& path, const std::string& what, Problems& pr, std::string& text) {
  const std::string p = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    pr.add(p, "", "no such file (expected " + what + ")");
    return false;
  }
  if (!fs::is_regular_file(path, ec)) {
    pr.add(p, "", "not a regular file (expected " + what + ")");
    return false;
  }
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    pr.add(p, "", "cannot read file size: " + one_line(ec.message()));
    return false;
  }
  if (size > kMaxJsonBytes) {
    pr.add(p, "", "file has " + std::to_string(size) + " bytes; expected at most " + std::to_string(kMaxJsonBytes) +
                      " bytes of JSON (" + what + ")");
    return false;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    pr.add(p, "", "cannot open file for reading");
    return false;
  }
  text.assign(std::istreambuf_iterator<char>(f), {});
  if (f.bad()) {
    pr.add(p, "", "cannot read file");
    return false;
  }
  return true;
}

// "width" / "height": a positive integer equal to the image's (when known).
// Returns the value, or -1 when missing or invalid.
int read_side(const nlohmann::json& m, const std::string& lp, const char* key, int image_side, Problems& pr) {
  auto it = m.find(key);
  if (it == m.end()) {
    pr.add(lp, key, "missing; expected the image's " + std::string(key) + " in pixels" +
                        (image_side > 0 ? " (" + std::to_string(image_side) + ")" : ""));
    return -1;
  }
  if (!it->is_number_integer() || it->get<int64_t>() <= 0 || it->get<int64_t>() > kMaxImageSide) {
    pr.add(lp, key, "expected a positive integer number of pixels, got " + describe(*it));
    return -1;
  }
  const int v = int(it->get<int64_t>());
  if (image_side > 0 && v != image_side) {
    pr.add(lp, key, "expected " + std::to_string(image_side) + " (the image's " + key + "), got " + std::to_string(v) +
                        "; the landmarks were made for another image size");
    return -1;
  }
  return v;
}

void read_landmarks(const fs::path& lm, const fs::path& image, const Rgba8Image* img, Problems& pr,
                    std::vector<std::array<float, 2>>& points) {
  const std::string lp = lm.string();
  std::string text;
  if (!read_text(lm, "the teeth landmarks JSON", pr, text)) return;
  nlohmann::json m;
  if (const std::string deep = json_nesting_problem(text); !deep.empty()) {
    pr.add(lp, "", deep);
    return;
  }
  try {
    m = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    pr.add(lp, "", "invalid JSON at byte " + std::to_string(e.byte) + ": " + one_line(e.what()));
    return;
  } catch (const nlohmann::json::exception& e) {
    pr.add(lp, "", "invalid JSON: " + one_line(e.what()));
    return;
  }
  if (!m.is_object()) {
    pr.add(lp, "", "expected a JSON object at the top level, got " + describe(m));
    return;
  }
  check_format_version(m, lp, kFormat, {1}, pr);
  auto sch = m.find("scheme");
  if (sch == m.end())
    pr.add(lp, "scheme", std::string("missing; expected \"") + kScheme + "\" (iBUG 300-W / dlib 68 points)");
  else if (!sch->is_string() || sch->get<std::string>() != kScheme)
    pr.add(lp, "scheme", std::string("expected \"") + kScheme + "\" (iBUG 300-W / dlib 68 points), got " + describe(*sch));
  auto imk = m.find("image");
  if (imk != m.end()) {
    if (!imk->is_string()) {
      pr.add(lp, "image", "expected the image's file name as a string, got " + describe(*imk));
    } else {
      const fs::path named = fs::path(imk->get<std::string>()).filename();
      if (named != image.filename())
        pr.add(lp, "image", "names " + quote_str(imk->get<std::string>()) + " but the teeth image given is " +
                                quote_str(image.filename().string()) +
                                "; expected the same file name (or no \"image\" key)");
    }
  }
  const int w = read_side(m, lp, "width", img ? img->width : 0, pr);
  const int h = read_side(m, lp, "height", img ? img->height : 0, pr);
  const int bw = img ? img->width : w, bh = img ? img->height : h;  // bounds, when known

  auto pts = m.find("points");
  if (pts == m.end()) {
    pr.add(lp, "points", "missing; expected 68 [x, y] pairs (iBUG 68-point order)");
    return;
  }
  if (!pts->is_array()) {
    pr.add(lp, "points", "expected an array of 68 [x, y] pairs, got " + describe(*pts));
    return;
  }
  if (pts->size() != size_t(kTeethLandmarkCount)) {
    pr.add(lp, "points", "expected 68 [x, y] pairs (iBUG 68-point scheme), got " + std::to_string(pts->size()));
    return;
  }
  std::vector<std::array<float, 2>> out;
  bool all_ok = true;
  for (size_t i = 0; i < pts->size(); ++i) {
    const nlohmann::json& e = (*pts)[i];
    const std::string field = "points[" + std::to_string(i) + "]";
    if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number()) {
      pr.add(lp, field, "expected an [x, y] pair of numbers, got " + describe(e));
      all_ok = false;
      continue;
    }
    const double x = e[0].get<double>(), y = e[1].get<double>();
    if (!std::isfinite(x) || !std::isfinite(y)) {
      pr.add(lp, field, "expected finite numbers, got " + describe(e));
      all_ok = false;
      continue;
    }
    if (bw > 0 && bh > 0 && (x < 0 || y < 0 || x > bw || y > bh)) {
      pr.add(lp, field, "[" + num(x) + ", " + num(y) + "] lies outside the " + size_str(bw, bh) +
                            " image; expected x in [0, " + std::to_string(bw) + "] and y in [0, " + std::to_string(bh) + "]");
      all_ok = false;
      continue;
    }
    out.push_back({float(x), float(y)});
  }
  if (!all_ok) return;
  // Eye centres: the normalisation divides by their distance.
  double lx = 0, ly = 0, rx = 0, ry = 0;
  for (int i = 36; i < 42; ++i) { lx += out[size_t(i)][0] / 6.0; ly += out[size_t(i)][1] / 6.0; }
  for (int i = 42; i < 48; ++i) { rx += out[size_t(i)][0] / 6.0; ry += out[size_t(i)][1] / 6.0; }
  const double d = std::hypot(rx - lx, ry - ly);
  if (lx >= rx) {
    pr.add(lp, "points[36..47]", "the eye of points 36-41 (x " + num(lx) + ") lies right of the eye of points 42-47 (x " +
                                     num(rx) + "); expected the iBUG order, 36-41 the eye on the image's left");
    return;
  }
  if (d < 4.0) {
    pr.add(lp, "points[36..47]", "eye centres " + num(d) + " px apart; expected at least 4 px");
    return;
  }
  points = std::move(out);
}

bool read_teeth(const fs::path& image, const fs::path& landmarks, Problems& pr, TeethInput* out) {
  const size_t before = pr.size();
  TeethInput in;
  in.image_path = image;
  bool have_image = false;
  if (image.empty()) {
    pr.add("<teeth image>", "", "no file name given; expected the teeth photo");
  } else {
    try {
      in.image = read_image(image);
      have_image = true;
    } catch (const InputError& e) {
      pr.add_line(e.what());
    }
  }
  if (have_image && (in.image.width < kMinTeethImageSide || in.image.height < kMinTeethImageSide)) {
    pr.add(image.string(), "size", "expected at least " + size_str(kMinTeethImageSide, kMinTeethImageSide) +
                                       " pixels, got " + size_str(in.image.width, in.image.height));
    have_image = false;
  }
  if (!landmarks.empty()) read_landmarks(landmarks, image, have_image ? &in.image : nullptr, pr, in.points);
  const bool ok = pr.size() == before;
  if (ok && out) *out = std::move(in);
  return ok;
}

bool read_wall(const fs::path& path, Problems& pr, Rgba8Image* out) {
  if (path.empty()) {
    pr.add("<wall texture>", "", "no file name given; expected the inner mouth wall image");
    return false;
  }
  Rgba8Image img;
  try {
    img = read_image(path, [&](const ImageSize& s) {  // from the header, before decoding
      if (s.width > kMaxWallSide || s.height > kMaxWallSide)
        throw InputError(where(path.string(), "size", "expected at most " + size_str(kMaxWallSide, kMaxWallSide) +
                                                          " pixels, got " + size_str(s.width, s.height)));
      return true;
    });
  } catch (const InputError& e) {
    pr.add_line(e.what());
    return false;
  }
  if (img.width < kMinWallSide || img.height < kMinWallSide) {
    pr.add(path.string(), "size", "expected at least " + size_str(kMinWallSide, kMinWallSide) + " pixels, got " +
                                      size_str(img.width, img.height));
    return false;
  }
  for (size_t i = 3; i < img.px.size(); i += 4) img.px[i] = 255;
  if (out) *out = std::move(img);
  return true;
}

}  // namespace

TeethInput load_teeth(const fs::path& image, const fs::path& landmarks) {
  Problems pr(Problems::Mode::kThrowFirst);
  TeethInput in;
  read_teeth(image, landmarks, pr, &in);
  return in;
}

std::vector<std::array<float, 2>> load_face_landmarks(const fs::path& landmarks, const fs::path& image,
                                                      const Rgba8Image& img) {
  Problems pr(Problems::Mode::kThrowFirst);
  std::vector<std::array<float, 2>> points;
  read_landmarks(landmarks, image, &img, pr, points);
  return points;
}

bool check_teeth(const fs::path& image, const fs::path& landmarks, Problems& problems) {
  return read_teeth(image, landmarks, problems, nullptr);
}

Rgba8Image load_wall(const fs::path& path) {
  Problems pr(Problems::Mode::kThrowFirst);
  Rgba8Image img;
  read_wall(path, pr, &img);
  return img;
}

bool check_wall(const fs::path& path, Problems& problems) { return read_wall(path, problems, nullptr); }

}  // namespace im
