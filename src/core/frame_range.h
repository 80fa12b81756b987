// Frame ranges as users write them (`--frames`): OpenImageIO's sequence
// syntax, parsed by OIIO's Filesystem::enumerate_sequence, as oiiotool and
// render farms use it:
//   "7"          one frame
//   "10-59"      10 to 59, inclusive
//   "1-100x5"    1, 6, 11, ..., 96 (every 5th)
//   "3,7,20-30"  several, comma-separated
// and "A-" (A to the last frame). Frames must ascend with no repeats and lie
// in [0, frames); an empty spec means every frame.
#pragma once
#include <string>
#include <vector>

namespace im {

// The frames of `spec` in ascending order. Throws UsageError naming
// `option` ("--frames: ...") when the spec is malformed, descends, repeats a
// frame or goes past the last frame (frames - 1).
std::vector<int> parse_frame_range(const std::string& spec, int frames, const std::string& option = "--frames");

}  // namespace im
