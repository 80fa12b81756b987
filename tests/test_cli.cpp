// End-to-end tests of `innermouth detail` and friends: the real binary on the
// real dlib example, exit codes, one-line errors, file outputs.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/image.h"
#include "detail/grid.h"
#include "example/dlib_example.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace im {
namespace {

using Result = test::CliResult;
using test::slurp;

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("innermouth-cli-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    make_dlib_example(dir_ / "ex");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // Runs the CLI with the validation layer required (a validation error exits 3).
  Result run(const std::string& args) { return test::run_cli(args, dir_); }
  std::string ex(const std::string& f) { return (dir_ / "ex" / f).string(); }
  std::string tmp(const std::string& f) { return (dir_ / f).string(); }
  std::string base_args() { return "detail --input " + ex("query.png") + " --mask " + ex("mask.png") + " --mouth-db " + ex("mouth-db"); }
  static fs::path dir_;
};
fs::path CliTest::dir_;

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

TEST_F(CliTest, NoSeamlessKeepsUncoveredPixelsAndWritesNnf) {
  Result r = run(base_args() + " --no-seamless -q --out " + tmp("ns.png") + " --nnf " + tmp("ns.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  Rgba8Image in = read_image(ex("query.png")), out = read_image(tmp("ns.png"));
  ASSERT_EQ(in.width, out.width);
  std::string csv = slurp(tmp("ns.csv"));
  ASSERT_EQ(csv.rfind("col,row,image,src_col,src_row,cost\n", 0), 0u);
  // Covered pixels from the CSV; row-major order of (row, col).
  std::vector<uint8_t> covered(size_t(in.width) * in.height, 0);
  std::istringstream ss(csv);
  std::string line;
  std::getline(ss, line);
  int n = 0, prev = -1;
  Grid g = Grid::for_size(in.width, in.height);
  while (std::getline(ss, line)) {
    int c, rw, i, sc, sr;
    unsigned cost;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%d,%d,%d,%u", &c, &rw, &i, &sc, &sr, &cost), 6) << line;
    EXPECT_GT(rw * g.cols + c, prev);
    prev = rw * g.cols + c;
    EXPECT_LE(std::abs(sc - c), 2);
    EXPECT_LE(std::abs(sr - rw), 2);
    for (int y = 3 * rw; y < 3 * rw + 6; ++y)
      for (int x = 3 * c; x < 3 * c + 6; ++x) covered[size_t(y) * in.width + x] = 1;
    ++n;
  }
  EXPECT_GT(n, 100);
  int changed = 0;
  for (size_t p = 0; p < covered.size(); ++p) {
    bool same = std::equal(in.px.begin() + 4 * p, in.px.begin() + 4 * p + 3, out.px.begin() + 4 * p);
    if (!covered[p]) ASSERT_TRUE(same) << "uncovered pixel " << p << " changed";
    else changed += !same;
  }
  EXPECT_GT(changed, 100);
}

TEST_F(CliTest, CpuBackendGivesTheSameResult) {
  ASSERT_EQ(run(base_args() + " --no-seamless -q --out " + tmp("g.png") + " --nnf " + tmp("g.csv")).code, 0);
  Result r = run(base_args() + " --no-seamless -q --cpu --out " + tmp("c.png") + " --nnf " + tmp("c.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(tmp("g.csv")), slurp(tmp("c.csv")));
  EXPECT_TRUE(read_image(tmp("g.png")).px == read_image(tmp("c.png")).px);
}

// The search modes (docs/detail.md, "Pruned search") give the same NNF and
// image on both backends; --exhaustive contradicting --search is exit 2.
TEST_F(CliTest, SearchModesGiveTheSameResult) {
  ASSERT_EQ(run(base_args() + " --no-seamless -q --exhaustive --out " + tmp("e.png") + " --nnf " + tmp("e.csv")).code, 0);
  for (const char* m : {"pruned", "auto"})
    for (const char* backend : {"", " --cpu"}) {
      const std::string name = std::string(m) + (*backend ? "-cpu" : "");
      Result r = run(base_args() + " --no-seamless -q --search " + m + backend + " --out " + tmp(name + ".png") +
                     " --nnf " + tmp(name + ".csv"));
      ASSERT_EQ(r.code, 0) << name << ": " << r.err;
      EXPECT_EQ(slurp(tmp("e.csv")), slurp(tmp(name + ".csv"))) << name;
      EXPECT_TRUE(read_image(tmp("e.png")).px == read_image(tmp(name + ".png")).px) << name;
    }
  Result bad = run(base_args() + " -q --exhaustive --search pruned --out " + tmp("x.png"));
  EXPECT_EQ(bad.code, 2) << bad.err;
  bad = run(base_args() + " -q --search fastest --out " + tmp("x.png"));
  EXPECT_EQ(bad.code, 2) << bad.err;
}

TEST_F(CliTest, SeamlessChangesOnlyTheMask) {
  Result r = run(base_args() + " --out " + tmp("s.png") + " --before-after " + tmp("ba.png"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("[1/1]"), std::string::npos) << "progress line expected: " << r.err;
  Rgba8Image in = read_image(ex("query.png")), out = read_image(tmp("s.png")), mask = read_image(ex("mask.png"));
  int inside_changed = 0;
  for (size_t p = 0; p < size_t(in.width) * in.height; ++p) {
    bool same = std::equal(in.px.begin() + 4 * p, in.px.begin() + 4 * p + 3, out.px.begin() + 4 * p);
    if (mask.px[4 * p] <= 127) ASSERT_TRUE(same) << "pixel outside the mask changed";
    else inside_changed += !same;
  }
  EXPECT_GT(inside_changed, 100);
  Rgba8Image ba = read_image(tmp("ba.png"));
  EXPECT_EQ(ba.width, 2 * in.width + 4);
}

TEST_F(CliTest, SequenceOfFrames) {
  fs::create_directories(dir_ / "seq");
  fs::copy_file(ex("query.png"), dir_ / "seq" / "f001.png", fs::copy_options::overwrite_existing);
  fs::copy_file(ex("mouth-db/000003.png"), dir_ / "seq" / "f002.png", fs::copy_options::overwrite_existing);
  Result r = run("detail --input " + tmp("seq") + " --mask " + ex("mask.png") + " --mouth-db " + ex("mouth-db") +
                 " --out " + tmp("seq-out") + " --nnf " + tmp("seq-nnf"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "seq-out" / "f001.png"));
  EXPECT_TRUE(fs::exists(dir_ / "seq-out" / "f002.png"));
  EXPECT_TRUE(fs::exists(dir_ / "seq-nnf" / "f002.csv"));
  EXPECT_NE(r.err.find("[2/2]"), std::string::npos);
}

TEST_F(CliTest, BadArgumentsExit2WithOneLine) {
  for (std::string args : {std::string("detail --input x.png"), std::string("detail --bogus 1"), std::string("frobnicate"),
                           std::string(""), base_args() + " --out " + tmp("mr.png") + " --patch-distance mean-removed --search pruned",
                           base_args() + " --out " + tmp("dc.png") + " --detail-colour sepia"}) {
    Result r = run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "mr.png"));
  Result h = run("detail --help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("--no-seamless"), std::string::npos);
  EXPECT_NE(h.out.find("--detail-colour TEXT:{keep,paper}=keep"), std::string::npos) << h.out;
}

TEST_F(CliTest, UnreadableInputExit1NamingTheFile) {
  Result r = run("detail --input " + tmp("nope.png") + " --mask " + ex("mask.png") + " --mouth-db " + ex("mouth-db") +
                 " --out " + tmp("o.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("nope.png"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;

  { std::ofstream(tmp("corrupt.png")) << "not a png at all"; }
  r = run("detail --input " + tmp("corrupt.png") + " --mask " + ex("mask.png") + " --mouth-db " + ex("mouth-db") +
          " -q --out " + tmp("o.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("corrupt.png"), std::string::npos) << r.err;

  // Wrong size: a mouth-db image is right, the full photo is not.
  r = run("detail --input /usr/share/doc/libdlib19.1/examples/faces/2008_002506.jpg --mask " + ex("mask.png") +
          " --mouth-db " + ex("mouth-db") + " -q --out " + tmp("o.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("size"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp("o.png")));

  r = run(base_args().replace(base_args().find(ex("mouth-db")), ex("mouth-db").size(), tmp("no-db")) + " --out " +
          tmp("o.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("manifest.json"), std::string::npos) << r.err;
}

TEST_F(CliTest, NoHalfWrittenFilesAfterAFailure) {
  fs::create_directories(dir_ / "seq2");
  fs::copy_file(ex("query.png"), dir_ / "seq2" / "a.png", fs::copy_options::overwrite_existing);
  { std::ofstream(dir_ / "seq2" / "b.png") << "\x89PNG\r\n\x1a\n truncated"; }
  Result r = run("detail --input " + tmp("seq2") + " --mask " + ex("mask.png") + " --mouth-db " + ex("mouth-db") +
                 " -q --out " + tmp("seq2-out"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("b.png"), std::string::npos) << r.err;
  // All or nothing (issue 15): not even a.png, done before b.png failed.
  EXPECT_FALSE(fs::exists(dir_ / "seq2-out"));
}

TEST_F(CliTest, DevicesListsLavapipeOrAnother) {
  Result r = run("devices");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(r.out.empty());
  Result bad = run(base_args() + " --device no-such-gpu-xyz -q --out " + tmp("o2.png"));
  EXPECT_EQ(bad.code, 3) << bad.err;
  EXPECT_NE(bad.err.find("no-such-gpu-xyz"), std::string::npos);
}

}  // namespace
}  // namespace im
