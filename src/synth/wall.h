// The synthetic speaker's inner mouth wall texture (method.md "Inputs" 6): a
// photo-like close-up of moist oral mucosa (pink-red, with subtle vessels,
// a fine bumpy surface and soft wet highlights), derived from the speaker's
// gum and tongue colours. The texture tiles seamlessly (all noise is periodic
// with the image size), and is deterministic in the seed (synth/rng.h only).
#pragma once
#include <cstdint>

#include "core/image.h"
#include "synth/speaker.h"

namespace im::synth {

// An opaque size x size RGBA texture; size in [16, 8192].
Rgba8Image make_wall(uint64_t seed, const Speaker& sp, int size = 512);

}  // namespace im::synth
