// The real example: mouth crops of dlib's labelled example faces (see the
// header for the material and the crop rule).
#include "example/dlib_example.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <unistd.h>

#include "core/error.h"
#include "core/image.h"
#include "mouthdb/mouth_db.h"

namespace im {
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------- XML -----

struct XmlTag {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  bool closing = false;       // </name>
  bool self_closing = false;  // <name ... />
  int line = 1;
  const std::string* attr(const std::string& k) const {
    for (const auto& a : attrs)
      if (a.first == k) return &a.second;
    return nullptr;
  }
};

class XmlScanner {
 public:
  XmlScanner(std::string text, std::string file) : s_(std::move(text)), file_(std::move(file)) {}

  // Next tag; false at the end of the text. Skips text, comments, <?...?>,
  // <!...> and CDATA sections.
  bool next(XmlTag& tag) {
    for (;;) {
      size_t lt = s_.find('<', pos_);
      if (lt == std::string::npos) {
        advance(s_.size());
        return false;
      }
      advance(lt);
      if (starts("<!--")) {
        skip_past("-->", "unterminated comment");
      } else if (starts("<![CDATA[")) {
        skip_past("]]>", "unterminated CDATA section");
      } else if (starts("<?")) {
        skip_past("?>", "unterminated processing instruction");
      } else if (starts("<!")) {
        skip_past(">", "unterminated declaration");
      } else {
        read_tag(tag);
        return true;
      }
    }
  }

  [[noreturn]] void fail(int line, const std::string& msg) const {
    throw InputError(where(file_, "line " + std::to_string(line), msg));
  }
  int line() const { return line_; }

 private:
  bool starts(const char* p) const { return s_.compare(pos_, std::strlen(p), p) == 0; }
  void advance(size_t to) {
    for (; pos_ < to && pos_ < s_.size(); ++pos_)
      if (s_[pos_] == '\n') ++line_;
  }
  void skip_past(const char* end, const char* what) {
    int l = line_;
    size_t e = s_.find(end, pos_ + 1);
    if (e == std::string::npos) fail(l, what);
    advance(e + std::strlen(end));
  }
  static bool name_char(char c) {
    return std::isalnum((unsigned char)c) || c == '_' || c == '-' || c == ':' || c == '.' || (unsigned char)c >= 0x80;
  }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace((unsigned char)s_[pos_])) advance(pos_ + 1);
  }
  std::string read_name() {
    size_t b = pos_;
    while (pos_ < s_.size() && name_char(s_[pos_])) ++pos_;
    return s_.substr(b, pos_ - b);
  }
  std::string decode(const std::string& v, int l) const {
    std::string out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out += v[i];
        continue;
      }
      size_t semi = v.find(';', i);
      if (semi == std::string::npos) fail(l, "expected an entity ending in ';' in an attribute value");
      std::string ent = v.substr(i + 1, semi - i - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (ent.size() > 1 && ent[0] == '#') {
        long c = ent[1] == 'x' ? std::strtol(ent.c_str() + 2, nullptr, 16) : std::strtol(ent.c_str() + 1, nullptr, 10);
        if (c <= 0 || c > 0x10FFFF) fail(l, "expected a valid character reference, got &" + ent + ";");
        // UTF-8 encode.
        if (c < 0x80) out += char(c);
        else if (c < 0x800) { out += char(0xC0 | (c >> 6)); out += char(0x80 | (c & 0x3F)); }
        else if (c < 0x10000) { out += char(0xE0 | (c >> 12)); out += char(0x80 | ((c >> 6) & 0x3F)); out += char(0x80 | (c & 0x3F)); }
        else { out += char(0xF0 | (c >> 18)); out += char(0x80 | ((c >> 12) & 0x3F)); out += char(0x80 | ((c >> 6) & 0x3F)); out += char(0x80 | (c & 0x3F)); }
      } else {
        fail(l, "unknown entity &" + ent + ";");
      }
      i = semi;
    }
    return out;
  }
  void read_tag(XmlTag& tag) {
    tag = XmlTag();
    tag.line = line_;
    ++pos_;  // '<'
    if (pos_ < s_.size() && s_[pos_] == '/') {
      tag.closing = true;
      ++pos_;
    }
    tag.name = read_name();
    if (tag.name.empty()) fail(tag.line, "expected a tag name after '<'");
    for (;;) {
      skip_space();
      if (pos_ >= s_.size()) fail(tag.line, "unterminated tag <" + tag.name);
      char c = s_[pos_];
      if (c == '>') {
        ++pos_;
        return;
      }
      if (c == '/' && !tag.closing) {
        if (pos_ + 1 < s_.size() && s_[pos_ + 1] == '>') {
          tag.self_closing = true;
          pos_ += 2;
          return;
        }
        fail(line_, "expected '/>' in tag <" + tag.name);
      }
      if (tag.closing) fail(line_, "expected '>' after </" + tag.name);
      std::string an = read_name();
      if (an.empty()) fail(line_, std::string("unexpected character '") + c + "' in tag <" + tag.name);
      skip_space();
      if (pos_ >= s_.size() || s_[pos_] != '=') fail(line_, "expected '=' after attribute " + an);
      ++pos_;
      skip_space();
      if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"'))
        fail(line_, "expected a quoted value for attribute " + an);
      char q = s_[pos_];
      int l = line_;
      size_t e = s_.find(q, pos_ + 1);
      if (e == std::string::npos) fail(l, "unterminated value of attribute " + an);
      std::string raw = s_.substr(pos_ + 1, e - pos_ - 1);
      advance(e + 1);
      if (raw.find('<') != std::string::npos) fail(l, "unexpected '<' in the value of attribute " + an);
      tag.attrs.emplace_back(an, decode(raw, l));
    }
  }

  std::string s_;
  std::string file_;
  size_t pos_ = 0;
  int line_ = 1;
};

double parse_number(const XmlScanner& sc, const XmlTag& t, const char* key, bool required, double dflt) {
  const std::string* v = t.attr(key);
  if (!v) {
    if (required) sc.fail(t.line, std::string("expected attribute ") + key + " on <" + t.name + ">");
    return dflt;
  }
  const char* b = v->c_str();
  char* e = nullptr;
  double d = std::strtod(b, &e);
  while (e && *e && std::isspace((unsigned char)*e)) ++e;
  if (v->empty() || e == b || *e != '\0' || !std::isfinite(d))
    sc.fail(t.line, std::string("expected a number for ") + key + " on <" + t.name + ">, got '" + *v + "'");
  return d;
}

// ------------------------------------------------------------- crops -----

struct CropRect {
  int x = 0, y = 0, w = 0, h = 0;  // photo pixels; may extend past the photo
};

struct Face {
  LabelledFace lf;
  std::string xml;  // file name of the XML it came from
  double lip_width = 0, opening = 0;
  CropRect crop;
};

double px(const LabelledFace& f, int i) { return f.parts[size_t(2 * i)]; }
double py(const LabelledFace& f, int i) { return f.parts[size_t(2 * i + 1)]; }

int round_half_up(double v) { return int(std::floor(v + 0.5)); }

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The crop rectangle of a face (header: "the crop rule").
CropRect crop_for(const LabelledFace& f, int W, int H, double* lip_width) {
  double minx = 1e300, maxx = -1e300, miny = 1e300, maxy = -1e300;
  for (int i = 48; i < 68; ++i) {
    minx = std::min(minx, px(f, i));
    maxx = std::max(maxx, px(f, i));
    miny = std::min(miny, py(f, i));
    maxy = std::max(maxy, py(f, i));
  }
  double ominx = 1e300, omaxx = -1e300;
  for (int i = 48; i < 60; ++i) {
    ominx = std::min(ominx, px(f, i));
    omaxx = std::max(omaxx, px(f, i));
  }
  double lw = std::max(1.0, omaxx - ominx);
  *lip_width = lw;
  // Width from the outer lips; wider when a very open mouth would not fit in
  // 80 % of the height.
  double cw = std::max(lw / kLipWidthFraction, (maxy - miny) / 0.8 * double(W) / double(H));
  CropRect r;
  r.w = std::max(2, round_half_up(cw));
  r.h = std::max(2, round_half_up(r.w * double(H) / double(W)));
  // Landmarks are pixel centres: the rectangle [x, x + w) is centred on c
  // when x + w / 2 - 0.5 = c.
  double cx = 0.5 * (minx + maxx), cy = 0.5 * (miny + maxy);
  r.x = round_half_up(cx + 0.5 - r.w / 2.0);
  r.y = round_half_up(cy + 0.5 - r.h / 2.0);
  return r;
}

// The database's frame (mouthdb MouthFrame), measured on its own crops: the
// medians, over every database image (each face's crop and its mirror), of
// the inner-lip landmarks' mean (60-67) and of half the distance between the
// inner-lip corners 60 and 64, carried into the crop's pixels.
MouthFrame measure_frame(const std::vector<Face>& faces, size_t query, int W, int H) {
  std::vector<double> cx, cy, hw;
  for (size_t i = 0; i < faces.size(); ++i) {
    if (i == query) continue;
    const Face& f = faces[i];
    const double sx = double(W) / f.crop.w, sy = double(H) / f.crop.h;
    double mx = 0, my = 0;
    for (int k = 60; k < 68; ++k) {
      mx += px(f.lf, k) / 8;
      my += py(f.lf, k) / 8;
    }
    // Landmarks are pixel-centre coordinates (centre of pixel i at i); the
    // crop's frame puts pixel centres at +0.5.
    const double x = (mx + 0.5 - f.crop.x) * sx, y = (my + 0.5 - f.crop.y) * sy;
    const double half = 0.5 * std::hypot((px(f.lf, 64) - px(f.lf, 60)) * sx, (py(f.lf, 64) - py(f.lf, 60)) * sy);
    for (int m = 0; m < 2; ++m) {
      cx.push_back(m ? W - x : x);
      cy.push_back(y);
      hw.push_back(half);
    }
  }
  MouthFrame fr;
  fr.centre_x = float(median_of(cx));
  fr.centre_y = float(median_of(cy));
  fr.half_width = float(median_of(hw));
  fr.measured = "medians over the " + std::to_string(cx.size()) +
                " crops (each face and its mirror) of the mean of dlib's hand-labelled inner-lip landmarks 60-67 and "
                "of half the distance between the inner-lip corners 60 and 64, in crop pixels";
  return fr;
}

// Area of the inner-lip polygon over the squared outer-lip width.
double inner_opening(const LabelledFace& f, double lip_width) {
  double a = 0;
  for (int k = 0; k < 8; ++k) {
    int i = 60 + k, j = 60 + (k + 1) % 8;
    a += px(f, i) * py(f, j) - px(f, j) * py(f, i);
  }
  return std::abs(a) * 0.5 / (lip_width * lip_width);
}

// Crop (border-replicated where it leaves the photo) resampled to W x H RGBA.
cv::Mat crop_mouth(const cv::Mat& photo, const CropRect& r, int W, int H) {
  cv::Mat src(r.h, r.w, CV_8UC4);
  for (int y = 0; y < r.h; ++y) {
    const uint8_t* row = photo.ptr<uint8_t>(std::clamp(r.y + y, 0, photo.rows - 1));
    uint8_t* d = src.ptr<uint8_t>(y);
    for (int x = 0; x < r.w; ++x) {
      const uint8_t* p = row + size_t(std::clamp(r.x + x, 0, photo.cols - 1)) * 4;
      std::copy(p, p + 4, d + size_t(x) * 4);
    }
  }
  cv::Mat out;
  cv::resize(src, out, cv::Size(W, H), 0, 0, cv::INTER_CUBIC);
  return out;
}

Rgba8Image to_image(const cv::Mat& m) {
  Rgba8Image img(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y) std::copy(m.ptr<uint8_t>(y), m.ptr<uint8_t>(y) + size_t(m.cols) * 4, img.at(0, y));
  for (size_t i = 3; i < img.px.size(); i += 4) img.px[i] = 255;
  return img;
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

nlohmann::ordered_json rect_json(const CropRect& r) {
  return {{"x", r.x}, {"y", r.y}, {"width", r.w}, {"height", r.h}};
}

}  // namespace

std::vector<LabelledFace> parse_dlib_landmarks_xml(const fs::path& xml) {
  const std::string file = xml.string();
  std::error_code ec;
  if (!fs::is_regular_file(xml, ec)) throw InputError(where(file, "", "no such file (expected dlib landmark XML)"));
  std::ifstream f(xml, std::ios::binary);
  if (!f) throw InputError(where(file, "", "cannot open file for reading"));
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw InputError(where(file, "", "cannot read file"));

  XmlScanner sc(ss.str(), file);
  std::vector<LabelledFace> faces;
  std::vector<std::string> stack;
  std::string photo;
  bool in_image = false, in_box = false;
  int box_in_image = 0;
  bool box_ignored = false;
  LabelledFace cur;
  bool any_element = false;
  XmlTag t;
  while (sc.next(t)) {
    any_element = true;
    if (t.closing) {
      if (stack.empty() || stack.back() != t.name)
        sc.fail(t.line, "unexpected </" + t.name + ">" + (stack.empty() ? "" : ", expected </" + stack.back() + ">"));
      stack.pop_back();
      if (t.name == "box" && in_box) {
        if (box_ignored) cur.has_part.fill(false);
        faces.push_back(cur);
        in_box = false;
      } else if (t.name == "image" && in_image) {
        in_image = false;
      }
      continue;
    }
    if (t.name == "image") {
      if (in_image) sc.fail(t.line, "unexpected <image> inside <image>");
      const std::string* fa = t.attr("file");
      if (!fa || fa->empty()) sc.fail(t.line, "expected a non-empty file attribute on <image>");
      photo = *fa;
      in_image = !t.self_closing;
      box_in_image = 0;
    } else if (t.name == "box") {
      if (!in_image) sc.fail(t.line, "expected <box> inside <image>");
      if (in_box) sc.fail(t.line, "unexpected <box> inside <box>");
      cur = LabelledFace();
      cur.photo = photo;
      cur.box_index = box_in_image++;
      cur.box_top = int(parse_number(sc, t, "top", false, 0));
      cur.box_left = int(parse_number(sc, t, "left", false, 0));
      cur.box_width = int(parse_number(sc, t, "width", false, 0));
      cur.box_height = int(parse_number(sc, t, "height", false, 0));
      const std::string* ig = t.attr("ignore");
      box_ignored = ig && *ig != "0" && *ig != "false";
      if (t.self_closing) {
        faces.push_back(cur);  // a box without parts
      } else {
        in_box = true;
      }
    } else if (t.name == "part") {
      if (!in_box) sc.fail(t.line, "expected <part> inside <box>");
      const std::string* nm = t.attr("name");
      if (!nm) sc.fail(t.line, "expected a name attribute on <part>");
      double x = parse_number(sc, t, "x", true, 0), y = parse_number(sc, t, "y", true, 0);
      // Other landmark schemes may name parts freely: only 0..67 are kept.
      char* e = nullptr;
      long id = std::strtol(nm->c_str(), &e, 10);
      if (!nm->empty() && e && *e == '\0' && id >= 0 && id < 68) {
        if (cur.has_part[size_t(id)]) sc.fail(t.line, "part " + *nm + " given twice in one box");
        cur.has_part[size_t(id)] = true;
        cur.parts[size_t(2 * id)] = x;
        cur.parts[size_t(2 * id + 1)] = y;
      }
    }
    if (!t.self_closing) stack.push_back(t.name);
  }
  if (!any_element) sc.fail(sc.line(), "expected XML markup (<dataset><images><image ...>), found none");
  if (!stack.empty()) sc.fail(sc.line(), "unexpected end of file, expected </" + stack.back() + ">");
  return faces;
}

ExampleSummary make_dlib_example(const fs::path& out_dir, const ExampleOptions& opt) {
  const int W = opt.width, H = opt.height;
  if (W < 6 || H < 6 || W > 16384 || H > 16384)
    throw InputError(where("example options", "width/height", "expected sides of 6..16384 pixels, got " +
                                                                  std::to_string(W) + "x" + std::to_string(H)));
  std::error_code ec;
  if (!fs::is_directory(opt.faces_dir, ec))
    throw InputError(where(opt.faces_dir.string(), "",
                           "no such directory; dlib's example faces come with the Debian package libdlib19.1 "
                           "(apt-get install libdlib19.1)"));

  const std::vector<std::string> xml_names = {"training_with_face_landmarks.xml", "testing_with_face_landmarks.xml"};
  std::vector<Face> faces;
  nlohmann::ordered_json skipped = nlohmann::ordered_json::array();
  int n_skipped = 0;
  for (const auto& xn : xml_names) {
    for (auto& lf : parse_dlib_landmarks_xml(opt.faces_dir / xn)) {
      if (!lf.has_lips()) {
        ++n_skipped;
        skipped.push_back({{"xml", xn}, {"photo", lf.photo}, {"box_index", lf.box_index},
                           {"reason", "no lip landmarks 48-67"}});
        continue;
      }
      Face f;
      f.lf = lf;
      f.xml = xn;
      f.crop = crop_for(lf, W, H, &f.lip_width);
      f.opening = inner_opening(lf, f.lip_width);
      faces.push_back(std::move(f));
    }
  }
  if (faces.size() < 2)
    throw InputError(where((opt.faces_dir / xml_names[0]).string(), "",
                           "expected at least 2 faces with lip landmarks 48-67 in the two XML files, found " +
                               std::to_string(faces.size())));

  // The query: Tom Cruise's smile when it is labelled, else the widest opening.
  size_t q = faces.size();
  for (size_t i = 0; i < faces.size() && q == faces.size(); ++i)
    if (faces[i].lf.photo == "Tom_Cruise_avp_2014_4.jpg") q = i;
  if (q == faces.size()) {
    q = 0;
    for (size_t i = 1; i < faces.size(); ++i)
      if (faces[i].opening > faces[q].opening) q = i;
  }

  // Photos, decoded once each.
  std::map<std::string, cv::Mat> photos;
  std::map<std::string, Rgba8Image> photo_px;
  auto photo_of = [&](const Face& f) -> const cv::Mat& {
    auto it = photos.find(f.lf.photo);
    if (it != photos.end()) return it->second;
    fs::path p = opt.faces_dir / f.lf.photo;
    Rgba8Image img;
    try {
      img = read_image(p);
    } catch (const InputError& e) {
      throw InputError(where((opt.faces_dir / f.xml).string(), "image file='" + f.lf.photo + "'",
                             std::string("cannot load the photo (") + e.what() + ")"));
    }
    auto& stored = photo_px[f.lf.photo] = std::move(img);
    cv::Mat m(stored.height, stored.width, CV_8UC4, stored.px.data());
    return photos.emplace(f.lf.photo, m).first->second;
  };

  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir))
    throw InputError(where(out_dir.string(), "", "cannot create the output directory"));

  // Database: every face but the query, original then mirrored.
  MouthDb db;
  db.width = W;
  db.height = H;
  nlohmann::ordered_json db_json = nlohmann::ordered_json::array();
  for (size_t i = 0; i < faces.size(); ++i) {
    if (i == q) continue;
    const Face& f = faces[i];
    cv::Mat crop = crop_mouth(photo_of(f), f.crop, W, H);
    cv::Mat mirrored;
    cv::flip(crop, mirrored, 1);
    const std::string subject = f.lf.photo + " box " + std::to_string(f.lf.box_index);
    for (int m = 0; m < 2; ++m) {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", db.count());
      Rgba8Image img = to_image(m ? mirrored : crop);
      db.entries.push_back({name, subject, m ? "mirrored" : "original"});
      db.rgba.insert(db.rgba.end(), img.px.begin(), img.px.end());
      db_json.push_back({{"file", name},
                         {"photo", f.lf.photo},
                         {"xml", f.xml},
                         {"box_index", f.lf.box_index},
                         {"mirrored", m == 1},
                         {"crop", rect_json(f.crop)}});
    }
  }
  db.frame = measure_frame(faces, q, W, H);
  write_mouth_db(out_dir / "mouth-db", db);

  // Query and its inner-mouth mask.
  const Face& qf = faces[q];
  cv::Mat qcrop = crop_mouth(photo_of(qf), qf.crop, W, H);
  write_image_atomic(out_dir / "query.png", to_image(qcrop));

  const double sx = double(W) / qf.crop.w, sy = double(H) / qf.crop.h;
  constexpr int kShift = 8;
  std::vector<cv::Point> poly;
  nlohmann::ordered_json poly_json = nlohmann::ordered_json::array();
  for (int i = 60; i < 68; ++i) {
    // cv::resize maps destination pixel u to source (u + 0.5) / s - 0.5.
    double u = (px(qf.lf, i) - qf.crop.x + 0.5) * sx - 0.5;
    double v = (py(qf.lf, i) - qf.crop.y + 0.5) * sy - 0.5;
    poly.emplace_back(round_half_up(u * (1 << kShift)), round_half_up(v * (1 << kShift)));
    poly_json.push_back({round4(u), round4(v)});
  }
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8UC1);
  std::vector<std::vector<cv::Point>> polys{poly};
  cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_8, kShift);
  CV_Assert(mask.type() == CV_8UC1 && mask.isContinuous());
  write_grey_atomic(out_dir / "mask.png", mask.cols, mask.rows, mask.data);

  ExampleSummary sum;
  sum.db_images = db.count();
  sum.faces_used = int(faces.size());
  sum.faces_skipped = n_skipped;
  sum.query_photo = qf.lf.photo;
  sum.query_box = qf.lf.box_index;
  sum.mask_pixels = cv::countNonZero(mask);

  nlohmann::ordered_json j;
  j["description"] =
      "Mouth crops of the hand-labelled faces in dlib's example photos (PASCAL VOC 2011 via dlib, "
      "package libdlib19.1, public domain); a small real stand-in for the paper's mouth database.";
  j["faces_dir"] = opt.faces_dir.string();
  j["xml_files"] = xml_names;
  j["width"] = W;
  j["height"] = H;
  j["crop_rule"] =
      "axis-aligned rectangle centred on the bounding box of landmarks 48-67, aspect width:height, width = "
      "max(outer-lip width / 0.65, lip height / 0.8 * width / height), rounded to whole photo pixels, "
      "border-replicated outside the photo, cv::resize INTER_CUBIC";
  j["lip_width_fraction"] = kLipWidthFraction;
  j["query"] = {{"file", "query.png"},
                {"mask", "mask.png"},
                {"photo", qf.lf.photo},
                {"xml", qf.xml},
                {"box_index", qf.lf.box_index},
                {"crop", rect_json(qf.crop)},
                {"outer_lip_width", round4(qf.lip_width)},
                {"inner_lip_opening", round4(qf.opening)},
                {"chosen_because", qf.lf.photo == "Tom_Cruise_avp_2014_4.jpg"
                                       ? "Tom_Cruise_avp_2014_4.jpg is labelled"
                                       : "largest inner-lip opening (polygon 60-67 area / outer-lip width^2)"},
                {"inner_lip_polygon", poly_json},
                {"mask_pixels", sum.mask_pixels}};
  j["mouth_db"] = "mouth-db";
  j["db_images"] = db.count();
  j["database"] = db_json;
  j["skipped"] = skipped;
  write_text_atomic(out_dir / "example.json", j.dump(2) + "\n");
  return sum;
}

}  // namespace im
