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

int check_format_version(const nlohmann::json& m, const std::string& file, const std::string& format,
                         std::initializer_list<int> versions, Problems& p, const std::string& field_prefix) {
  const std::string want_format = "\"" + format + "\"";
  std::string want_version;  // "1", "1 or 2", "1, 2 or 4"
  for (size_t i = 0; i < versions.size(); ++i)
    want_version += (i == 0 ? "" : i + 1 == versions.size() ? " or " : ", ") + std::to_string(versions.begin()[i]);
  const auto fmt = m.find("format");
  const bool format_ok = fmt != m.end() && fmt->is_string() && fmt->get<std::string>() == format;
  if (fmt == m.end())
    p.add(file, field_prefix + "format", "missing; expected " + want_format);
  else if (!format_ok)
    p.add(file, field_prefix + "format", "expected " + want_format + ", got " + describe(*fmt));
  int version = 0;
  const auto ver = m.find("version");
  if (ver == m.end()) {
    p.add(file, field_prefix + "version", "missing; expected " + want_version);
    return 0;
  }
  if (ver->is_number_integer())
    for (const int v : versions)
      if (ver->is_number_unsigned() ? ver->get<uint64_t>() == uint64_t(v) : ver->get<int64_t>() == int64_t(v))
        version = v;
  if (version == 0) p.add(file, field_prefix + "version", "expected " + want_version + ", got " + describe(*ver));
  return format_ok ? version : 0;
}

int json_nesting(std::string_view text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') deepest = std::max(deepest, ++depth);
    else if ((c == ']' || c == '}') && depth > 0) --depth;
  }
  return deepest;
}

std::string json_nesting_problem(std::string_view text) {
  if (json_nesting(text) <= kMaxJsonNesting) return "";
  return "JSON nested deeper than " + std::to_string(kMaxJsonNesting) + " levels (docs/reliability.md)";
}

bool parse_json_object(const std::string& text, const std::string& file, Problems& p, nlohmann::json& out) {
  if (const std::string deep = json_nesting_problem(text); !deep.empty()) {
    p.add(file, "", deep);
    return false;
  }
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
