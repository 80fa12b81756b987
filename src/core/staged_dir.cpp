#include "core/staged_dir.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include <cctype>
#include <cstring>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/fault.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace im {

namespace {
// Every staging directory of this process and its final path, kept after
// the StagedDir is gone: the message of the error that unwound it is
// printed later.
std::mutex stages_mutex;
std::vector<std::pair<std::string, std::string>>& stages() {
  static std::vector<std::pair<std::string, std::string>> s;
  return s;
}
}  // namespace

std::string with_final_paths(std::string message) {
  std::lock_guard<std::mutex> lock(stages_mutex);
  for (const auto& [stage, out] : stages())
    for (size_t at = 0; (at = message.find(stage, at)) != std::string::npos; at += out.size())
      message.replace(at, stage.size(), out);
  return message;
}

StagedDir::StagedDir(const fs::path& out_in, bool force) {
  if (out_in.empty()) throw UsageError("--out: a directory is required");
  std::error_code ec;
  out_ = out_in.lexically_normal();
  if (out_.filename().empty()) out_ = out_.parent_path();
  if (fs::exists(out_, ec) && !force)
    throw UsageError("--out: " + out_.string() + " already exists; pass --force to replace it");
  const fs::path parent = out_.has_parent_path() ? out_.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  remove_stale_leftovers(parent, out_.filename().string() + ".");
  stage_ = parent / (out_.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(stage_, ec);
  if (!fs::create_directories(stage_, ec) || ec)
    throw InputError(where(stage_.string(), "", "cannot create the staging directory: " + ec.message()));
  std::lock_guard<std::mutex> lock(stages_mutex);
  stages().emplace_back(stage_.string(), out_.string());
}

StagedDir::~StagedDir() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(stage_, ec);
}

void StagedDir::commit() {
  std::error_code ec;
  const fs::path parent = out_.has_parent_path() ? out_.parent_path() : fs::path(".");
  fs::path old;
  if (fs::exists(out_, ec)) {
    old = parent / (out_.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::remove_all(old, ec);
    fs::rename(out_, old, ec);
    if (ec) throw InputError(where(out_.string(), "", "cannot move the existing directory aside: " + ec.message()));
  }
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(stage_, out_, ec);
  if (ec) {
    std::error_code e2;
    if (!old.empty()) fs::rename(old, out_, e2);
    throw InputError(where(out_.string(), "", "cannot move the finished output into place: " + ec.message()));
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

namespace {

// The PID in NAME.partial-PID, NAME.old-PID or NAME.tmp-PID[.EXT]; 0 when
// the name is not one of these.
long leftover_pid(const std::string& name) {
  for (const char* tag : {".partial-", ".old-", ".tmp-"}) {
    const size_t at = name.rfind(tag);
    if (at == std::string::npos) continue;
    size_t i = at + std::strlen(tag), j = i;
    while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
    if (j == i || j - i > 9) continue;
    const bool tmp = std::strcmp(tag, ".tmp-") == 0;
    if (j != name.size() && !(tmp && name[j] == '.')) continue;
    return std::stol(name.substr(i, j - i));
  }
  return 0;
}

bool running(long pid) { return pid == ::getpid() || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH; }

}  // namespace

int remove_stale_leftovers(const fs::path& dir, const std::string& prefix) {
  int n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const std::string bare = !name.empty() && name[0] == '.' ? name.substr(1) : name;
    if (!prefix.empty() && bare.rfind(prefix, 0) != 0 && name.rfind(prefix, 0) != 0) continue;
    const long pid = leftover_pid(name);
    if (pid <= 0 || running(pid)) continue;
    std::error_code e2;
    if (fs::remove_all(it->path(), e2) > 0) ++n;
  }
  return n;
}

OutputSet::~OutputSet() {
  std::error_code ec;
  for (const auto& [tmp, fin] : files_) fs::remove(tmp, ec);
  for (auto it = made_.rbegin(); it != made_.rend(); ++it) fs::remove(*it, ec);  // only when empty
}

void OutputSet::make_dir(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> missing;
  for (fs::path p = dir.lexically_normal(); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec))
    throw InputError(where(dir.string(), "", "cannot create the directory: " + (ec ? ec.message() : "not a directory")));
  made_.insert(made_.end(), missing.rbegin(), missing.rend());
  remove_stale_leftovers(dir);
}

fs::path OutputSet::temp(const fs::path& final_path) {
  fs::path t = final_path.parent_path() /
               ("." + final_path.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                final_path.extension().string());
  files_.emplace_back(t, final_path);
  return t;
}

void OutputSet::commit() {
  std::error_code ec;
  for (size_t i = 0; i < files_.size(); ++i) {
    const auto& [tmp, fin] = files_[i];
    if (!fs::exists(tmp, ec)) continue;  // registered, never written
    if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
    else fs::rename(tmp, fin, ec);
    if (ec) throw InputError(where(fin.string(), "", "cannot move the finished file into place: " + ec.message()));
  }
  files_.clear();
  made_.clear();
}

}  // namespace im
