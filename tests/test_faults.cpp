// Fault injection (issue 15, point 4; core/fault.h): the Nth allocation,
// file write, rename or Vulkan submit of a make-dataset, a preview, a detail
// sequence and a render fails, for N swept over each kind's range. After
// each: exit 1 (3 for a lost device), one line on stderr, nothing at a final
// path but whole files of an undisturbed run; then a rerun succeeds, leaves
// no leftover and writes the undisturbed run's bytes.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/image.h"
#include "test_outputs.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

// "innermouth: fault counts: alloc A write W rename R submit S" -> {A, W, R, S}.
std::vector<long long> parse_counts(const std::string& err) {
  long long a = -1, w = -1, r = -1, s = -1;
  const size_t at = err.find("fault counts:");
  if (at != std::string::npos)
    std::sscanf(err.c_str() + at, "fault counts: alloc %lld write %lld rename %lld submit %lld", &a, &w, &r, &s);
  return {a, w, r, s};
}

}  // namespace

TEST(Faults, EveryInjectedFailureEndsCleanlyAndTheRerunMatches) {
  im::test::TempDir t("faults");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  im::test::write_detail_inputs(d, ds, 4);  // frames/f0..f3.png and mask.png

  struct Command {
    std::string name, args;  // {OUT}: the output folder
    bool resumes;            // writes into an existing --out (no staging folder)
    std::string report = "";  // a file about the run itself, not compared (render.json: this run's counts and flicker)
  };
  const std::vector<Command> commands = {
      {"make-dataset", "make-dataset -q --out {OUT} --mouth-images 2 --subjects 1 --threads 2", false},
      {"preview", "preview -q --dataset " + q(ds) + " --size 96x72 --frames 0-3 --out {OUT}", false},
      {"detail", "detail -q --mouth-db " + q(ds / "mouth-db") + " --mask " + q(d / "mask.png") + " --input " +
                     q(d / "frames") + " --out {OUT}", true},
      {"render", "render -q --dataset " + q(ds) + " --size 128x96 --frames 30-33 --out {OUT} --video {OUT}/v.mp4",
       true, "render.json"},
  };
  const char* const kinds[4] = {"alloc", "write", "rename", "submit"};
  std::mt19937_64 rng(15);
  int runs = 0;
  for (const Command& c : commands) {
    SCOPED_TRACE(c.name);
    const fs::path out = d / (c.name + "-out");
    auto outputs = [&](std::vector<std::string>* left = nullptr) { return im::test::tree(out, left, c.report); };
    auto args = [&](const fs::path& o) { return im::test::with_out(c.args, o.string()); };
    // The undisturbed run, into the same folder (outputs may name their own paths).
    const auto r0 = im::test::run_cli_env("INNERMOUTH_FAULT=count", args(out), d);
    ASSERT_EQ(r0.code, 0) << r0.err;
    const std::vector<long long> counts = parse_counts(r0.err);
    const auto want = outputs();
    ASSERT_FALSE(want.empty());
    {
      std::error_code ec;
      fs::remove_all(out, ec);
    }
    std::printf("  %s: alloc %lld write %lld rename %lld submit %lld\n", c.name.c_str(), counts[0], counts[1],
                counts[2], counts[3]);
    for (int k = 0; k < 4; ++k) {
      if (counts[size_t(k)] <= 0) continue;
      const long long n = counts[size_t(k)];
      // The first, the middle and a seeded other; for writes and renames
      // also the last (for a staged command, the commit itself).
      std::vector<long long> at = {1, (n + 1) / 2, 1 + static_cast<long long>(rng() % uint64_t(n))};
      if (k == 1 || k == 2) at.push_back(n);
      for (long long N : at) {
        SCOPED_TRACE(std::string(kinds[k]) + ":" + std::to_string(N));
        const auto r = im::test::run_cli_env("INNERMOUTH_FAULT=" + std::string(kinds[k]) + ":" + std::to_string(N),
                                             args(out), d);
        ++runs;
        // An allocation the run makes only on some runs (threads, timing) may fall past its end.
        if (r.code == 0 && k == 0) continue;
        EXPECT_EQ(r.code, k == 3 ? 3 : 1) << r.err;
        EXPECT_EQ(lines(r.err), 1) << r.err;
        // The file named is the one asked for, not its place in the staging folder.
        EXPECT_EQ(r.err.find(".partial-"), std::string::npos) << r.err;
        for (const auto& [rel, bytes] : outputs()) {
          ASSERT_TRUE(want.count(rel)) << rel << " is not an output of the command";
          ASSERT_TRUE(bytes == want.at(rel)) << rel << " differs from the undisturbed run's";
        }
        if (c.resumes) {  // the rerun finishes what the failed run left
          const auto rr = im::test::run_cli_env("", args(out), d);
          ASSERT_EQ(rr.code, 0) << rr.err;
          std::vector<std::string> left;
          EXPECT_TRUE(outputs(&left) == want);
          EXPECT_TRUE(left.empty()) << left.front();
          std::error_code ec;
          fs::remove_all(out, ec);
        } else {  // all or nothing: nothing, or (a failure after the commit) all of it
          if (fs::exists(out)) {
            EXPECT_TRUE(outputs() == want);
          }
          std::error_code ec;
          fs::remove_all(out, ec);
        }
      }
    }
    // Staged commands: a rerun after the last failure.
    const auto rr = im::test::run_cli_env("", args(out), d);
    ASSERT_EQ(rr.code, 0) << rr.err;
    std::vector<std::string> left;
    EXPECT_TRUE(outputs(&left) == want);
    EXPECT_TRUE(left.empty()) << left.front();
    const auto beside = im::test::leftovers_in(d);
    EXPECT_TRUE(beside.empty()) << beside.front();
    std::error_code ec;
    fs::remove_all(out, ec);
  }
  std::printf("  %d faulted runs\n", runs);
}
