// An output directory written in full or not at all: everything goes into
// OUT.partial-PID beside OUT, and commit() moves it into place (with
// `force`, an existing OUT is moved aside first and removed only once the
// new one is in). Destroyed without commit() (an error, a crash unwinding),
// the staging directory is removed and OUT is untouched.
#pragma once
#include <filesystem>

namespace im {

class StagedDir {
 public:
  // Throws UsageError when `out` exists and !force, InputError when the
  // staging directory cannot be made.
  StagedDir(const std::filesystem::path& out, bool force);
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  const std::filesystem::path& path() const { return stage_; }  // write here
  const std::filesystem::path& out() const { return out_; }
  std::filesystem::path operator/(const std::filesystem::path& p) const { return stage_ / p; }
  void commit();

 private:
  std::filesystem::path out_, stage_;
  bool committed_ = false;
};

}  // namespace im
