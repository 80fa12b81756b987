// Render-farm support for real: a single-node Slurm started inside a temp dir
// (tests/farm/slurm_local.sh: its own munged, slurmctld and slurmd on free
// ports), tools/slurm-render.sh submitting the job array and the dependent
// encode to it, and the farm's frames and video compared byte for byte with
// one process's. Needs root and Debian's slurm-wlm and munge (tools/setup.sh);
// a missing Slurm is a failure, not a skip.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/image.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

const fs::path kSource = INNERMOUTH_SOURCE_DIR;
const std::string kCli = INNERMOUTH_CLI;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::string frame_name(int k) {
  char name[16];
  std::snprintf(name, sizeof name, "%04d.png", k);
  return name;
}

// The last `lines` lines of every *.log under `dir` (the jobs' output).
std::string log_tails(const fs::path& dir, int lines = 20) {
  std::string out;
  im::test::run_shell("for f in " + q(dir) + "/*.log; do [ -f \"$f\" ] && { echo \"== $f\"; tail -n " +
                          std::to_string(lines) + " \"$f\"; }; done",
                      out);
  return out;
}

// One throw-away Slurm (tests/farm/slurm_local.sh start DIR), stopped when
// this goes out of scope, also when the test fails half-way.
class LocalSlurm {
 public:
  explicit LocalSlurm(const fs::path& dir) : dir_(dir) {
    started_ = im::test::run_shell(script() + " start " + q(dir_), start_output_) == 0;
    for (const char* d : {"munged", "slurmctld", "slurmd"}) {
      std::ifstream f(dir_ / "run" / (std::string(d) + ".pid"));
      int pid = 0;
      if (f >> pid && pid > 0) pids_.push_back(pid);
    }
  }
  ~LocalSlurm() { stop(); }
  LocalSlurm(const LocalSlurm&) = delete;
  LocalSlurm& operator=(const LocalSlurm&) = delete;

  bool started() const { return started_; }
  const std::string& start_output() const { return start_output_; }
  // The daemons' pids as their pid files gave them after start.
  const std::vector<int>& pids() const { return pids_; }

  // Prefix for a shell command so that sbatch & co. talk to this instance.
  std::string env() const { return "SLURM_CONF=" + q(dir_ / "slurm.conf") + " "; }

  // The tails of the daemons' logs.
  std::string logs() const {
    std::string out;
    im::test::run_shell(script() + " logs " + q(dir_), out);
    return out;
  }

  // Waits until none of `ids` is queued or running; false after `timeout`.
  bool wait(const std::vector<std::string>& ids, std::chrono::seconds timeout) const {
    std::string list;
    for (const auto& id : ids) list += (list.empty() ? "" : ",") + id;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      std::string out;
      if (im::test::run_shell(env() + "squeue -h -o %i -j " + list, out) == 0 && out.empty()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return false;
  }

  // "JobId=.. ArrayTaskId=.. JobState=.. ExitCode=.." for each job (each task of an array).
  std::string states(const std::string& id) const {
    std::string out;
    im::test::run_shell(env() + "scontrol -o show job " + id +
                            " | grep -o 'JobId=[^ ]*\\|ArrayTaskId=[^ ]*\\|JobState=[^ ]*\\|ExitCode=[^ ]*' | paste -sd' '",
                        out);
    return out;
  }

  void stop() {
    if (stopped_) return;
    stopped_ = true;
    std::string out;
    if (im::test::run_shell(script() + " stop " + q(dir_), out) != 0) ADD_FAILURE() << "slurm_local.sh stop: " << out;
  }

 private:
  static std::string script() { return q(kSource / "tests" / "farm" / "slurm_local.sh"); }
  fs::path dir_;
  bool started_ = false, stopped_ = false;
  std::string start_output_;
  std::vector<int> pids_;
};

// Whether `pid` is a live process (a zombie is not).
bool alive(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_s, comm, state;
  return f >> pid_s >> comm >> state && state != "Z";
}

// sbatch's job ids out of slurm-render.sh's "render ID" / "encode ID" lines.
bool job_ids(const std::string& out, std::string& render, std::string& encode) {
  std::istringstream s(out);
  std::string word, id;
  while (s >> word)
    if ((word == "render" || word == "encode") && s >> id) (word == "render" ? render : encode) = id;
  return !render.empty() && !encode.empty();
}

// Smooth colour fields, frame k: what the stand-in render hands out.
im::Rgba8Image pattern(int w, int h, int k) {
  im::Rgba8Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = img.at(x, y);
      p[0] = uint8_t(40 + (x * 150) / w + 9 * k);
      p[1] = uint8_t(30 + (y * 170) / h);
      p[2] = uint8_t(200 - (x + y) * 100 / (w + h) - 7 * k);
      p[3] = 255;
    }
  return img;
}

std::string frames_listing(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.insert(e.path().filename().string());
  std::string s;
  for (const auto& n : names) s += n + " ";
  return s;
}

}  // namespace

// The harness itself, without `innermouth render`: slurm-render.sh submits a
// 4-task array over frames 0-7 whose tasks run a stand-in render (it checks
// the arguments each task gets and copies the task's frames into the shared
// OUT/frames), then the dependent job runs the real `innermouth encode`; its
// MP4 must be the bytes of encoding the same frames directly. Every daemon
// is gone afterwards.
TEST(Farm, SlurmRunsAnArrayAndADependentJob) {
  ASSERT_EQ(::geteuid(), 0u) << "the local Slurm runs as root (SlurmUser=root)";
  im::test::TempDir t("farm");
  const fs::path src = t.path() / "src", out = t.path() / "out", args = t.path() / "args";
  fs::create_directories(src);
  fs::create_directories(args);
  for (int k = 0; k < 8; ++k) im::write_image_atomic(src / frame_name(k), pattern(64, 48, k));

  // The stand-in: `render ... --frames A-B --out DIR -q` copies frames A..B
  // from src/ and records its arguments; everything else is the real CLI.
  const fs::path shim = t.path() / "innermouth";
  {
    std::ofstream f(shim);
    f << "#!/usr/bin/env bash\nset -euo pipefail\n"
         "[ \"$1\" = render ] || exec " << q(kCli) << " \"$@\"\n"
         "all=\"$*\"; shift\n"
         "while [ $# -gt 0 ]; do case \"$1\" in --frames) fr=$2; shift ;; --out) o=$2; shift ;; esac; shift; done\n"
         "echo \"$all\" > " << q(args) << "/$fr.txt\n"
         "mkdir -p \"$o/frames\"\n"
         "for ((k = ${fr%-*}; k <= ${fr#*-}; k++)); do n=$(printf %04d.png $k); cp " << q(src) << "/$n \"$o/frames/.$n\"; "
         "mv \"$o/frames/.$n\" \"$o/frames/$n\"; done\n";
  }
  fs::permissions(shim, fs::perms::owner_all);

  const auto t0 = std::chrono::steady_clock::now();
  LocalSlurm slurm(t.path() / "slurm");
  ASSERT_TRUE(slurm.started()) << slurm.start_output();
  ASSERT_EQ(slurm.pids().size(), 3u) << slurm.start_output();

  std::string sub;
  const int rc = im::test::run_shell(slurm.env() + q(kSource / "tools" / "slurm-render.sh") + " --frames 0-7 --tasks 4 --out " +
                                         q(out) + " --video " + q(t.path() / "farm.mp4") + " --fps 24 --innermouth " +
                                         q(shim) + " --job-name farm-test -- --dataset /nowhere --size 64x48",
                                     sub);
  ASSERT_EQ(rc, 0) << sub;
  std::string render_id, encode_id;
  ASSERT_TRUE(job_ids(sub, render_id, encode_id)) << sub;

  ASSERT_TRUE(slurm.wait({render_id, encode_id}, std::chrono::seconds(45)))
      << "the jobs did not finish within 45 s\n"
      << slurm.states(render_id) << "\n"
      << slurm.states(encode_id) << "\n"
      << log_tails(out / "slurm") << slurm.logs();
  const std::string rs = slurm.states(render_id), es = slurm.states(encode_id);
  const std::string why = rs + "\n" + es + "\n" + log_tails(out / "slurm") + slurm.logs();
  size_t done = 0;
  for (size_t p = rs.find("JobState=COMPLETED"); p != std::string::npos; p = rs.find("JobState=COMPLETED", p + 1)) ++done;
  EXPECT_EQ(done, 4u) << why;
  EXPECT_NE(es.find("JobState=COMPLETED"), std::string::npos) << why;
  EXPECT_NE(es.find("ExitCode=0:0"), std::string::npos) << why;

  // Four tasks, two frames each, with render's arguments as given after --.
  for (const char* fr : {"0-1", "2-3", "4-5", "6-7"})
    EXPECT_EQ(im::test::slurp(args / (std::string(fr) + ".txt")),
              "render --dataset /nowhere --size 64x48 --frames " + std::string(fr) + " --out " + out.string() + " -q\n")
        << fr;
  for (int k = 0; k < 8; ++k)
    EXPECT_EQ(im::test::slurp(out / "frames" / frame_name(k)), im::test::slurp(src / frame_name(k))) << k;

  // The dependent job's MP4 is the direct encode's, byte for byte.
  const auto direct = im::test::run_cli("encode --frames " + src.string() + " --fps 24 --out " +
                                            (t.path() / "direct.mp4").string() + " -q",
                                        t.path());
  ASSERT_EQ(direct.code, 0) << direct.err;
  const std::string farm_mp4 = im::test::slurp(t.path() / "farm.mp4");
  EXPECT_GT(farm_mp4.size(), 100u) << why;
  EXPECT_TRUE(farm_mp4 == im::test::slurp(t.path() / "direct.mp4")) << "the farm's MP4 differs from the direct encode";

  slurm.stop();
  for (int pid : slurm.pids()) EXPECT_FALSE(alive(pid)) << "daemon pid " << pid << " still runs after stop";
  std::string left;
  im::test::run_shell("grep -lsz 'SLURM_CONF=" + (t.path() / "slurm" / "slurm.conf").string() +
                          "' /proc/[0-9]*/environ | grep -v /self/",
                      left);
  EXPECT_EQ(left, "") << "processes of this Slurm left after stop";
  std::fprintf(stderr, "farm: start, 4 tasks + encode, stop in %.1f s\n",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// The real thing: `tools/slurm-render.sh` with 4 tasks over frames 0-7 of a
// small synthetic dataset, then one `innermouth render` process over the
// same frames; every frame (and mask) must be the same bytes, and so must
// the farm's MP4 and the one `innermouth encode` makes of the single run.
TEST(Farm, RenderOnTheFarmMatchesOneProcess) {
  ASSERT_EQ(::geteuid(), 0u) << "the local Slurm runs as root (SlurmUser=root)";
  im::test::TempDir t("farm-render");
  const fs::path ds = t.path() / "ds", farm = t.path() / "farm", single = t.path() / "single";
  auto r = im::test::run_cli("make-dataset --out " + ds.string() + " --mouth-images 40 --subjects 1 -q", t.path());
  ASSERT_EQ(r.code, 0) << r.err;

  LocalSlurm slurm(t.path() / "slurm");
  ASSERT_TRUE(slurm.started()) << slurm.start_output();
  std::string sub;
  const int rc = im::test::run_shell(
      "INNERMOUTH_VALIDATION=1 VK_LAYER_DUPLICATE_MESSAGE_LIMIT=0 " + slurm.env() +
          q(kSource / "tools" / "slurm-render.sh") + " --frames 0-7 --tasks 4 --out " + q(farm) + " --video " +
          q(t.path() / "farm.mp4") + " --innermouth " + q(kCli) + " -- --dataset " + q(ds) + " --size 320x180",
      sub);
  ASSERT_EQ(rc, 0) << sub;
  std::string render_id, encode_id;
  ASSERT_TRUE(job_ids(sub, render_id, encode_id)) << sub;
  ASSERT_TRUE(slurm.wait({render_id, encode_id}, std::chrono::seconds(120)))
      << "the jobs did not finish within 120 s\n"
      << slurm.states(render_id) << "\n"
      << slurm.states(encode_id) << "\n"
      << log_tails(farm / "slurm") << slurm.logs();
  const std::string es = slurm.states(encode_id);
  ASSERT_NE(es.find("JobState=COMPLETED"), std::string::npos)
      << slurm.states(render_id) << "\n" << es << "\n" << log_tails(farm / "slurm") << slurm.logs();
  slurm.stop();

  r = im::test::run_cli("render --dataset " + ds.string() + " --frames 0-7 --size 320x180 --out " + single.string() + " -q",
                        t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* sub_dir : {"frames", "mask"}) {
    EXPECT_EQ(frames_listing(farm / sub_dir), frames_listing(single / sub_dir)) << sub_dir;
    for (int k = 0; k < 8; ++k) {
      const std::string a = im::test::slurp(farm / sub_dir / frame_name(k));
      EXPECT_FALSE(a.empty()) << sub_dir << "/" << frame_name(k) << " missing from the farm's output";
      EXPECT_TRUE(a == im::test::slurp(single / sub_dir / frame_name(k)))
          << sub_dir << "/" << frame_name(k) << " differs between the farm and one process";
    }
  }
  r = im::test::run_cli("encode --frames " + (single / "frames").string() + " --out " + (t.path() / "single.mp4").string() +
                            " -q",
                        t.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string farm_mp4 = im::test::slurp(t.path() / "farm.mp4");
  EXPECT_FALSE(farm_mp4.empty());
  EXPECT_TRUE(farm_mp4 == im::test::slurp(t.path() / "single.mp4")) << "the farm's MP4 differs from the single run's";
}
