// Errors that reach the user. Every user-facing failure names the file (or the
// option), the field, and what was expected, on one line.
#pragma once
#include <stdexcept>
#include <string>

namespace im {

// Bad input data: a file that is missing, unreadable, or has a wrong field.
// The CLI prints what() and exits 1.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad command-line usage. The CLI prints what() and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "FILE: FIELD: MESSAGE" (FIELD may be empty).
std::string where(const std::string& file, const std::string& field, const std::string& msg);

// Process exit codes (documented in README and --help).
enum ExitCode : int {
  kExitOk = 0,
  kExitInput = 1,    // unreadable or invalid input file, runtime failure
  kExitUsage = 2,    // bad arguments
  kExitDevice = 3,   // no usable Vulkan device / Vulkan failure
};

}  // namespace im
