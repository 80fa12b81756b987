// The process's one flite voice, shared by the text timings (flite_timing)
// and the audio alignment (align): flite keeps global state, so it is set up
// once and every analysis holds one lock.
#pragma once
#include <memory>
#include <mutex>

extern "C" {
#include <flite/flite.h>
}

namespace im::phon {

// flite_init() and the cmu_us_kal voice, once (thread-safe); nullptr when
// the voice cannot be loaded.
cst_voice* flite_voice();
// Held around every use of flite.
std::mutex& flite_mutex();

// Runs flite's text synthesis on `text` up to the duration model (segment
// times, no waveform). Call with flite_mutex() held; nullptr on failure.
struct UttDeleter {
  void operator()(cst_utterance* u) const { delete_utterance(u); }
};
std::unique_ptr<cst_utterance, UttDeleter> flite_to_durations(const char* text);

}  // namespace im::phon
