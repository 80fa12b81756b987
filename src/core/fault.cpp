#include "core/fault.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace im {
namespace fault_detail {

namespace {
struct Plan {
  bool count_only = false;
  int kind = -1;
  uint64_t n = 0;
};
std::atomic<uint64_t> counts[4];
std::atomic<bool> parsed{false};
Plan plan;

const char* const kNames[4] = {"alloc", "write", "rename", "submit"};

void report() {
  std::fprintf(stderr, "innermouth: fault counts: alloc %llu write %llu rename %llu submit %llu\n",
               (unsigned long long)counts[0].load(), (unsigned long long)counts[1].load(),
               (unsigned long long)counts[2].load(), (unsigned long long)counts[3].load());
}

// Read once, before main (no allocation: operator new may already ask).
bool arm() {
  const char* v = std::getenv("INNERMOUTH_FAULT");
  if (!v || !*v) return false;
  if (std::strcmp(v, "count") == 0) {
    plan.count_only = true;
    std::atexit(report);
    return true;
  }
  for (int k = 0; k < 4; ++k) {
    const size_t len = std::strlen(kNames[k]);
    if (std::strncmp(v, kNames[k], len) == 0 && v[len] == ':') {
      char* end = nullptr;
      const unsigned long long n = std::strtoull(v + len + 1, &end, 10);
      if (end && *end == '\0' && n > 0) {
        plan.kind = k;
        plan.n = n;
        return true;
      }
    }
  }
  std::fprintf(stderr, "innermouth: INNERMOUTH_FAULT=%s is not KIND:N (alloc, write, rename, submit) or count; ignored\n", v);
  return false;
}
}  // namespace

std::atomic<bool> armed{arm()};

bool hit(Fault f) {
  const int k = int(f);
  const uint64_t i = counts[k].fetch_add(1, std::memory_order_relaxed) + 1;
  return !plan.count_only && plan.kind == k && i == plan.n;
}

}  // namespace fault_detail

const char* fault_note() { return " (injected: INNERMOUTH_FAULT)"; }

}  // namespace im
