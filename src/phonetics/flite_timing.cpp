#include "phonetics/flite_timing.h"

#include <climits>
#include <cmath>
#include <memory>
#include <mutex>

extern "C" {
#include <flite/flite.h>
#include <flite/cst_synth.h>
#include <flite/cst_utt_utils.h>
cst_voice* register_cmu_us_kal(const char* voxdir);
}

#include "core/error.h"
#include "phonetics/textgrid.h"

namespace im::phon {
namespace {

std::once_flag g_once;
cst_voice* g_voice = nullptr;
std::mutex g_mutex;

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

struct UttDeleter {
  void operator()(cst_utterance* u) const { delete_utterance(u); }
};

}  // namespace

std::vector<SyllableLine> syllables_from_text(const std::string& text, double fps, double start_s) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError(where("--fps", "", "expected a positive number"));
  if (!(start_s >= 0.0) || !std::isfinite(start_s))
    throw InputError(where("--start", "", "expected a time >= 0 in seconds"));
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(where("--text", "", "empty text; expected words to say"));
  if (text.find('\0') != std::string::npos)
    throw InputError(where("--text", "", "text contains a NUL byte"));
  std::call_once(g_once, [] {
    flite_init();
    g_voice = register_cmu_us_kal(nullptr);
  });
  if (!g_voice) throw InputError(where("--text", "", "flite: cannot load the cmu_us_kal voice"));

  std::vector<SyllableLine> out;
  std::lock_guard<std::mutex> lock(g_mutex);
  std::unique_ptr<cst_utterance, UttDeleter> utt(new_utterance());
  utt_set_input_text(utt.get(), text.c_str());
  utt_init(utt.get(), g_voice);
  if (!apply_synth_method(utt.get(), kToDurations))
    throw InputError(where("--text", "", "flite could not analyse the text"));
  cst_relation* words = utt_relation(utt.get(), "Word");
  for (cst_item* w = words ? relation_head(words) : nullptr; w; w = item_next(w)) {
    cst_item* ws = item_as(w, "SylStructure");
    for (cst_item* syl = ws ? item_daughter(ws) : nullptr; syl; syl = item_next(syl)) {
      SyllableLine s;
      double begin = -1.0;
      for (cst_item* ph = item_daughter(syl); ph; ph = item_next(ph)) {
        const char* name = item_feat_string(ph, "name");
        auto m = map_phone(name ? name : "");
        if (!m)
          throw InputError(where("--text", "", std::string("flite phone \"") + (name ? name : "") +
                                                   "\" has no ASCII spelling"));
        if (m->kind == PhoneKind::Silence) continue;
        if (begin < 0.0) {
          cst_item* seg = item_as(ph, "Segment");
          cst_item* prev = seg ? item_prev(seg) : nullptr;
          begin = prev ? item_feat_float(prev, "end") : 0.0;
        }
        append_phone(s.text, m->ascii);
      }
      if (s.text.empty()) continue;
      const double f = std::round((start_s + begin) * fps);
      if (!(f >= 0.0) || f > static_cast<double>(INT_MAX / 2))
        throw InputError(where("--text", "", "syllable \"" + s.text + "\" falls past the frame range"));
      s.frame = static_cast<int>(f);
      if (!out.empty() && s.frame <= out.back().frame) s.frame = out.back().frame + 1;
      s.line = static_cast<int>(out.size()) + 1;
      out.push_back(std::move(s));
    }
  }
  if (out.empty()) throw InputError(where("--text", "", "no words in the text; expected words to say"));
  return out;
}

}  // namespace im::phon
