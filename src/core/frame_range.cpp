#include "core/frame_range.h"

#include <OpenImageIO/filesystem.h>

#include <numeric>

#include "core/error.h"

namespace im {

std::vector<int> parse_frame_range(const std::string& spec, int frames, const std::string& option) {
  std::vector<int> out;
  if (spec.empty()) {
    out.resize(size_t(std::max(0, frames)));
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  const std::string syntax = " (expected OpenImageIO's sequence syntax: 7, 10-59, 1-100x5, 3,7,20-30 or A-)";
  std::string s = spec;
  if (s.back() == '-') s += std::to_string(std::max(0, frames - 1));  // "A-": to the last frame
  if (s.find_first_not_of("0123456789-,xy") != std::string::npos || !OIIO::Filesystem::enumerate_sequence(s, out) ||
      out.empty())
    throw UsageError(option + ": cannot read \"" + spec + "\"" + syntax);
  for (size_t i = 0; i < out.size(); ++i) {
    if (out[i] < 0) throw UsageError(option + ": \"" + spec + "\" names a negative frame" + syntax);
    if (i > 0 && out[i] <= out[i - 1])
      throw UsageError(option + ": \"" + spec + "\" is empty or out of order (frames must ascend, each once: write " +
                       "A-B with A <= B)");
  }
  if (out.back() >= frames)
    throw UsageError(option + ": \"" + spec + "\" goes past the animation's last frame " + std::to_string(frames - 1));
  return out;
}

}  // namespace im
