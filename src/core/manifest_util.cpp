#include "core/manifest_util.h"

#include <algorithm>
#include <thread>

#include "core/problems.h"

namespace im {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return s;
}

std::string quote_str(const std::string& s) {
  std::string q;  // appended: GCC 12 warns falsely (-Wrestrict) on "\"" + string
  q.reserve(s.size() + 2);
  q += '"';
  q += one_line(s);
  q += '"';
  return q;
}

std::string describe(const nlohmann::json& v) {
  std::string d;
  try {
    d = v.dump();
  } catch (const nlohmann::json::exception&) {
    d = "(unprintable value)";  // invalid UTF-8 in a string
  }
  if (d.size() > 60) d = d.substr(0, 57) + "...";
  return one_line(d);
}

bool path_inside(const std::filesystem::path& root, const std::filesystem::path& p) {
  auto r = root.begin(), re = root.end();
  auto q = p.begin(), qe = p.end();
  for (; r != re; ++r, ++q) {
    if (r->empty()) continue;
    if (q == qe || *q != *r) return false;
  }
  return true;
}

bool parse_json_object(const std::string& text, const std::string& file, Problems& p, nlohmann::json& out) {
  try {
    out = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    p.add(file, "", "invalid JSON at byte " + std::to_string(e.byte) + ": " + one_line(e.what()));
    return false;
  }
  if (!out.is_object()) {
    p.add(file, "", "expected a JSON object at the top level, got " + describe(out));
    return false;
  }
  return true;
}

unsigned io_threads(size_t jobs) {
  unsigned hw = std::thread::hardware_concurrency();
  if (hw == 0) hw = 2;
  hw = std::min(hw, 8u);
  return unsigned(std::max<size_t>(1, std::min<size_t>(hw, jobs)));
}

}  // namespace im
