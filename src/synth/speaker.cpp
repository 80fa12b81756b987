#include "synth/speaker.h"

#include "synth/rng.h"

namespace im::synth {

Speaker make_speaker(uint64_t seed) {
  Speaker s;
  Rng r(seed_for(seed, 1));
  auto jitter = [&](Rgb& c, float amount) {
    const float k = float(r.uniform(-amount, amount));
    for (float& v : c) v = v * (1.0f + k);
  };
  jitter(s.skin, 0.06f);
  jitter(s.lip, 0.06f);
  jitter(s.teeth, 0.03f);
  s.eye_distance_m = float(0.061 + 0.004 * r.uniform());
  return s;
}

}  // namespace im::synth
