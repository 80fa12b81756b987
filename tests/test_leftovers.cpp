// Nothing half-written at a final path, nothing left behind (issue 15):
// packs whose every byte is checked, a killed run's leftovers removed by the
// next run, `detail` writing all of its outputs or none, and kill -9 at
// seeded random moments of make-dataset, preview, a detail sequence and a
// render.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/staged_dir.h"
#include "pack/pack.h"
#include "test_outputs.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using im::test::dead_pid;
using im::test::is_leftover;
using im::test::tree;

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Leftovers, StaleStagingAndTemporariesOfDeadProcessesAreRemoved) {
  im::test::TempDir t("leftovers-stale");
  const fs::path d = t.path();
  const std::string dead = std::to_string(dead_pid()), me = std::to_string(::getpid());
  for (const std::string& n : std::vector<std::string>{"out.partial-" + dead, "out.old-" + dead, "out.partial-" + me, "other.partial-" + dead})
    fs::create_directories(d / n / "sub");
  for (const std::string& n : std::vector<std::string>{".0047.png.tmp-" + dead + ".png", "0048.png.tmp-" + dead + ".png", "x.pack.tmp-" + dead,
                               ".0049.png.tmp-" + me + ".png", "out.partial-x", "0050.png", "a.tmp-12x"})
    write(d / n, "x");
  // Only those named after out.
  EXPECT_EQ(im::remove_stale_leftovers(d, "out."), 2);
  EXPECT_FALSE(fs::exists(d / ("out.partial-" + dead)));
  EXPECT_FALSE(fs::exists(d / ("out.old-" + dead)));
  EXPECT_TRUE(fs::exists(d / ("other.partial-" + dead)));
  // Everything of a dead process; what is ours, and names that only look alike, stay.
  EXPECT_EQ(im::remove_stale_leftovers(d), 4);
  for (const std::string& n : std::vector<std::string>{"out.partial-" + me, ".0049.png.tmp-" + me + ".png", "out.partial-x", "0050.png",
                               "a.tmp-12x"})
    EXPECT_TRUE(fs::exists(d / n)) << n;
  EXPECT_FALSE(fs::exists(d / ("other.partial-" + dead)));
  EXPECT_FALSE(fs::exists(d / ("x.pack.tmp-" + dead)));
  // A staging directory of a killed run is removed by the next StagedDir of that output.
  fs::create_directories(d / ("res.partial-" + dead) / "frames");
  {
    im::StagedDir s(d / "res", false);
    s.commit();
  }
  EXPECT_FALSE(fs::exists(d / ("res.partial-" + dead)));
  EXPECT_TRUE(fs::is_directory(d / "res"));
}

TEST(Leftovers, OutputSetWritesAllOrNothing) {
  im::test::TempDir t("leftovers-set");
  const fs::path d = t.path();
  {
    im::OutputSet s;
    s.make_dir(d / "new" / "deeper");
    im::write_text_atomic(s.temp(d / "new" / "deeper" / "a.txt"), "a");
    EXPECT_FALSE(fs::exists(d / "new" / "deeper" / "a.txt"));
  }  // not committed: the temporary and the folders made for it are gone
  EXPECT_FALSE(fs::exists(d / "new"));
  {
    im::OutputSet s;
    s.make_dir(d / "new");
    im::write_text_atomic(s.temp(d / "new" / "a.txt"), "a");
    im::write_text_atomic(s.temp(d / "new" / "b.txt"), "b");
    s.commit();
  }
  std::vector<std::string> left;
  const auto m = tree(d / "new", &left);
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(m.at("a.txt"), "a");
  EXPECT_TRUE(left.empty());
}

// Bytes 128-255 of the header, the padding before the data and anything
// after the last section were under no checksum: now they must be zero or
// absent, and the refusal names the field.
TEST(Leftovers, EveryByteOfAPackIsCheckedOrMustBeZero) {
  im::test::TempDir t("leftovers-pack");
  const fs::path p = t.path() / "a.pack";
  const std::vector<uint8_t> px(4 * 4 * 4 * 2, 77);
  im::write_pack(p, im::PackKind::kMouthDb, "{\"x\": 1}", 4, 4, 2, px.data());
  const std::string good = im::test::slurp(p);
  ASSERT_NO_THROW(im::Pack::open_any(p));
  auto refused = [&](std::string bytes, const std::string& field) {
    write(p, bytes);
    try {
      im::Pack::open_any(p);
    } catch (const im::InputError& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find(field), std::string::npos) << w;
      EXPECT_EQ(w.find('\n'), std::string::npos) << w;
      return true;
    }
    return false;
  };
  for (size_t at : {size_t(128), size_t(200), size_t(255)}) {
    std::string b = good;
    b[at] = 1;
    EXPECT_TRUE(refused(b, "header.reserved")) << at;
  }
  {
    std::string b = good;
    b[256 + 8 + 5] = 'x';  // in the zero padding between the manifest and the data
    EXPECT_TRUE(refused(b, "data_offset"));
  }
  EXPECT_TRUE(refused(good + std::string(1, '\0'), "trailing bytes"));
  EXPECT_TRUE(refused(good + std::string(4096, '\0'), "trailing bytes"));
  write(p, good);
  EXPECT_NO_THROW(im::Pack::open_any(p));
}

// A `detail` run that fails part way leaves no output at all: not the
// frames before the failing one, not the main image when --nnf or
// --before-after cannot be written, not the folder it made.
TEST(Leftovers, FailedDetailLeavesNothing) {
  im::test::TempDir t("leftovers-detail");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  const auto db = im::read_image(ds / "mouth-db" / "000000.png");
  fs::create_directories(d / "in");
  for (const char* n : {"0001.png", "0002.png", "0003.png"}) fs::copy_file(ds / "mouth-db" / "000000.png", d / "in" / n);
  im::write_image_atomic(d / "in" / "0004.png", im::Rgba8Image(db.width + 1, db.height));  // the wrong size
  im::Rgba8Image mask(db.width, db.height);
  for (int y = db.height / 3; y < 2 * db.height / 3; ++y)
    for (int x = db.width / 3; x < 2 * db.width / 3; ++x) std::fill_n(mask.at(x, y), 4, uint8_t(255));
  im::write_image_atomic(d / "mask.png", mask);
  write(d / "file", "a file where a folder should be");
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  const std::string base = "detail -q --cpu --mouth-db " + q(ds / "mouth-db") + " --mask " + q(d / "mask.png");
  {
    const auto r = im::test::run_cli(base + " --input " + q(d / "in") + " --out " + q(d / "out"), d);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("0004.png"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "out")) << "three frames were done before the failing one";
  }
  fs::remove(d / "in" / "0004.png");
  for (const std::string& extra : std::vector<std::string>{" --nnf " + q(d / "file" / "nnf.csv"), " --before-after " + q(d / "file" / "ba.png"),
                                   " --report " + q(d / "file" / "r.json")}) {
    SCOPED_TRACE(extra);
    const auto r = im::test::run_cli(base + " --input " + q(d / "in" / "0001.png") + " --out " + q(d / "one.png") + extra, d);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(d / "one.png"));
  }
  // An existing folder keeps what it had; a finished run adds its frames.
  write(d / "keep" / "mine.txt", "mine");
  const auto r = im::test::run_cli(base + " --input " + q(d / "in") + " --out " + q(d / "keep"), d);
  EXPECT_EQ(r.code, 0) << r.err;
  std::vector<std::string> left;
  const auto m = tree(d / "keep", &left);
  EXPECT_EQ(m.size(), 4u);
  EXPECT_EQ(m.at("mine.txt"), "mine");
  EXPECT_TRUE(left.empty()) << left.front();
}

// kill -9 at seeded random moments (20 a command): whatever is at a final
// path afterwards is byte-identical to an undisturbed run's file, and the
// next run removes the killed one's staging folder and temporaries and
// writes the same bytes.
TEST(Leftovers, KilledRunsLeaveNoHalfFileAndTheNextRunCleansUp) {
  im::test::TempDir t("leftovers-kill");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  im::test::write_detail_inputs(d, ds, 6);  // frames/f0..f5.png and mask.png

  struct Command {
    std::string name, args;  // {OUT} is the output folder
    bool resumes = false;     // writes into an existing --out (make-dataset and preview refuse one)
    std::string report = "";  // a file about the run itself, not compared (render.json: this run's counts and flicker)
  };
  const std::vector<Command> commands = {
      {"make-dataset", "make-dataset -q --out {OUT} --mouth-images 6 --subjects 1 --threads 2"},
      {"preview", "preview -q --dataset " + q(ds) + " --size 96x72 --frames 0-5 --out {OUT}"},
      {"detail", "detail -q --cpu --mouth-db " + q(ds / "mouth-db") + " --mask " + q(d / "mask.png") + " --input " +
                     q(d / "frames") + " --out {OUT}", true},
      {"render", "render -q --dataset " + q(ds) + " --size 128x96 --frames 30-33 --out {OUT} --video {OUT}/v.mp4", true,
       "render.json"},
  };
  std::mt19937 rng(20261218);
  for (const Command& c : commands) {
    SCOPED_TRACE(c.name);
    const fs::path out = d / (c.name + "-out"), ref = d / (c.name + "-ref");
    auto outputs = [&](const fs::path& o, std::vector<std::string>* left = nullptr) { return tree(o, left, c.report); };
    auto argv_for = [&](const fs::path& o) {
      return std::string("exec ") + INNERMOUTH_CLI + " " + im::test::with_out(c.args, q(o)) + " >/dev/null 2>" +
             q(d / "err.txt") + " </dev/null";
    };
    auto spawn = [&](const fs::path& o) {
      const std::string cmd = argv_for(o);
      const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
      pid_t pid = 0;
      EXPECT_EQ(::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
      return pid;
    };
    auto wait_code = [](pid_t pid) {
      int st = 0;
      ::waitpid(pid, &st, 0);
      return WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1;
    };
    // The undisturbed run, timed.
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(wait_code(spawn(ref)), 0) << im::test::slurp(d / "err.txt");
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto want = outputs(ref);
    ASSERT_FALSE(want.empty());
    std::printf("  %s: %.2f s undisturbed, %zu files\n", c.name.c_str(), secs, want.size());
    std::uniform_real_distribution<double> when(0.0, secs);
    int killed = 0, finished = 0;
    for (int k = 0; k < 20; ++k) {
      const pid_t pid = spawn(out);
      std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
      ::kill(pid, SIGKILL);
      const int code = wait_code(pid);
      code == 128 + SIGKILL ? ++killed : ++finished;
      // Whatever is at a final path is whole: the same bytes as the undisturbed run's.
      for (const auto& [rel, bytes] : outputs(out)) {
        ASSERT_TRUE(want.count(rel)) << rel << " is not an output of the command";
        ASSERT_EQ(bytes.size(), want.at(rel).size()) << rel << " after kill " << k;
        ASSERT_TRUE(bytes == want.at(rel)) << rel << " after kill " << k;
      }
      // A command that resumes is killed in pairs: a fresh run, then a run
      // that resumes what the killed one left (otherwise the folder is soon
      // complete and every later run finishes before its kill); the last
      // pair's folder is left to the final run below.
      std::error_code ec;
      if (!c.resumes || (k % 2 == 1 && k != 19)) fs::remove_all(out, ec);
    }
    std::printf("  %s: %d killed, %d finished first\n", c.name.c_str(), killed, finished);
    EXPECT_GE(killed, 10);
    // The next run succeeds, removes every leftover and writes the same bytes.
    std::error_code ec;
    if (!c.resumes) fs::remove_all(out, ec);
    ASSERT_EQ(wait_code(spawn(out)), 0) << im::test::slurp(d / "err.txt");
    std::vector<std::string> left;
    EXPECT_TRUE(outputs(out, &left) == want);
    for (const auto& e : fs::directory_iterator(d))  // staging folders beside --out
      if (is_leftover(e.path().filename().string())) left.push_back(e.path().filename().string());
    EXPECT_TRUE(left.empty()) << left.size() << " leftovers, first " << left.front();
  }
}

// A full disk as the kernel reports it (EFBIG past `ulimit -f`, with SIGXFSZ
// ignored as a shell's `trap '' XFSZ` leaves it): one line naming the file
// (libpng used to print its own line first), nothing at the output path.
TEST(Leftovers, AFullDiskIsOneLineAndLeavesNothing) {
  im::test::TempDir t("leftovers-efbig");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  for (const std::string& args :
       {"make-dataset -q --out " + q(d / "md") + " --mouth-images 2 --subjects 1",
        "preview -q --dataset " + q(ds) + " --size 640x480 --frames 0-1 --out " + q(d / "md")}) {
    SCOPED_TRACE(args);
    const std::string cmd = "bash -c 'trap \"\" XFSZ; ulimit -f 64; exec " + std::string(INNERMOUTH_CLI) + " " + args +
                            "' >/dev/null 2>" + q(d / "err.txt") + " </dev/null";
    const int rc = std::system(cmd.c_str());
    const std::string err = im::test::slurp(d / "err.txt");
    EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 1) << err;
    EXPECT_EQ(lines(err), 1) << err;
    EXPECT_NE(err.find("File too large"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(d / "md"));
    const auto left = im::test::leftovers_in(d);
    EXPECT_TRUE(left.empty()) << left.front();
  }
}
