// Tests of the mouth database loader / writer (src/mouthdb/mouth_db.h).
// Every bad manifest must give an InputError whose one-line message names the
// file and the field.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <unistd.h>

#include "core/error.h"
#include "core/image.h"
#include "core/problems.h"
#include "mouthdb/mouth_db.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using TempDir = im::test::TempDir;

constexpr int kW = 9, kH = 7;

im::MouthDb make_db(int n, bool with_alpha = false) {
  im::MouthDb db;
  db.width = kW;
  db.height = kH;
  std::mt19937 rng(1234);
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    db.entries.push_back({name, "s" + std::to_string(i % 3), i % 2 ? "a" : "te"});
  }
  db.rgba.resize(size_t(n) * db.image_bytes());
  for (size_t i = 0; i < db.rgba.size(); ++i)
    db.rgba[i] = (i % 4 == 3 && !with_alpha) ? 255 : uint8_t(rng() & 0xff);
  db.frame = {4.5f, 3.5f, 3.0f, "the middle of these 9x7 test images"};
  return db;
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

json read_manifest(const fs::path& dir) { return json::parse(read_file(dir / "manifest.json")); }
void write_manifest(const fs::path& dir, const json& j) { write_file(dir / "manifest.json", j.dump(2)); }

// Loads and expects an InputError whose message has all `parts` and no newline.
void expect_error(const fs::path& dir, std::initializer_list<std::string> parts) {
  im::test::expect_input_error([&] { im::load_mouth_db(dir); }, parts, "load_mouth_db(" + dir.string() + ")");
}

// A valid database of n images in a temp dir, whose manifest each test edits.
struct MouthDbManifest : ::testing::Test {
  TempDir tmp;
  fs::path dir = tmp.path() / "db";
  void SetUp() override { im::write_mouth_db(dir, make_db(3)); }
  void edit(const std::function<void(json&)>& f) {
    json j = read_manifest(dir);
    f(j);
    write_manifest(dir, j);
  }
};

}  // namespace

TEST(MouthDb, RoundTripOpaque) {
  TempDir tmp;
  im::MouthDb db = make_db(5);
  im::write_mouth_db(tmp.path() / "db", db);
  EXPECT_TRUE(fs::exists(tmp.path() / "db" / "manifest.json"));
  EXPECT_TRUE(fs::exists(tmp.path() / "db" / "000004.png"));
  json j = read_manifest(tmp.path() / "db");
  EXPECT_EQ(j["format"], "innermouth-mouth-db");
  EXPECT_EQ(j["version"], 2);  // version 2 since the database owns its frame (issue 10)
  EXPECT_EQ(j["width"], kW);
  EXPECT_EQ(j["height"], kH);
  ASSERT_EQ(j["images"].size(), 5u);
  EXPECT_EQ(j["images"][2]["file"], "000002.png");

  im::MouthDb back = im::load_mouth_db(tmp.path() / "db");
  EXPECT_EQ(back.width, kW);
  EXPECT_EQ(back.height, kH);
  ASSERT_EQ(back.count(), 5);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(back.entries[i].file, db.entries[i].file);
    EXPECT_EQ(back.entries[i].subject, db.entries[i].subject);
    EXPECT_EQ(back.entries[i].label, db.entries[i].label);
  }
  EXPECT_EQ(back.rgba, db.rgba);
  EXPECT_EQ(back.dir, tmp.path() / "db");
  im::MouthDbView v = im::view(back);
  EXPECT_EQ(v.count, 5);
  EXPECT_EQ(v.image(3), back.image(3));
}

TEST(MouthDb, RoundTripWithAlphaAndManyImages) {
  TempDir tmp;
  im::MouthDb db = make_db(37, true);  // more images than threads
  im::write_mouth_db(tmp.path() / "db", db);
  im::MouthDb back = im::load_mouth_db(tmp.path() / "db");
  ASSERT_EQ(back.count(), 37);
  EXPECT_EQ(back.rgba, db.rgba);
}

TEST(MouthDb, SubjectAndLabelOptionalAndSubdirectoriesAllowed) {
  TempDir tmp;
  im::MouthDb db = make_db(2);
  db.entries[1].file = "sub/dir/x.png";
  im::write_mouth_db(tmp.path(), db);
  json j = read_manifest(tmp.path());
  j["images"][0].erase("subject");
  j["images"][0].erase("label");
  j["extra_key"] = "more keys may be added";
  write_manifest(tmp.path(), j);
  im::MouthDb back = im::load_mouth_db(tmp.path());
  ASSERT_EQ(back.count(), 2);
  EXPECT_EQ(back.entries[0].subject, "");
  EXPECT_EQ(back.entries[0].label, "");
  EXPECT_EQ(back.entries[1].file, "sub/dir/x.png");
  EXPECT_EQ(back.rgba, db.rgba);
}

// Streamed in batches, a directory and its pack give the images load gives.
TEST(MouthDb, StreamedBatchesAreTheLoadedImages) {
  TempDir tmp;
  const im::MouthDb db = make_db(11);
  im::write_mouth_db(tmp.path() / "db", db);
  std::string out;
  ASSERT_EQ(im::test::run_shell(std::string(INNERMOUTH_CLI) + " db pack \"" + (tmp.path() / "db").string() +
                                    "\" --out \"" + (tmp.path() / "db.pack").string() + "\"",
                                out),
            0)
      << out;
  for (const fs::path& p : {tmp.path() / "db", tmp.path() / "db.pack"}) {
    std::vector<uint8_t> got;
    std::vector<int> firsts;
    const im::MouthDb head = im::stream_mouth_db(p, 4, [&](int first, const im::MouthDbView& b) {
      firsts.push_back(first);
      EXPECT_LE(b.count, 4);
      got.insert(got.end(), b.rgba, b.rgba + b.image_bytes() * size_t(b.count));
    });
    EXPECT_EQ(firsts, (std::vector<int>{0, 4, 8})) << p;
    EXPECT_EQ(head.count(), 11) << p;
    EXPECT_TRUE(head.rgba.empty());
    EXPECT_TRUE(got == db.rgba) << p;
  }
  fs::remove(tmp.path() / "db" / "000007.png");
  im::test::expect_input_error([&] { im::stream_mouth_db(tmp.path() / "db", 4, [](int, const im::MouthDbView&) {}); },
                               {"000007.png"}, "stream_mouth_db with an image missing");
}

TEST(MouthDb, MissingDirectory) {
  TempDir tmp;
  expect_error(tmp.path() / "nope", {"nope", "manifest.json", "does not exist"});
}

TEST(MouthDb, DirectoryIsAFile) {
  TempDir tmp;
  write_file(tmp.path() / "f", "x");
  expect_error(tmp.path() / "f", {"f", "not an innermouth pack"});  // a file is read as a pack
}

TEST(MouthDb, MissingManifest) {
  TempDir tmp;
  expect_error(tmp.path(), {"manifest.json", "no such file"});
}

TEST_F(MouthDbManifest, UnparseableJson) {
  write_file(dir / "manifest.json", "{\"format\": \"innermouth-mouth-db\",\n \"version\": }");
  expect_error(dir, {"manifest.json", "invalid JSON at byte", "parse error"});
}

TEST_F(MouthDbManifest, TopLevelNotObject) {
  write_file(dir / "manifest.json", "[1, 2]");
  expect_error(dir, {"manifest.json", "expected a JSON object"});
}

TEST_F(MouthDbManifest, WrongFormat) {
  edit([](json& j) { j["format"] = "something-else"; });
  expect_error(dir, {"manifest.json", ": format:", "innermouth-mouth-db", "something-else"});
}

TEST_F(MouthDbManifest, MissingFormat) {
  edit([](json& j) { j.erase("format"); });
  expect_error(dir, {"manifest.json", ": format:", "missing"});
}

TEST_F(MouthDbManifest, WrongVersion) {
  edit([](json& j) { j["version"] = 3; });  // 1 and 2 are read since issue 10
  expect_error(dir, {"manifest.json", ": version:", "expected 1 or 2, got 3"});
}

// --- the database's frame (manifest version 2) --------------------------------

TEST(MouthDb, FrameRoundTripsAndVersion1ReadsTheOldConvention) {
  TempDir tmp;
  im::MouthDb db = make_db(3);
  db.frame = {4.25f, 3.0f, 2.5f, "by hand"};
  im::write_mouth_db(tmp.path() / "db", db);
  const json j = read_manifest(tmp.path() / "db");
  EXPECT_EQ(j["frame"]["mouth_centre"], json::array({4.25, 3.0}));
  EXPECT_EQ(j["frame"]["mouth_half_width"], 2.5);
  EXPECT_EQ(j["frame"]["measured"], "by hand");
  for (const im::MouthDb& back :
       {im::load_mouth_db(tmp.path() / "db"), im::load_mouth_db_manifest(tmp.path() / "db")}) {
    EXPECT_EQ(back.version, 2);
    EXPECT_EQ(back.frame.centre_x, 4.25f);
    EXPECT_EQ(back.frame.centre_y, 3.0f);
    EXPECT_EQ(back.frame.half_width, 2.5f);
    EXPECT_EQ(back.frame.measured, "by hand");
  }
  EXPECT_TRUE(im::load_mouth_db_manifest(tmp.path() / "db").rgba.empty());  // no image read
  // Version 1: no frame; it reads as centre (120.5, 93), half width 62 (method.md), a "frame" key ignored.
  json v1 = j;
  v1["version"] = 1;
  v1["frame"] = "ignored in version 1";
  write_manifest(tmp.path() / "db", v1);
  const im::MouthDb old = im::load_mouth_db(tmp.path() / "db");
  EXPECT_EQ(old.version, 1);
  EXPECT_EQ(old.frame.centre_x, 120.5f);
  EXPECT_EQ(old.frame.centre_y, 93.0f);
  EXPECT_EQ(old.frame.half_width, 62.0f);
}

TEST_F(MouthDbManifest, FrameMissingOrMalformed) {
  edit([](json& j) { j.erase("frame"); });
  expect_error(dir, {"manifest.json", ": frame:", "missing", "version 2"});
  edit([](json& j) { j["frame"] = json::array({1, 2}); });
  expect_error(dir, {"manifest.json", ": frame:", "expected an object"});
  edit([](json& j) { j["frame"] = {{"mouth_half_width", 3}}; });
  expect_error(dir, {"manifest.json", ": frame.mouth_centre:", "missing"});
  edit([](json& j) { j["frame"] = {{"mouth_centre", {1, "2"}}, {"mouth_half_width", 3}}; });
  expect_error(dir, {"manifest.json", ": frame.mouth_centre:", "two numbers"});
  edit([](json& j) { j["frame"] = {{"mouth_centre", {10, 2}}, {"mouth_half_width", 3}}; });  // images are 9x7
  expect_error(dir, {"manifest.json", ": frame.mouth_centre:", "inside the 9x7 images", "[10,2]"});
  edit([](json& j) { j["frame"] = {{"mouth_centre", {4, 2}}}; });
  expect_error(dir, {"manifest.json", ": frame.mouth_half_width:", "missing"});
  for (json bad : {json(0), json(-1), json(9.5), json("3")}) {
    SCOPED_TRACE(bad.dump());
    edit([&](json& j) { j["frame"] = {{"mouth_centre", {4, 2}}, {"mouth_half_width", bad}}; });
    expect_error(dir, {"manifest.json", ": frame.mouth_half_width:", "positive number", "at most the image width 9"});
  }
  edit([](json& j) { j["frame"] = {{"mouth_centre", {4, 2}}, {"mouth_half_width", 3}, {"measured", 5}}; });
  expect_error(dir, {"manifest.json", ": frame.measured:", "string"});
}

TEST_F(MouthDbManifest, CheckReportsEveryFrameProblem) {
  edit([](json& j) { j["frame"] = {{"mouth_centre", {-1, 2}}, {"mouth_half_width", 0}, {"measured", 1}}; });
  im::Problems p(im::Problems::Mode::kCollectAll);
  im::check_mouth_db(dir, p);
  const auto lines = p.lines();
  ASSERT_EQ(lines.size(), 3u) << testing::PrintToString(lines);
  EXPECT_NE(lines[0].find("frame.mouth_centre"), std::string::npos);
  EXPECT_NE(lines[1].find("frame.mouth_half_width"), std::string::npos);
  EXPECT_NE(lines[2].find("frame.measured"), std::string::npos);
}

TEST(MouthDb, WriteRefusesAFrameOutsideTheImages) {
  TempDir tmp;
  im::MouthDb db = make_db(2);
  db.frame = {};  // version 1's (120.5, 93) does not fit 9x7 images
  im::test::expect_input_error([&] { im::write_mouth_db(tmp.path() / "a", db); },
                               {"frame.mouth_centre", "outside the 9x7 images"}, "write_mouth_db");
  db.frame = {4, 3, 0, ""};
  im::test::expect_input_error([&] { im::write_mouth_db(tmp.path() / "b", db); }, {"frame.mouth_half_width"},
                               "write_mouth_db");
  EXPECT_FALSE(fs::exists(tmp.path() / "a" / "manifest.json"));
}

TEST_F(MouthDbManifest, VersionNotInteger) {
  edit([](json& j) { j["version"] = "1"; });
  expect_error(dir, {"manifest.json", ": version:", "expected 1"});
}

TEST_F(MouthDbManifest, MissingVersion) {
  edit([](json& j) { j.erase("version"); });
  expect_error(dir, {"manifest.json", ": version:", "missing"});
}

TEST_F(MouthDbManifest, MissingWidthAndHeight) {
  edit([](json& j) { j.erase("width"); });
  expect_error(dir, {"manifest.json", ": width:", "missing"});
  edit([](json& j) { j["width"] = kW; j.erase("height"); });
  expect_error(dir, {"manifest.json", ": height:", "missing"});
}

TEST_F(MouthDbManifest, WidthHeightNotPositiveIntegers) {
  for (json bad : {json(-3), json(0), json(241.5), json("241"), json(nullptr)}) {
    SCOPED_TRACE(bad.dump());
    edit([&](json& j) { j["width"] = bad; j["height"] = kH; });
    expect_error(dir, {"manifest.json", ": width:", "positive integer"});
    edit([&](json& j) { j["width"] = kW; j["height"] = bad; });
    expect_error(dir, {"manifest.json", ": height:", "positive integer"});
  }
}

TEST_F(MouthDbManifest, WidthHeightSmallerThanOnePatch) {
  edit([](json& j) { j["width"] = 5; });
  expect_error(dir, {"manifest.json", ": width:", "at least 6", "got 5"});
  edit([](json& j) { j["width"] = kW; j["height"] = 1; });
  expect_error(dir, {"manifest.json", ": height:", "at least 6", "got 1"});
}

TEST_F(MouthDbManifest, ImagesMissing) {
  edit([](json& j) { j.erase("images"); });
  expect_error(dir, {"manifest.json", ": images:", "missing"});
}

TEST_F(MouthDbManifest, ImagesNotArray) {
  edit([](json& j) { j["images"] = json::object(); });
  expect_error(dir, {"manifest.json", ": images:", "expected an array"});
}

TEST_F(MouthDbManifest, ZeroImages) {
  edit([](json& j) { j["images"] = json::array(); });
  expect_error(dir, {"manifest.json", ": images:", "zero images"});
}

TEST_F(MouthDbManifest, EntryNotObject) {
  edit([](json& j) { j["images"][1] = "000001.png"; });
  expect_error(dir, {"manifest.json", ": images[1]:", "expected an object"});
}

TEST_F(MouthDbManifest, EntryWithoutFile) {
  edit([](json& j) { j["images"][1].erase("file"); });
  expect_error(dir, {"manifest.json", "images[1].file", "missing"});
}

TEST_F(MouthDbManifest, EntryFileNotString) {
  edit([](json& j) { j["images"][2]["file"] = 7; });
  expect_error(dir, {"manifest.json", "images[2].file", "expected a file name string"});
}

TEST_F(MouthDbManifest, EntryFileEmpty) {
  edit([](json& j) { j["images"][2]["file"] = ""; });
  expect_error(dir, {"manifest.json", "images[2].file", "non-empty"});
}

TEST_F(MouthDbManifest, SubjectNotString) {
  edit([](json& j) { j["images"][1]["subject"] = 3; });
  expect_error(dir, {"manifest.json", "images[1].subject", "expected a string"});
}

TEST_F(MouthDbManifest, LabelNotString) {
  edit([](json& j) { j["images"][0]["label"] = json::array({"a"}); });
  expect_error(dir, {"manifest.json", "images[0].label", "expected a string"});
}

TEST_F(MouthDbManifest, AbsolutePath) {
  std::string abs = (dir / "000001.png").string();
  edit([&](json& j) { j["images"][1]["file"] = abs; });
  expect_error(dir, {"manifest.json", "images[1].file", "absolute"});
}

TEST_F(MouthDbManifest, DotDotLeavesDirectory) {
  fs::copy_file(dir / "000001.png", tmp.path() / "outside.png");
  edit([](json& j) { j["images"][1]["file"] = "../outside.png"; });
  expect_error(dir, {"manifest.json", "images[1].file", "inside the database directory"});
  edit([](json& j) { j["images"][1]["file"] = "sub/../../outside.png"; });
  expect_error(dir, {"manifest.json", "images[1].file", "inside the database directory"});
}

TEST_F(MouthDbManifest, DotDotStayingInsideIsFine) {
  fs::create_directories(dir / "sub");
  edit([](json& j) { j["images"][1]["file"] = "sub/../000001.png"; });
  EXPECT_EQ(im::load_mouth_db(dir).count(), 3);
}

TEST_F(MouthDbManifest, SymlinkResolvingOutside) {
  fs::copy_file(dir / "000001.png", tmp.path() / "outside.png");
  fs::create_symlink(tmp.path() / "outside.png", dir / "link.png");
  edit([](json& j) { j["images"][1]["file"] = "link.png"; });
  expect_error(dir, {"manifest.json", "images[1].file", "resolves to", "outside.png"});
  // A symlinked directory leading outside is caught too.
  fs::create_directories(tmp.path() / "elsewhere");
  fs::copy_file(dir / "000001.png", tmp.path() / "elsewhere" / "x.png");
  fs::create_directory_symlink(tmp.path() / "elsewhere", dir / "linkdir");
  edit([](json& j) { j["images"][1]["file"] = "linkdir/x.png"; });
  expect_error(dir, {"manifest.json", "images[1].file", "resolves to"});
}

TEST_F(MouthDbManifest, DuplicatedFile) {
  edit([](json& j) { j["images"][2]["file"] = "000000.png"; });
  expect_error(dir, {"manifest.json", "images[2].file", "images[0].file", "once"});
  edit([](json& j) { j["images"][2]["file"] = "./000001.png"; });
  expect_error(dir, {"manifest.json", "images[2].file", "images[1].file"});
}

TEST_F(MouthDbManifest, MissingImage) {
  fs::remove(dir / "000001.png");
  expect_error(dir, {"manifest.json", "images[1].file", "000001.png", "no such file"});
}

TEST_F(MouthDbManifest, CorruptImage) {
  write_file(dir / "000002.png", "\x89PNG\r\n\x1a\n this is not really a png");
  expect_error(dir, {"manifest.json", "images[2].file", "000002.png", "truncated PNG"});
}

TEST_F(MouthDbManifest, TruncatedImage) {
  const std::string good = read_file(dir / "000001.png");
  write_file(dir / "000001.png", good.substr(0, good.size() / 2));
  expect_error(dir, {"manifest.json", "images[1].file", "000001.png", "cannot"});
}

TEST_F(MouthDbManifest, ImageBombIsRefusedFromItsHeader) {
  // 100,000 x 100,000 pixels would be 40 GB of RGBA: refused before decoding.
  write_file(dir / "000002.png", im::test::png_declaring(100000, 100000));
  expect_error(dir, {"manifest.json", "images[2].file", "000002.png", "100000x100000"});
}

TEST_F(MouthDbManifest, ImageIsADirectory) {
  fs::remove(dir / "000001.png");
  fs::create_directories(dir / "000001.png");
  expect_error(dir, {"manifest.json", "images[1].file", "000001.png"});
}

TEST_F(MouthDbManifest, WrongImageSize) {
  im::write_image_atomic(dir / "000001.png", im::Rgba8Image(kW - 1, kH));
  expect_error(dir, {"manifest.json", "images[1].file", "000001.png",
                     "expected " + std::to_string(kW) + "x" + std::to_string(kH) + ", got " +
                         std::to_string(kW - 1) + "x" + std::to_string(kH)});
}

TEST(MouthDb, LowestFailingImageIsReported) {
  TempDir tmp;
  im::write_mouth_db(tmp.path(), make_db(64));
  fs::remove(tmp.path() / "000040.png");
  write_file(tmp.path() / "000063.png", "junk");
  im::write_image_atomic(tmp.path() / "000017.png", im::Rgba8Image(kW, kH + 1));
  for (int rep = 0; rep < 5; ++rep) expect_error(tmp.path(), {"images[17].file", "000017.png", "got 9x8"});
}

TEST(MouthDb, WriteRejectsBadInput) {
  TempDir tmp;
  im::MouthDb db = make_db(2);
  db.rgba.pop_back();
  EXPECT_THROW(im::write_mouth_db(tmp.path() / "a", db), im::InputError);
  db = make_db(2);
  db.entries[1].file = "../escape.png";
  EXPECT_THROW(im::write_mouth_db(tmp.path() / "b", db), im::InputError);
  EXPECT_FALSE(fs::exists(tmp.path() / "escape.png"));
  db = make_db(2);
  db.entries[1].file = db.entries[0].file;
  EXPECT_THROW(im::write_mouth_db(tmp.path() / "c", db), im::InputError);
  db = make_db(0);
  EXPECT_THROW(im::write_mouth_db(tmp.path() / "d", db), im::InputError);
}

TEST(MouthDb, WriteLeavesNoTemporaryFiles) {
  TempDir tmp;
  im::write_mouth_db(tmp.path(), make_db(4));
  int n = 0;
  for (auto& e : fs::directory_iterator(tmp.path())) {
    ++n;
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
  EXPECT_EQ(n, 5);
}
