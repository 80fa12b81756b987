#include "core/error.h"

namespace im {
std::string where(const std::string& file, const std::string& field, const std::string& msg) {
  std::string s = file;
  if (!field.empty()) s += ": " + field;
  s += ": " + msg;
  return s;
}
}  // namespace im
