// Collects validation problems. A loader uses it in "first" mode (the first
// problem throws InputError, the one-line "FILE: FIELD: what was expected"
// message); `innermouth db check` uses it in "all" mode so that every problem
// of a database is reported in one run. Thread-safe: image checks run on
// several threads.
#pragma once
#include <mutex>
#include <string>
#include <vector>

namespace im {

struct Problem {
  std::string file;   // the file at fault (or the directory)
  std::string field;  // JSON path ("images[3].file"), "size", ... may be empty
  std::string what;   // what was found and what was expected
  std::string line() const;  // "FILE: FIELD: WHAT" (see where())
};

class Problems {
 public:
  enum class Mode { kThrowFirst, kCollectAll };
  explicit Problems(Mode mode = Mode::kThrowFirst) : mode_(mode) {}

  // Throws InputError(line) in kThrowFirst mode; records it otherwise.
  void add(std::string file, std::string field, std::string what);
  // Records an already formatted InputError message (from a helper that
  // throws), e.g. read_image's. Same throw/record behaviour.
  void add_line(const std::string& line);

  bool collecting() const { return mode_ == Mode::kCollectAll; }
  bool empty() const;
  size_t size() const;
  // In the order they were added; sort_lines() first for a stable report
  // when problems came from several threads.
  std::vector<std::string> lines() const;
  void sort_lines();

 private:
  Mode mode_;
  mutable std::mutex mu_;
  std::vector<std::string> lines_;
};

}  // namespace im
