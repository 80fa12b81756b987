// Small helpers shared by the loaders of every manifest-based format (mouth
// and tongue databases, teeth landmarks, animation landmarks), so their
// messages and path rules are the same everywhere.
#pragma once
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <atomic>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/parallel.h"

namespace im {

// Control characters (a parser's "last read" token, odd file names) become
// spaces, so a message stays on one line.
std::string one_line(std::string s);
// "\"" + one_line(s) + "\"".
std::string quote_str(const std::string& s);
// A JSON value as it would be written, cut to 60 characters, on one line.
std::string describe(const nlohmann::json& v);
// True when `p` (absolute, canonical) lies inside `root` (absolute,
// canonical); a trailing empty component of root ("dir/") is ignored.
bool path_inside(const std::filesystem::path& root, const std::filesystem::path& p);
// JSON nesting (issue 15): every JSON input is refused before it is parsed
// when its arrays and objects nest deeper than this (the formats themselves
// need at most 6; glTF extras are the user's). Parsers, printers and
// tinygltf's extras all recurse, and 100,000 levels overflow the stack.
constexpr int kMaxJsonNesting = 64;
// The deepest nesting of `text` ([ and { outside strings; not a validation:
// unbalanced text is left to the parser).
int json_nesting(std::string_view text);
// "" when json_nesting(text) <= kMaxJsonNesting, else the problem's text:
// "JSON nested deeper than 64 levels (docs/reliability.md)".
std::string json_nesting_problem(std::string_view text);
class Problems;
// Parses `text` as a JSON object into `out`. On bad JSON ("invalid JSON at
// byte N: ...") or a top level that is not an object, reports to `p` under
// file `file` and returns false (throws in Problems' kThrowFirst mode); so
// is nesting deeper than kMaxJsonNesting, before any parsing.
bool parse_json_object(const std::string& text, const std::string& file, Problems& p, nlohmann::json& out);
// The "format" and "version" keys that every manifest-based format starts
// with (mouth and tongue databases, teeth and animation landmarks), checked
// the same way for all: a missing or other "format" and a missing or
// unsupported "version" (not an integer among `versions`) are reported to
// `p` under file `file`, fields field_prefix + "format" / "version", as
//   missing; expected "F"        expected "F", got X
//   missing; expected 1 or 2     expected 1 or 2, got X
// Returns the version read when it is supported, else 0. The caller goes on
// with its other keys either way (so `db check` lists every problem); in
// Problems' kThrowFirst mode the first problem throws.
int check_format_version(const nlohmann::json& m, const std::string& file, const std::string& format,
                         std::initializer_list<int> versions, Problems& p, const std::string& field_prefix = "");

// Threads for PNG decoding/encoding of `jobs` files: the machines have 2 to
// 16 cores and PNG work scales well up to a handful of threads.
unsigned io_threads(size_t jobs);

// Runs job(i) for i in [0, n) on a few threads; job returns an error message
// ("" on success). With stop_at_first, indices beyond the lowest failure are
// skipped. Returns the messages by index, independent of the scheduling
// (with stop_at_first: only the lowest failure is guaranteed to be there).
template <class Job>
std::vector<std::string> parallel_errors(size_t n, bool stop_at_first, Job job) {
  std::vector<std::string> err(n);
  const unsigned nt = io_threads(n);
  std::atomic<size_t> next{0};
  std::atomic<size_t> first_fail{n};
  auto worker = [&]() {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= n) return;
      if (stop_at_first && i > first_fail.load()) return;
      std::string e;
      try {
        e = job(i);
      } catch (const std::bad_alloc&) {
        throw;  // not the file's fault: out of memory ends the run (run_threads rethrows it)
      } catch (const std::exception& ex) {
        e = one_line(ex.what());
        if (e.empty()) e = "unexpected error";
      } catch (...) {
        e = "unexpected error";
      }
      if (!e.empty()) {
        err[i] = std::move(e);
        size_t cur = first_fail.load();
        while (i < cur && !first_fail.compare_exchange_weak(cur, i)) {
        }
      }
    }
  };
  run_threads(int(nt), [&](int) { worker(); });
  return err;
}

}  // namespace im
