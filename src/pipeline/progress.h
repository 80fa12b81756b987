// Progress lines of the pipeline's jobs: each job takes a Say and calls it
// with one line (no newline) per step; the CLI prints them to stderr or, with
// -q, passes an empty Say.
#pragma once
#include <cstdio>
#include <functional>
#include <string>

namespace im::pipeline {

using Say = std::function<void(const std::string&)>;

// printf into a std::string (lines are short: cut at 1,023 bytes).
template <class... A>
std::string format(const char* fmt, A... args) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// Calls `say` when there is one.
inline void tell(const Say& say, const std::string& line) {
  if (say) say(line);
}

}  // namespace im::pipeline
