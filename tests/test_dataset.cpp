// The synthetic speaker end to end (issue 3): `innermouth make-dataset` through
// the real binary, read back by every loader, checked and packed by `db`.
#include <gtest/gtest.h>

#include <cstring>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <xxhash.h>

#include "core/error.h"
#include "core/image.h"
#include "formats/animation.h"
#include "phonetics/syllables.h"
#include "formats/teeth.h"
#include "mouthdb/mouth_db.h"
#include "pipeline/databases.h"
#include "synth/mouth_images.h"
#include "synth/sentence.h"
#include "pack/pack.h"
#include "test_support.h"
#include "tonguedb/tongue_db.h"

namespace fs = std::filesystem;

namespace im {
namespace {

using Result = test::CliResult;
using test::slurp;

// Every regular file under `dir` -> XXH3 of its bytes.
std::map<std::string, uint64_t> tree_hashes(const fs::path& dir) {
  std::map<std::string, uint64_t> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      const std::string s = slurp(e.path());
      m[fs::relative(e.path(), dir).string()] = XXH3_64bits(s.data(), s.size());
    }
  return m;
}

class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("dataset");
    first_ = run("make-dataset --out " + (dir_->path() / "a").string() + " --seed 5 --mouth-images 77 --subjects 3");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static Result run(const std::string& args) { return test::run_cli(args, dir_->path()); }
  static fs::path a(const std::string& f = "") { return f.empty() ? dir_->path() / "a" : dir_->path() / "a" / f; }
  static fs::path tmp(const std::string& f) { return dir_->path() / f; }
  static test::TempDir* dir_;
  static Result first_;
};
test::TempDir* DatasetTest::dir_ = nullptr;
Result DatasetTest::first_;

TEST_F(DatasetTest, WritesEveryInputAndNothingElse) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  for (const char* f : {"animation.glb", "landmarks.json", "teeth.png", "teeth-landmarks.json", "tongue-db/manifest.json",
                        "mouth-db/manifest.json", "wall.png", "syllables.txt", "contact.png", "README.txt"})
    EXPECT_TRUE(fs::is_regular_file(a(f))) << f;
  // No staging or temporary leftovers beside or inside it.
  for (const auto& e : fs::directory_iterator(dir_->path()))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  for (const auto& e : fs::recursive_directory_iterator(a()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_NE(slurp(a("README.txt")).find("SYNTHETIC"), std::string::npos);
}

TEST_F(DatasetTest, SameSeedSameBytesOtherSeedOtherBytes) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  Result r = run("make-dataset -q --out " + tmp("b").string() + " --seed 5 --mouth-images 77 --subjects 3 --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto ha = tree_hashes(a()), hb = tree_hashes(tmp("b"));
  EXPECT_EQ(ha.size(), hb.size());
  for (const auto& [f, h] : ha) {
    ASSERT_TRUE(hb.count(f)) << f;
    EXPECT_EQ(hb.at(f), h) << f << " differs between two runs with the same seed";
  }
  r = run("make-dataset -q --out " + tmp("c").string() + " --seed 6 --mouth-images 77 --subjects 3");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto hc = tree_hashes(tmp("c"));
  for (const char* f : {"animation.glb", "teeth.png", "wall.png", "mouth-db/000000.png", "tongue-db/c000/peak-00.png"})
    EXPECT_NE(hc.at(f), ha.at(f)) << f << " is the same for seeds 5 and 6";
  fs::remove_all(tmp("b"));
  fs::remove_all(tmp("c"));
}

TEST_F(DatasetTest, EveryLoaderReadsItBack) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  const Animation anim = load_animation(a("animation.glb"), a("landmarks.json"));
  EXPECT_EQ(anim.frames(), synth::kFrames);
  const Animation from_extras = load_animation(a("animation.glb"), "");
  EXPECT_EQ(from_extras.frames(), synth::kFrames);
  const auto syl = load_syllables(a("syllables.txt"), anim.frames());
  ASSERT_EQ(syl.size(), synth::demo_sentence().size() + 1);
  EXPECT_EQ(syl[1].text, "te");
  EXPECT_EQ(syl.back().text, "_");  // the pause where the speech ends
  EXPECT_EQ(syl.back().frame, synth::kSentenceEnd);
  const TeethInput teeth = load_teeth(a("teeth.png"), a("teeth-landmarks.json"));
  EXPECT_EQ(teeth.points.size(), 68u);
  const Rgba8Image wall = load_wall(a("wall.png"));
  EXPECT_GE(wall.width, 16);
  const TongueDb tongue = load_tongue_db(a("tongue-db"));
  EXPECT_EQ(tongue.sets.size(), 149u);
  const MouthDb mouth = load_mouth_db(a("mouth-db"));
  EXPECT_EQ(mouth.count(), 77);
  EXPECT_EQ(mouth.width, 241);
  EXPECT_EQ(mouth.height, 201);
  std::map<std::string, int> labels;
  for (const auto& e : mouth.entries) labels[e.label]++;
  EXPECT_EQ(labels.size(), synth::mouth_labels().size());
}

TEST_F(DatasetTest, DbCheckAndPackBothDatabases) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  for (const char* db : {"mouth-db", "tongue-db"}) {
    Result r = run(std::string("db check ") + a(db).string());
    EXPECT_EQ(r.code, 0) << db << ": " << r.err << r.out;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(": ok"), std::string::npos) << r.err;
    const fs::path pack = tmp(std::string(db) + ".impack");
    r = run(std::string("db pack ") + a(db).string() + " --out " + pack.string());
    ASSERT_EQ(r.code, 0) << db << ": " << r.err;
    r = run("db check " + pack.string());
    EXPECT_EQ(r.code, 0) << db << ": " << r.err << r.out;
    EXPECT_NE(r.err.find("(pack)"), std::string::npos) << r.err;
  }
  // The packs load to the same databases as the directories.
  const MouthDb md = load_mouth_db(a("mouth-db")), mp = load_mouth_db(tmp("mouth-db.impack"));
  ASSERT_EQ(md.count(), mp.count());
  EXPECT_EQ(std::memcmp(md.data(), mp.data(), md.rgba.size()), 0);
  EXPECT_EQ(mp.entries[5].label, md.entries[5].label);
  const TongueDb td = load_tongue_db(a("tongue-db")), tp = load_tongue_db_any(tmp("tongue-db.impack"));
  ASSERT_EQ(td.sets.size(), tp.sets.size());
  EXPECT_EQ(td.rgba, tp.rgba);
  EXPECT_EQ(tp.sets[17].name, td.sets[17].name);
  EXPECT_EQ(tp.sets[17].peak, td.sets[17].peak);
  // A pack of the wrong kind is refused by the other loader.
  EXPECT_THROW(load_mouth_db(tmp("tongue-db.impack")), InputError);
}

TEST_F(DatasetTest, DbCheckReportsEveryProblemAndExits1) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  const fs::path copy = tmp("broken-mouth");
  fs::copy(a("mouth-db"), copy, fs::copy_options::recursive);
  std::ofstream(copy / "000004.png", std::ios::binary | std::ios::trunc) << "garbage";
  fs::remove(copy / "000009.png");
  Result r = run("db check " + copy.string());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("000004.png"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("000009.png"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("2 problems"), std::string::npos) << r.err;
  // A damaged pack is reported as such.
  std::string p = slurp(tmp("mouth-db.impack"));
  if (!p.empty()) {
    // A byte of the images, then one of the bound tables after them.
    im::PackHeader h;
    std::memcpy(&h, p.data(), sizeof h);
    std::string d = p;
    d[size_t(h.data_offset + h.data_bytes - 10)] ^= 1;
    std::ofstream(tmp("damaged.impack"), std::ios::binary) << d;
    r = run("db check " + tmp("damaged.impack").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("data.checksum"), std::string::npos) << r.out;
    ASSERT_GT(h.extra_bytes, 0u) << "db pack stores the bound tables";
    d = p;
    d[size_t(h.extra_offset + h.extra_bytes / 2)] ^= 1;
    std::ofstream(tmp("damaged2.impack"), std::ios::binary) << d;
    r = run("db check " + tmp("damaged2.impack").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("extra.checksum"), std::string::npos) << r.out;
  }
  r = run("db check " + tmp("nowhere").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("nowhere"), std::string::npos) << r.out;
}

TEST_F(DatasetTest, DetailReadsThePack) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  if (!fs::exists(tmp("mouth-db.impack"))) {
    Result r = run("db pack " + a("mouth-db").string() + " --out " + tmp("mouth-db.impack").string());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  // A query from the database itself, the whole frame as mask.
  const std::string q = (a("mouth-db") / "000003.png").string();
  Rgba8Image mask(241, 201);
  std::fill(mask.px.begin(), mask.px.end(), 255);
  write_image_atomic(tmp("mask.png"), mask);
  Result r1 = run("detail -q --no-seamless --input " + q + " --mask " + tmp("mask.png").string() + " --mouth-db " +
                  a("mouth-db").string() + " --out " + tmp("r-dir.png").string());
  ASSERT_EQ(r1.code, 0) << r1.err;
  Result r2 = run("detail -q --no-seamless --input " + q + " --mask " + tmp("mask.png").string() + " --mouth-db " +
                  tmp("mouth-db.impack").string() + " --out " + tmp("r-pack.png").string());
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(slurp(tmp("r-dir.png")), slurp(tmp("r-pack.png")));
  // The query is in the database, so every patch finds itself: output == input.
  EXPECT_EQ(read_image(tmp("r-pack.png")).px, read_image(q).px);
}

TEST_F(DatasetTest, ExistingOutIsRefusedUnlessForced) {
  ASSERT_EQ(first_.code, 0) << first_.err;
  fs::create_directories(tmp("exists"));
  std::ofstream(tmp("exists") / "keep.txt") << "precious";
  Result r = run("make-dataset -q --out " + tmp("exists").string() + " --mouth-images 11 --subjects 1");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(tmp("exists") / "keep.txt"));
  r = run("make-dataset -q --out " + tmp("exists").string() + " --mouth-images 0");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace im
