#include "phonetics/flite_voice.h"

extern "C" cst_voice* register_cmu_us_kal(const char* voxdir);

namespace im::phon {
namespace {

// flite's text synthesis method (synth.c, synth_method_text) up to the
// duration model: segment times without the waveform.
const cst_synth_module kToDurations[] = {
    {"tokenizer_func", default_tokenization},
    {"textanalysis_func", default_textanalysis},
    {"pos_tagger_func", default_pos_tagger},
    {"phrasing_func", default_phrasing},
    {"lexical_insertion_func", default_lexical_insertion},
    {"pause_insertion_func", default_pause_insertion},
    {"intonation_func", cart_intonation},
    {"postlex_func", nullptr},
    {"duration_model_func", cart_duration},
    {nullptr, nullptr},
};

}  // namespace

cst_voice* flite_voice() {
  static std::once_flag once;
  static cst_voice* voice = nullptr;
  std::call_once(once, [] {
    flite_init();
    voice = register_cmu_us_kal(nullptr);
  });
  return voice;
}

std::mutex& flite_mutex() {
  static std::mutex m;
  return m;
}

std::unique_ptr<cst_utterance, UttDeleter> flite_to_durations(const char* text) {
  cst_voice* v = flite_voice();
  if (!v) return nullptr;
  std::unique_ptr<cst_utterance, UttDeleter> utt(new_utterance());
  utt_set_input_text(utt.get(), text);
  utt_init(utt.get(), v);
  if (!apply_synth_method(utt.get(), kToDurations)) return nullptr;
  return utt;
}

}  // namespace im::phon
