#include "core/staged_dir.h"

#include <unistd.h>

#include <string>

#include "core/error.h"

namespace fs = std::filesystem;

namespace im {

StagedDir::StagedDir(const fs::path& out_in, bool force) {
  if (out_in.empty()) throw UsageError("--out: a directory is required");
  std::error_code ec;
  out_ = out_in.lexically_normal();
  if (out_.filename().empty()) out_ = out_.parent_path();
  if (fs::exists(out_, ec) && !force)
    throw UsageError("--out: " + out_.string() + " already exists; pass --force to replace it");
  const fs::path parent = out_.has_parent_path() ? out_.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  stage_ = parent / (out_.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(stage_, ec);
  if (!fs::create_directories(stage_, ec) || ec)
    throw InputError(where(stage_.string(), "", "cannot create the staging directory: " + ec.message()));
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
  fs::rename(stage_, out_, ec);
  if (ec) {
    std::error_code e2;
    if (!old.empty()) fs::rename(old, out_, e2);
    throw InputError(where(out_.string(), "", "cannot move the finished output into place: " + ec.message()));
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace im
