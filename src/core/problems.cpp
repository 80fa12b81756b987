#include "core/problems.h"

#include <algorithm>

#include "core/error.h"

namespace im {

std::string Problem::line() const { return where(file, field, what); }

void Problems::add(std::string file, std::string field, std::string what) {
  add_line(where(file, field, what));
}

void Problems::add_line(const std::string& line) {
  if (mode_ == Mode::kThrowFirst) throw InputError(line);
  std::lock_guard<std::mutex> lk(mu_);
  lines_.push_back(line);
}

bool Problems::empty() const {
  std::lock_guard<std::mutex> lk(mu_);
  return lines_.empty();
}
size_t Problems::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return lines_.size();
}
std::vector<std::string> Problems::lines() const {
  std::lock_guard<std::mutex> lk(mu_);
  return lines_;
}
void Problems::sort_lines() {
  std::lock_guard<std::mutex> lk(mu_);
  std::stable_sort(lines_.begin(), lines_.end());
}

}  // namespace im
