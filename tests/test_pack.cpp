// Packed databases (src/pack/pack.h): round trip, and every way a pack can be
// wrong is refused with a one-line error naming the file and the field.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/problems.h"
#include "detail/patch_bounds.h"
#include "detail/search_policy.h"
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

// The pruned search's bound tables: `db pack` stores them (write_pack's
// extra section), a load maps them, patch_bounds_of takes them instead of
// computing; a pack without them (written before, or by write_pack without
// the extra) loads as before and they are computed.
TEST(Pack, BoundTablesAreStoredMappedAndUsed) {
  TempDir t("pack-bounds");
  const im::MouthDb db = small_db(29, 47, 31, 5);
  im::write_mouth_db(t.path() / "db", db);
  const im::PatchBounds want = im::PatchBounds::compute(im::view(db));
  const fs::path with = t.path() / "with.impack";
  im::PackExtra extra;
  extra.kind = im::kPackExtraPatchBounds;
  extra.version = im::kPatchBoundsVersion;
  extra.data = want.blob();
  extra.bytes = want.bytes();
  im::write_pack(with, im::PackKind::kMouthDb, im::read_db_manifest(t.path() / "db"), db.width, db.height, db.count(),
                 db.data(), extra);
  const im::PackExtra peek = im::peek_pack_extra(with);
  EXPECT_EQ(peek.kind, im::kPackExtraPatchBounds);
  EXPECT_EQ(peek.bytes, want.bytes());
  const im::MouthDb back = im::load_mouth_db(with);
  ASSERT_NE(back.bounds, nullptr);
  EXPECT_EQ(back.bounds_bytes, want.bytes());
  EXPECT_EQ(reinterpret_cast<uintptr_t>(back.bounds) % im::kPackAlign, 0u);
  const im::PatchBounds got = im::patch_bounds_of(back);
  EXPECT_EQ(got.blob(), back.bounds) << "mapped, not computed";
  EXPECT_EQ(got.verify(im::view(db)), "");
  // Streaming keeps the mapping for the tables only.
  const im::MouthDb streamed = im::stream_mouth_db(with, 7, [](int, const im::MouthDbView&) {});
  ASSERT_NE(streamed.bounds, nullptr);
  EXPECT_EQ(im::PatchBounds::wrap(db.width, db.height, db.count(), streamed.bounds, streamed.mapping).verify(im::view(db)),
            "");

  const fs::path without = make_pack(t, db);
  EXPECT_EQ(im::peek_pack_extra(without).bytes, 0u);
  const im::MouthDb plain = im::load_mouth_db(without);
  EXPECT_EQ(plain.bounds, nullptr);
  const im::PatchBounds computed = im::patch_bounds_of(plain);
  EXPECT_NE(computed.blob(), nullptr);
  EXPECT_EQ(computed.verify(im::view(db)), "");
  EXPECT_EQ(std::memcmp(computed.blob(), want.blob(), want.bytes()), 0);

  // A damaged table, or damaged extra fields, is refused by name.
  std::string bytes = read_file(with);
  im::PackHeader h;
  std::memcpy(&h, bytes.data(), sizeof h);
  std::string d = bytes;
  d[size_t(h.extra_offset + 5)] ^= 4;
  write_file(t.path() / "bad1.impack", d);
  expect_refused(t.path() / "bad1.impack", {"extra.checksum"});
  d = bytes;
  d[offsetof(im::PackHeader, extra_bytes)] ^= 1;
  write_file(t.path() / "bad2.impack", d);
  expect_refused(t.path() / "bad2.impack", {"header.extra"});
  write_file(t.path() / "cut.impack", bytes.substr(0, size_t(h.extra_offset + h.extra_bytes / 2)));
  expect_refused(t.path() / "cut.impack", {"extra"});
}

// The tables from images added in batches, in any order, equal compute().
TEST(PatchBounds, BuilderInBatchesEqualsCompute) {
  const im::MouthDb db = small_db(23, 61, 20, 9);
  const im::MouthDbView v = im::view(db);
  const im::PatchBounds want = im::PatchBounds::compute(v);
  im::PatchBoundsBuilder b(v.width, v.height, v.count, 2);
  for (int first : {16, 0, 9, 5}) {
    const int n = first == 16 ? 7 : first == 0 ? 5 : first == 9 ? 7 : 4;  // 0-4, 5-8, 9-15, 16-22
    b.add(first, im::MouthDbView{v.width, v.height, n, v.image(first)});
  }
  const im::PatchBounds got = b.finish();
  ASSERT_EQ(got.bytes(), want.bytes());
  EXPECT_EQ(std::memcmp(got.blob(), want.blob(), want.bytes()), 0);
  EXPECT_EQ(got.verify(v), "");
  im::PatchBoundsBuilder missing(v.width, v.height, v.count);
  missing.add(0, im::MouthDbView{v.width, v.height, 10, v.image(0)});
  EXPECT_THROW(missing.finish(), std::invalid_argument);
  EXPECT_THROW(missing.add(20, im::MouthDbView{v.width, v.height, 4, v.image(0)}), std::invalid_argument);
  // Entries sorted by (T, image) at every position; T the patch's sum.
  const im::Grid g = im::Grid::for_size(v.width, v.height);
  for (int r = 0; r < g.rows; r += 3)
    for (int c = 0; c < g.cols; c += 2) {
      const im::PatchBoundEntry* e = got.at(c, r);
      for (int k = 0; k < v.count; ++k) {
        int t = 0;
        for (int dy = 0; dy < 6; ++dy)
          for (int dx = 0; dx < 6; ++dx)
            for (int ch = 0; ch < 3; ++ch) t += v.image(e[k].image)[((3 * r + dy) * v.width + 3 * c + dx) * 4 + ch];
        EXPECT_EQ(int(e[k].t), t);
        if (k > 0) {
          EXPECT_TRUE(e[k - 1].t < e[k].t || (e[k - 1].t == e[k].t && e[k - 1].image < e[k].image));
        }
      }
    }
}

TEST(SearchPolicy, AutoBacksOffAfterADenseFrameThenProbes) {
  im::SearchPolicy p(im::SearchMode::Auto);
  EXPECT_TRUE(p.prune_next());
  p.observe(true, 100, 40);  // most queries pruned: keep pruning
  EXPECT_TRUE(p.prune_next());
  p.observe(true, 100, 60);  // most fell back: brute force for a while
  for (int k = 0; k < im::SearchPolicy::kBackoffFrames; ++k) {
    EXPECT_FALSE(p.prune_next()) << k;
    p.observe(false, 100, 0);
  }
  EXPECT_TRUE(p.prune_next()) << "the probe";
  im::SearchPolicy pruned(im::SearchMode::Pruned), brute(im::SearchMode::Exhaustive);
  pruned.observe(true, 10, 10);
  EXPECT_TRUE(pruned.prune_next());
  EXPECT_FALSE(brute.prune_next());
  EXPECT_EQ(im::parse_search_mode("pruned"), im::SearchMode::Pruned);
  EXPECT_STREQ(im::search_mode_name(im::SearchMode::Auto), "auto");
  EXPECT_THROW(im::parse_search_mode("fast"), std::invalid_argument);
}
