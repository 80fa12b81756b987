#include "detail/search_policy.h"

#include <stdexcept>

namespace im {

const char* search_mode_name(SearchMode m) {
  switch (m) {
    case SearchMode::Auto: return "auto";
    case SearchMode::Pruned: return "pruned";
    case SearchMode::Exhaustive: return "exhaustive";
  }
  return "?";
}

SearchMode parse_search_mode(const std::string& s) {
  if (s == "auto") return SearchMode::Auto;
  if (s == "pruned") return SearchMode::Pruned;
  if (s == "exhaustive") return SearchMode::Exhaustive;
  throw std::invalid_argument("search mode \"" + s + "\": expected auto, pruned or exhaustive");
}

}  // namespace im
