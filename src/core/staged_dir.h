// An output directory written in full or not at all: everything goes into
// OUT.partial-PID beside OUT, and commit() moves it into place (with
// `force`, an existing OUT is moved aside first and removed only once the
// new one is in). Destroyed without commit() (an error, a crash unwinding),
// the staging directory is removed and OUT is untouched.
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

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

// `message` with every path inside a staging directory this process made
// written as the final path it stands for (OUT.partial-PID/a/b -> OUT/a/b):
// an error names the file the user asked for, not a folder that is gone by
// the time the message is printed.
std::string with_final_paths(std::string message);

// Leftovers of a killed run (kill -9, a crash: nothing could clean up):
// in `dir`, the entries named NAME.partial-PID, NAME.old-PID or
// NAME.tmp-PID[.EXT] (the names StagedDir, OutputSet and the write_*_atomic
// functions use) whose process PID no longer runs on this machine are
// removed. With `prefix`, only those whose name starts with it. Returns how
// many were removed. (A folder shared between machines: a PID is looked up
// on this machine only.)
int remove_stale_leftovers(const std::filesystem::path& dir, const std::string& prefix = "");

// Output files written in full or not at all, all together: each is written
// under a hidden temporary name beside its final one (temp()), and commit()
// renames them all into place at the end. Destroyed without commit(), the
// temporaries are removed, and so are the folders make_dir() created, when
// they are left empty: a failed run leaves nothing at a final path.
class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Creates `dir` and its missing parents (InputError when it cannot),
  // and removes the stale leftovers in it (remove_stale_leftovers).
  void make_dir(const std::filesystem::path& dir);
  // The temporary name to write `final_path` to: DIR/.NAME.tmp-PID.EXT.
  std::filesystem::path temp(const std::filesystem::path& final_path);
  // Renames every temporary written so far into place (InputError naming
  // the file when one cannot be).
  void commit();

 private:
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> files_;  // temp, final
  std::vector<std::filesystem::path> made_;  // folders created, outermost first
};

}  // namespace im
