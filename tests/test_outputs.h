// Output trees compared as a user would (the issue 15 tests): files at
// their final paths, a run's leftovers apart, JSON without its timings.
#pragma once
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "test_support.h"

namespace im::test {

namespace fs = std::filesystem;

// A PID that ran and is gone: a child that exited and was reaped.
inline pid_t dead_pid() {
  const pid_t p = ::fork();
  if (p == 0) ::_exit(0);
  int st = 0;
  ::waitpid(p, &st, 0);
  return p;
}

// The leftovers of a run: staging folders, old copies and temporaries.
inline bool is_leftover(const std::string& name) {
  return name.find(".partial-") != std::string::npos || name.find(".old-") != std::string::npos ||
         name.find(".tmp-") != std::string::npos;
}

// A file's bytes; a JSON file's without its timings (keys ending in "_ms",
// "seconds", "fps") and render's per-frame "stats" (how this run made the
// frame: its search policy depends on the frames before it in the run),
// which differ from run to run while the pixels do not.
inline void drop_timings(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& k = it.key();
      if ((k.size() > 3 && k.compare(k.size() - 3, 3, "_ms") == 0) || k == "seconds" || k == "fps" || k == "stats")
        it = j.erase(it);
      else
        drop_timings(*it++);
    }
  } else if (j.is_array()) {
    for (auto& v : j) drop_timings(v);
  }
}
inline std::string comparable(const fs::path& p) {
  std::string b = im::test::slurp(p);
  if (p.extension() != ".json") return b;
  nlohmann::json j = nlohmann::json::parse(b, nullptr, false);
  if (j.is_discarded()) return b;  // a half-written JSON stays different
  drop_timings(j);
  return j.dump();
}

// Every file under `dir` (relative path -> bytes), leftovers listed apart,
// without `skip` (a file about the run itself, e.g. render.json's counts and
// flicker, which no two runs share).
inline std::map<std::string, std::string> tree(const fs::path& dir, std::vector<std::string>* leftovers = nullptr,
                                               const std::string& skip = "") {
  std::map<std::string, std::string> m;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return m;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), dir).string();
    if (is_leftover(it->path().filename().string())) {
      if (leftovers) leftovers->push_back(rel);
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && rel != skip) m[rel] = comparable(it->path());
  }
  return m;
}

// A command line with every {OUT} replaced by `out`.
inline std::string with_out(std::string args, const std::string& out) {
  for (size_t at; (at = args.find("{OUT}")) != std::string::npos;) args.replace(at, 5, out);
  return args;
}

// A detail sequence's input in `dir`: frames/f0.png .. f{n-1}.png (the
// dataset's first database images, n <= 10) and mask.png (a box in the mouth).
inline void write_detail_inputs(const fs::path& dir, const fs::path& ds, int n) {
  fs::create_directories(dir / "frames");
  for (int i = 0; i < n; ++i)
    fs::copy_file(ds / "mouth-db" / ("00000" + std::to_string(i) + ".png"), dir / "frames" / ("f" + std::to_string(i) + ".png"));
  const auto db0 = im::read_image(ds / "mouth-db" / "000000.png");
  im::Rgba8Image mask(db0.width, db0.height);
  for (int y = db0.height / 3; y < 2 * db0.height / 3; ++y)
    for (int x = db0.width / 4; x < 3 * db0.width / 4; ++x) std::fill_n(mask.at(x, y), 4, uint8_t(255));
  im::write_image_atomic(dir / "mask.png", mask);
}

// The leftovers directly in `dir` (staging folders beside an output).
inline std::vector<std::string> leftovers_in(const fs::path& dir) {
  std::vector<std::string> v;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (is_leftover(e.path().filename().string())) v.push_back(e.path().filename().string());
  return v;
}

// The CLI with extra environment (`env` is "NAME=VALUE ..."), stderr kept
// (stdout discarded), killed after 120 s.
inline CliResult run_cli_env(const std::string& env, const std::string& args, const fs::path& scratch) {
  const auto e = scratch / "stderr.txt";
  // A hang is a failure too: killed after 120 s (exit 137).
  const std::string cmd = env + " timeout -s KILL 120 " + INNERMOUTH_CLI + " " + args + " >/dev/null 2>\"" + e.string() +
                          "\" </dev/null";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : WIFSIGNALED(rc) ? 128 + WTERMSIG(rc) : -1, slurp(e), ""};
}

}  // namespace im::test
