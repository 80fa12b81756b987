// Packed databases (src/pack/pack.h): round trip, and every way a pack can be
// wrong is refused with a one-line error naming the file and the field.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/problems.h"
#include "mouthdb/mouth_db.h"
#include "pack/pack.h"
#include "test_support.h"

namespace fs = std::filesystem;
using im::test::TempDir;

namespace {

im::MouthDb small_db(int n, int w, int h, uint64_t seed) {
  im::MouthDb db;
  db.width = w;
  db.height = h;
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    std::string subject = "s";
    subject += std::to_string(i % 3);  // (append: GCC 12 -Wrestrict false positive on "s" + string)
    db.entries.push_back({name, subject, i % 2 ? "a" : "θe"});
  }
  db.rgba = im::test::noise(size_t(n) * db.image_bytes(), seed);
  for (size_t i = 3; i < db.rgba.size(); i += 4) db.rgba[i] = 255;  // PNG round trip keeps alpha
  db.frame = {w / 2.0f, h / 2.0f, w / 4.0f, "the middle of these small test images"};
  return db;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
void write_file(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << s;
}

// Writes a pack of a small database directory and returns its path.
fs::path make_pack(const TempDir& t, const im::MouthDb& db) {
  im::write_mouth_db(t.path() / "db", db);
  const fs::path out = t.path() / "db.impack";
  im::write_pack(out, im::PackKind::kMouthDb, im::read_db_manifest(t.path() / "db"), db.width, db.height,
                 db.count(), db.data());
  return out;
}

void expect_refused(const fs::path& p, std::initializer_list<std::string> parts) {
  std::vector<std::string> all(parts);
  all.push_back(p.string());
  im::test::expect_input_error([&] { im::load_mouth_db(p); }, all, "load_mouth_db(" + p.string() + ")");
}

}  // namespace

TEST(Pack, RoundTripIsMappedAndBitExact) {
  TempDir t("pack");
  const im::MouthDb db = small_db(37, 41, 23, 1);  // awkward sizes
  const fs::path p = make_pack(t, db);
  const im::MouthDb back = im::load_mouth_db(p);
  ASSERT_EQ(back.count(), 37);
  EXPECT_EQ(back.width, 41);
  EXPECT_EQ(back.height, 23);
  EXPECT_TRUE(back.rgba.empty());
  ASSERT_NE(back.mapped, nullptr);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(back.mapped) % im::kPackAlign, 0u);
  EXPECT_EQ(std::memcmp(back.data(), db.data(), db.rgba.size()), 0);
  EXPECT_EQ(back.entries[1].label, "a");
  EXPECT_EQ(back.entries[2].label, "θe");
  EXPECT_EQ(back.entries[4].subject, "s1");
  // The view the search takes points into the mapping.
  EXPECT_EQ(im::view(back).rgba, back.mapped);
  // No temporary file is left beside it.
  for (const auto& e : fs::directory_iterator(t.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Pack, SameDirectorySameBytes) {
  TempDir t("pack");
  const im::MouthDb db = small_db(5, 12, 9, 2);
  const fs::path p = make_pack(t, db);
  const std::string a = read_file(p);
  im::write_pack(t.path() / "again.impack", im::PackKind::kMouthDb, im::read_db_manifest(t.path() / "db"), 12, 9, 5,
                 db.data());
  EXPECT_EQ(read_file(t.path() / "again.impack"), a);
}

TEST(Pack, ChecksumOfChunksCoversEveryByte) {
  // Several 64 MiB chunks plus a remainder: flipping any one byte changes it.
  std::vector<uint8_t> v = im::test::noise(size_t(im::kPackChunk) * 2 + 12345, 3);
  const uint64_t base = im::pack_data_checksum(v.data(), v.size());
  for (size_t at : {size_t(0), size_t(im::kPackChunk) - 1, size_t(im::kPackChunk), v.size() - 1}) {
    v[at] ^= 1;
    EXPECT_NE(im::pack_data_checksum(v.data(), v.size()), base) << at;
    v[at] ^= 1;
  }
  EXPECT_EQ(im::pack_data_checksum(v.data(), v.size()), base);
}

TEST(Pack, WrongVersionIsRefused) {
  TempDir t("pack");
  const fs::path p = make_pack(t, small_db(3, 8, 8, 4));
  std::string s = read_file(p);
  im::PackHeader h;
  std::memcpy(&h, s.data(), sizeof h);
  h.version = 2;
  std::memcpy(s.data(), &h, sizeof h);
  write_file(p, s);
  expect_refused(p, {"header.version", "version 2", "reads version 1", "db pack"});
}

TEST(Pack, DamagedHeaderDataOrManifestIsRefused) {
  TempDir t("pack");
  const fs::path p = make_pack(t, small_db(6, 10, 7, 5));
  const std::string good = read_file(p);
  im::PackHeader h;
  std::memcpy(&h, good.data(), sizeof h);

  std::string s = good;
  s[offsetof(im::PackHeader, width)] ^= 1;  // header field changed, checksum not updated
  write_file(p, s);
  expect_refused(p, {"header.checksum"});

  s = good;
  s[h.data_offset + h.data_bytes / 2] ^= 0x40;  // one pixel bit
  write_file(p, s);
  expect_refused(p, {"data.checksum", "damaged"});

  s = good;
  s[h.manifest_offset + 3] ^= 0x20;  // one manifest character
  write_file(p, s);
  expect_refused(p, {"manifest.checksum"});
}

TEST(Pack, TruncatedOrNotAPackIsRefused) {
  TempDir t("pack");
  const fs::path p = make_pack(t, small_db(4, 9, 9, 6));
  const std::string good = read_file(p);
  write_file(p, good.substr(0, good.size() - 1));
  expect_refused(p, {"data", "truncated"});
  write_file(p, good.substr(0, 100));
  expect_refused(p, {"header", "not an innermouth pack"});
  write_file(p, std::string(4096, 'x'));
  expect_refused(p, {"header.magic", "not an innermouth pack"});
  fs::remove(p);
  try {
    im::load_mouth_db_pack(p);
    ADD_FAILURE();
  } catch (const im::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
}

TEST(Pack, WrongKindIsRefused) {
  TempDir t("pack");
  const im::MouthDb db = small_db(3, 8, 8, 7);
  const fs::path p = t.path() / "x.impack";
  im::write_pack(p, im::PackKind::kTongueDb, "{}", 8, 8, 3, db.data());
  expect_refused(p, {"header.kind", "tongue database", "expected a mouth database"});
}

TEST(Pack, StoredManifestIsValidatedAndMustMatchTheData) {
  TempDir t("pack");
  const im::MouthDb db = small_db(3, 8, 8, 8);
  const fs::path p = t.path() / "x.impack";
  // Well-formed pack, manifest with 2 images for 3 images of data.
  nlohmann::json m = {{"format", "innermouth-mouth-db"}, {"version", 1}, {"width", 8}, {"height", 8},
                      {"images", {{{"file", "a.png"}}, {{"file", "b.png"}}}}};
  im::write_pack(p, im::PackKind::kMouthDb, m.dump(), 8, 8, 3, db.data());
  expect_refused(p, {"header", "lists 2 images", "holds 3"});
  // A bad manifest inside is reported with its field.
  m["images"][1]["file"] = "../escape.png";
  m["images"].push_back({{"file", "c.png"}});
  im::write_pack(p, im::PackKind::kMouthDb, m.dump(), 8, 8, 3, db.data());
  expect_refused(p, {"manifest", "images[1].file", "inside the database directory"});
}

TEST(MouthDbCheck, ReportsEveryProblemAtOnce) {
  TempDir t("check");
  const im::MouthDb db = small_db(12, 9, 8, 9);
  im::write_mouth_db(t.path(), db);
  nlohmann::json m = nlohmann::json::parse(read_file(t.path() / "manifest.json"));
  m["images"][2]["file"] = "/etc/passwd";                   // absolute
  m["images"][5]["label"] = 7;                              // wrong type
  m["images"][8]["file"] = m["images"][1]["file"];          // duplicate
  write_file(t.path() / "manifest.json", m.dump(1));
  fs::remove(t.path() / "000003.png");                      // missing
  write_file(t.path() / "000010.png", "not a png at all");  // corrupt
  im::Rgba8Image small(4, 4);
  im::write_image_atomic(t.path() / "000011.png", small);   // wrong size

  im::Problems p(im::Problems::Mode::kCollectAll);
  im::check_mouth_db(t.path(), p);
  const auto lines = p.lines();
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  EXPECT_EQ(lines.size(), 6u) << all;
  for (const char* part : {"images[2].file", "absolute", "images[5].label", "images[8].file", "images[1].file",
                           "images[3].file", "no such file", "images[10].file", "cannot decode", "images[11].file",
                           "got 4x4"})
    EXPECT_NE(all.find(part), std::string::npos) << part << " not in:\n" << all;
  for (const auto& l : lines) EXPECT_NE(l.find("manifest.json"), std::string::npos) << l;
  // The loader stops at the first of them.
  EXPECT_THROW(im::load_mouth_db(t.path()), im::InputError);
}

TEST(MouthDbCheck, CleanDatabaseHasNoProblems) {
  TempDir t("check");
  im::write_mouth_db(t.path(), small_db(7, 13, 6, 10));
  im::Problems p(im::Problems::Mode::kCollectAll);
  im::check_mouth_db(t.path(), p);
  EXPECT_TRUE(p.empty()) << (p.lines().empty() ? "" : p.lines()[0]);
}
