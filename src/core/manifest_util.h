// Small helpers shared by the loaders of every manifest-based format (mouth
// and tongue databases, teeth landmarks, animation landmarks), so their
// messages and path rules are the same everywhere.
#pragma once
#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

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
class Problems;
// Parses `text` as a JSON object into `out`. On bad JSON ("invalid JSON at
// byte N: ...") or a top level that is not an object, reports to `p` under
// file `file` and returns false (throws in Problems' kThrowFirst mode).
bool parse_json_object(const std::string& text, const std::string& file, Problems& p, nlohmann::json& out);
// Threads for PNG decoding/encoding of `jobs` files: the machines have 2 to
// 16 cores and PNG work scales well up to a handful of threads.
unsigned io_threads(size_t jobs);

}  // namespace im
