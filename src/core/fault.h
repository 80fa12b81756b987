// Fault injection for the tests (issue 15, docs/reliability.md): with
// INNERMOUTH_FAULT=KIND:N in the environment, the Nth operation of that kind
// in the process fails as the real failure would, so that a test can sweep N
// and check that every failure ends cleanly. KIND is one of
//   alloc   the Nth operator new throws std::bad_alloc (the CLI binary only;
//           not in a sanitizer build, whose runtime owns operator new)
//   write   the Nth file write fails as with a full disk (ENOSPC)
//   rename  the Nth rename of a finished file into place fails (EIO)
//   submit  the Nth Vulkan queue submission fails (VK_ERROR_DEVICE_LOST)
// INNERMOUTH_FAULT=count prints how many of each the run made, on stderr at
// exit ("innermouth: fault counts: alloc A write W rename R submit S").
// Without the variable each check is one relaxed atomic load.
#pragma once
#include <atomic>
#include <cstdint>

namespace im {

enum class Fault : int { kAlloc = 0, kWrite = 1, kRename = 2, kSubmit = 3 };

namespace fault_detail {
extern std::atomic<bool> armed;  // the variable is set
bool hit(Fault f);
}  // namespace fault_detail

// True when this operation is the one chosen to fail.
inline bool fault_now(Fault f) {
  return fault_detail::armed.load(std::memory_order_relaxed) && fault_detail::hit(f);
}

// The text the injected failure adds to its message.
const char* fault_note();

}  // namespace im
