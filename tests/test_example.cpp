// Tests of the real example builder (src/example/dlib_example.h): dlib's
// labelled example faces -> mouth database + query + mask, and its XML parser.
#include <gtest/gtest.h>

#include "test_support.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "core/error.h"
#include "core/image.h"
#include "example/dlib_example.h"
#include "mouthdb/mouth_db.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using TempDir = im::test::TempDir;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

const fs::path kFaces = im::ExampleOptions().faces_dir;

bool have_faces() {
  return fs::is_regular_file(kFaces / "training_with_face_landmarks.xml") &&
         fs::is_regular_file(kFaces / "testing_with_face_landmarks.xml");
}

using im::test::expect_input_error;

// A synthetic face's <box> with a mouth at (cx, cy): outer lips on an ellipse
// of half-width rx, inner lips on a smaller one; a quote character to use.
std::string box_xml(double cx, double cy, double rx, double ry, char q = '\'') {
  std::ostringstream s;
  s << "    <box top=" << q << int(cy - 3 * rx) << q << " left=" << q << int(cx - 2 * rx) << q << " width=" << q
    << int(4 * rx) << q << " height=" << q << int(4 * rx) << q << ">\n";
  s << "      <part name=" << q << "08" << q << " x=" << q << cx << q << " y=" << q << cy + 2 * rx << q << "/>\n";
  for (int i = 0; i < 12; ++i) {
    double a = std::numbers::pi - 2 * std::numbers::pi * i / 12;
    s << "      <part name=" << q << 48 + i << q << " x=" << q << std::lround(cx + rx * std::cos(a)) << q << " y=" << q
      << std::lround(cy - ry * std::sin(a)) << q << "/>\n";
  }
  for (int i = 0; i < 8; ++i) {
    double a = std::numbers::pi - 2 * std::numbers::pi * i / 8;
    s << "      <part name=" << q << 60 + i << q << " x=" << q << std::lround(cx + 0.7 * rx * std::cos(a)) << q
      << " y=" << q << std::lround(cy - 0.4 * ry * std::sin(a)) << q << "/>\n";
  }
  s << "    </box>\n";
  return s.str();
}

// A small faces directory: one 200x150 photo with three labelled mouths (one
// on the photo's edge), a box without parts, and a second XML file.
void make_synthetic_faces(const fs::path& dir) {
  fs::create_directories(dir);
  im::Rgba8Image img(200, 150);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(x);
      p[1] = uint8_t(y);
      p[2] = uint8_t((x * y) & 255);
      p[3] = 255;
    }
  im::write_image_atomic(dir / "photo.png", img);
  std::string train = "<?xml version='1.0' encoding='ISO-8859-1'?>\n<dataset>\n<!-- a <comment> -->\n<images>\n"
                      "  <image file='photo.png' width='200' height='150'>\n" +
                      box_xml(50, 40, 12, 6) + "    <box top='1' left='2' width='3' height='4'/>\n" +
                      box_xml(150, 100, 20, 12, '"') + "  </image>\n</images>\n</dataset>\n";
  std::string test = "<dataset><images>\n  <image file=\"photo.png\">\n" + box_xml(5, 145, 10, 8) +
                     "    <box top='0' left='0' width='9' height='9'></box>\n  </image>\n</images></dataset>\n";
  write_file(dir / "training_with_face_landmarks.xml", train);
  write_file(dir / "testing_with_face_landmarks.xml", test);
}

}  // namespace

TEST(DlibExample, BuildsRealExample) {
  if (!have_faces()) GTEST_SKIP() << kFaces << " missing (package libdlib19.1)";
  TempDir tmp;
  im::ExampleSummary s = im::make_dlib_example(tmp.path());
  EXPECT_GE(s.db_images, 20);
  EXPECT_EQ(s.db_images, 2 * (s.faces_used - 1));
  EXPECT_FALSE(s.query_photo.empty());
  EXPECT_GE(s.query_box, 0);

  im::Rgba8Image q = im::read_image(tmp.path() / "query.png");
  EXPECT_EQ(q.width, 241);
  EXPECT_EQ(q.height, 201);

  std::vector<uint8_t> mask = im::read_mask(tmp.path() / "mask.png", 241, 201);
  int on = 0;
  for (int y = 0; y < 201; ++y)
    for (int x = 0; x < 241; ++x) {
      uint8_t v = mask[size_t(y) * 241 + x];
      EXPECT_TRUE(v == 0 || v == 255);
      if (v) {
        ++on;
        // Inside the image, away from its border.
        EXPECT_TRUE(x > 0 && y > 0 && x < 240 && y < 200) << x << "," << y;
      }
    }
  EXPECT_GT(on, 200);
  EXPECT_LT(on, 241 * 201 / 2);
  EXPECT_EQ(on, s.mask_pixels);

  im::MouthDb db = im::load_mouth_db(tmp.path() / "mouth-db");
  EXPECT_EQ(db.count(), s.db_images);
  EXPECT_EQ(db.width, 241);
  EXPECT_EQ(db.height, 201);
  for (int i = 0; i < db.count(); i += 2) {
    EXPECT_EQ(db.entries[i].label, "original");
    EXPECT_EQ(db.entries[i + 1].label, "mirrored");
    EXPECT_EQ(db.entries[i].subject, db.entries[i + 1].subject);
    EXPECT_NE(db.entries[i].subject.find(".jpg box "), std::string::npos) << db.entries[i].subject;
    // The query is not in the database.
    EXPECT_NE(db.entries[i].subject, s.query_photo + " box " + std::to_string(s.query_box));
    // Mirror image, pixel for pixel.
    const uint8_t* a = db.image(i);
    const uint8_t* b = db.image(i + 1);
    for (int y = 0; y < 201; y += 20)
      for (int x = 0; x < 241; x += 7)
        for (int c = 0; c < 4; ++c)
          ASSERT_EQ(a[(size_t(y) * 241 + x) * 4 + c], b[(size_t(y) * 241 + (240 - x)) * 4 + c]);
  }

  json j = json::parse(slurp(tmp.path() / "example.json"));
  EXPECT_EQ(j["db_images"], s.db_images);
  EXPECT_EQ(j["query"]["photo"], s.query_photo);
  EXPECT_EQ(j["query"]["box_index"], s.query_box);
  EXPECT_EQ(j["database"].size(), size_t(s.db_images));
  EXPECT_EQ(j["query"]["inner_lip_polygon"].size(), 8u);
  EXPECT_GT(j["query"]["crop"]["width"].get<int>(), 0);
}

TEST(DlibExample, QueryIsAnOpenMouth) {
  if (!have_faces()) GTEST_SKIP() << kFaces << " missing (package libdlib19.1)";
  TempDir tmp;
  im::ExampleSummary s = im::make_dlib_example(tmp.path());
  // Tom_Cruise_avp_2014_4.jpg is not labelled in dlib 19.24's XML files; the
  // face with the largest inner-lip opening is then chosen.
  json j = json::parse(slurp(tmp.path() / "example.json"));
  double opening = j["query"]["inner_lip_opening"];
  EXPECT_GT(opening, 0.1);  // a clearly open mouth (area / width^2)
  EXPECT_GT(s.mask_pixels, 241 * 201 / 20);
}

TEST(DlibExample, Deterministic) {
  if (!have_faces()) GTEST_SKIP() << kFaces << " missing (package libdlib19.1)";
  TempDir a, b;
  im::ExampleSummary sa = im::make_dlib_example(a.path());
  im::ExampleSummary sb = im::make_dlib_example(b.path());
  EXPECT_EQ(sa.db_images, sb.db_images);
  EXPECT_EQ(sa.query_photo, sb.query_photo);
  for (const char* f : {"mouth-db/manifest.json", "query.png", "mask.png", "example.json", "mouth-db/000000.png",
                        "mouth-db/000001.png"}) {
    std::string x = slurp(a.path() / f), y = slurp(b.path() / f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_TRUE(x == y) << f << " differs between two runs";
  }
  // Re-running into the same directory gives the same bytes too.
  std::string before = slurp(a.path() / "query.png");
  im::make_dlib_example(a.path());
  EXPECT_TRUE(before == slurp(a.path() / "query.png"));
}

TEST(DlibExample, MissingFacesDirNamesPackage) {
  TempDir tmp;
  im::ExampleOptions opt;
  opt.faces_dir = tmp.path() / "no-faces-here";
  expect_input_error([&] { im::make_dlib_example(tmp.path() / "out", opt); }, {"no-faces-here", "libdlib19.1"});
}

TEST(DlibExample, MissingXmlNamesFile) {
  TempDir tmp;
  make_synthetic_faces(tmp.path() / "faces");
  fs::remove(tmp.path() / "faces" / "testing_with_face_landmarks.xml");
  im::ExampleOptions opt;
  opt.faces_dir = tmp.path() / "faces";
  expect_input_error([&] { im::make_dlib_example(tmp.path() / "out", opt); },
                     {"testing_with_face_landmarks.xml", "no such file"});
}

TEST(DlibExample, MalformedXmlNamesFileAndLine) {
  TempDir tmp;
  const fs::path x = tmp.path() / "bad.xml";
  write_file(x, "<dataset>\n<images>\n<image file='a.jpg'>\n<box top='1'>\n<part name='48' x='1' y=2/>\n");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "line 5", "quoted value"});
  write_file(x, "<dataset>\n<images>\n<image file='a.jpg'>\n</images>\n");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "line 4", "expected </image>"});
  write_file(x, "<dataset><images><image file='a.jpg'><box><part name='48' x='1'/></box></image></images></dataset>");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "line 1", "attribute y"});
  write_file(x, "<dataset><images><image file='a.jpg'><box><part name='48' x='1' y='abc'/></box></image></images>"
                "</dataset>");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "expected a number for y"});
  write_file(x, "<dataset><images><image file='a.jpg'>\n<box>\n<part name='48' x='1' y='2'/>\n"
                "<part name='48' x='1' y='2'/></box></image></images></dataset>");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "line 4", "twice"});
  write_file(x, "<dataset><images><box/></images></dataset>");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "inside <image>"});
  write_file(x, "<dataset><!-- never closed ");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "unterminated comment"});
  write_file(x, "not xml at all");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml", "found none"});
  write_file(x, "");
  expect_input_error([&] { im::parse_dlib_landmarks_xml(x); }, {"bad.xml"});
  expect_input_error([&] { im::parse_dlib_landmarks_xml(tmp.path() / "absent.xml"); }, {"absent.xml", "no such file"});
}

TEST(DlibExample, ParsesDlibXml) {
  TempDir tmp;
  make_synthetic_faces(tmp.path());
  auto faces = im::parse_dlib_landmarks_xml(tmp.path() / "training_with_face_landmarks.xml");
  ASSERT_EQ(faces.size(), 3u);
  EXPECT_EQ(faces[0].photo, "photo.png");
  EXPECT_EQ(faces[0].box_index, 0);
  EXPECT_TRUE(faces[0].has_lips());
  EXPECT_TRUE(faces[0].has_part[8]);
  EXPECT_FALSE(faces[0].has_part[0]);
  EXPECT_DOUBLE_EQ(faces[0].parts[2 * 8], 50.0);
  EXPECT_DOUBLE_EQ(faces[0].parts[2 * 48], 38.0);  // 50 - 12
  EXPECT_DOUBLE_EQ(faces[0].parts[2 * 48 + 1], 40.0);
  EXPECT_EQ(faces[1].box_index, 1);  // self-closing box without parts
  EXPECT_FALSE(faces[1].has_lips());
  EXPECT_EQ(faces[1].box_top, 1);
  EXPECT_EQ(faces[1].box_left, 2);
  EXPECT_EQ(faces[1].box_width, 3);
  EXPECT_EQ(faces[1].box_height, 4);
  EXPECT_EQ(faces[2].box_index, 2);  // double quotes
  EXPECT_TRUE(faces[2].has_lips());
  EXPECT_DOUBLE_EQ(faces[2].parts[2 * 54], 170.0);

  // Entities, unknown elements and part names outside 0..67 are tolerated.
  write_file(tmp.path() / "x.xml",
             "<dataset><name>a &amp; b</name><images><image file='a&amp;b.jpg'><box top='1' left='2' width='3' "
             "height='4'><label>x</label><part name='99' x='1' y='1'/><part name='nose' x='1' y='1'/>"
             "<part name='60' x='1.5' y='2.25'/></box></image></images></dataset>");
  faces = im::parse_dlib_landmarks_xml(tmp.path() / "x.xml");
  ASSERT_EQ(faces.size(), 1u);
  EXPECT_EQ(faces[0].photo, "a&b.jpg");
  EXPECT_TRUE(faces[0].has_part[60]);
  EXPECT_DOUBLE_EQ(faces[0].parts[2 * 60 + 1], 2.25);
  EXPECT_FALSE(faces[0].has_lips());
}

TEST(DlibExample, SyntheticFacesEndToEnd) {
  TempDir tmp;
  make_synthetic_faces(tmp.path() / "faces");
  im::ExampleOptions opt;
  opt.faces_dir = tmp.path() / "faces";
  opt.width = 60;
  opt.height = 50;
  im::ExampleSummary s = im::make_dlib_example(tmp.path() / "out", opt);
  EXPECT_EQ(s.faces_used, 3);
  EXPECT_EQ(s.faces_skipped, 2);
  EXPECT_EQ(s.db_images, 4);
  EXPECT_EQ(s.query_photo, "photo.png");
  im::Rgba8Image q = im::read_image(tmp.path() / "out" / "query.png");
  EXPECT_EQ(q.width, 60);
  EXPECT_EQ(q.height, 50);
  auto mask = im::read_mask(tmp.path() / "out" / "mask.png", 60, 50);
  int on = 0;
  for (auto v : mask) on += v > 127;
  EXPECT_GT(on, 0);
  EXPECT_EQ(on, s.mask_pixels);
  im::MouthDb db = im::load_mouth_db(tmp.path() / "out" / "mouth-db");
  EXPECT_EQ(db.count(), 4);
  EXPECT_EQ(db.width, 60);

  json j = json::parse(slurp(tmp.path() / "out" / "example.json"));
  EXPECT_EQ(j["skipped"].size(), 2u);
  // The crop is centred on the mouth and 1 / 0.65 of the outer-lip width.
  for (const auto& e : j["database"]) {
    int w = e["crop"]["width"], h = e["crop"]["height"];
    EXPECT_NEAR(double(h) / w, 50.0 / 60.0, 0.05);
  }
  // The face on the photo's corner (testing XML) crops with border
  // replication: its crop rectangle leaves the photo.
  bool corner = false;
  for (const auto& e : j["database"])
    if (e["xml"] == "testing_with_face_landmarks.xml") corner = e["crop"]["x"].get<int>() < 0;
  if (j["query"]["xml"] == "testing_with_face_landmarks.xml") corner = j["query"]["crop"]["x"].get<int>() < 0;
  EXPECT_TRUE(corner);
}

TEST(DlibExample, MissingPhotoNamesXmlAndPhoto) {
  TempDir tmp;
  make_synthetic_faces(tmp.path());
  fs::remove(tmp.path() / "photo.png");
  im::ExampleOptions opt;
  opt.faces_dir = tmp.path();
  expect_input_error([&] { im::make_dlib_example(tmp.path() / "out", opt); },
                     {"training_with_face_landmarks.xml", "photo.png", "no such file"});
}

TEST(DlibExample, RejectsBadSize) {
  TempDir tmp;
  im::ExampleOptions opt;
  opt.width = 5;
  EXPECT_THROW(im::make_dlib_example(tmp.path(), opt), im::InputError);
}
