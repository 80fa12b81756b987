// The synthetic speaker's appearance, shared by every generator of issue 3 so
// the animation's skin texture, the teeth photo and the wall belong to the
// same person. The mouth database's seven subjects are other people (the
// paper's database excludes the animated speaker); they get their own looks
// from the mouth-image generator.
#pragma once
#include <array>
#include <cstdint>

namespace im::synth {

using Rgb = std::array<float, 3>;  // linear-ish 0..255 sRGB values

struct Speaker {
  Rgb skin{196, 146, 120};      // cheek skin
  Rgb lip{168, 82, 84};         // lip vermilion
  Rgb gum{196, 92, 98};         // gingiva
  Rgb teeth{226, 218, 196};     // mean enamel shade (teeth vary around it)
  Rgb mouth_dark{38, 12, 16};   // the dark cavity between the rows
  Rgb tongue{190, 96, 102};     // tongue body
  Rgb iris{88, 62, 40};
  Rgb brow{62, 44, 34};
  float eye_distance_m = 0.063f;  // between the eye centres (metres, glTF units)
};

// The speaker for a seed: small, deterministic variations of the defaults.
Speaker make_speaker(uint64_t seed);

}  // namespace im::synth
