#include "phonetics/flite_timing.h"

#include <climits>
#include <cmath>
#include <memory>
#include <mutex>

extern "C" {
#include <flite/flite.h>
#include <flite/cst_synth.h>
#include <flite/cst_utt_utils.h>
}

#include "core/error.h"
#include "phonetics/flite_voice.h"
#include "phonetics/textgrid.h"

namespace im::phon {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// flite phone -> the en-us model's phone: the same ARPAbet, uppercase;
// flite's letter-to-sound rules also give "ax" (schwa), which the model
// spells AH.
std::string to_dict_phone(const char* flite_phone) {
  std::string p = upper(flite_phone);
  if (p == "AX") p = "AH";
  return p;
}

}  // namespace

std::vector<SyllableLine> syllables_from_text(const std::string& text, double fps, double start_s) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError(where("--fps", "", "expected a positive number"));
  if (!(start_s >= 0.0) || !std::isfinite(start_s))
    throw InputError(where("--start", "", "expected a time >= 0 in seconds"));
  std::vector<SyllableLine> out;
  for (const FliteWord& w : flite_words(text))
    for (const FliteSyllable& fs : w.syls) {
      SyllableLine s;
      s.text = fs.text;
      const double f = std::round((start_s + fs.begin_s) * fps);
      if (!(f >= 0.0) || f > static_cast<double>(INT_MAX / 2))
        throw InputError(where("--text", "", "syllable \"" + s.text + "\" falls past the frame range"));
      s.frame = static_cast<int>(f);
      if (!out.empty() && s.frame <= out.back().frame) s.frame = out.back().frame + 1;
      s.line = static_cast<int>(out.size()) + 1;
      out.push_back(std::move(s));
    }
  return out;
}

// Walks flite's Word -> SylStructure -> syllable -> phone relations.
std::vector<FliteWord> flite_words(const std::string& text) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(where("--text", "", "empty text; expected words to say"));
  if (text.find('\0') != std::string::npos) throw InputError(where("--text", "", "text contains a NUL byte"));
  if (!flite_voice()) throw InputError(where("--text", "", "flite: cannot load the cmu_us_kal voice"));
  std::vector<FliteWord> out;
  std::lock_guard<std::mutex> lock(flite_mutex());
  std::unique_ptr<cst_utterance, UttDeleter> utt = flite_to_durations(text.c_str());
  if (!utt)
    throw InputError(where("--text", "", "flite could not analyse the text"));
  cst_relation* words = utt_relation(utt.get(), "Word");
  for (cst_item* w = words ? relation_head(words) : nullptr; w; w = item_next(w)) {
    FliteWord fw;
    const char* wn = item_feat_string(w, "name");
    fw.word = lower(wn ? wn : "");
    cst_item* ws = item_as(w, "SylStructure");
    bool first = true;
    for (cst_item* syl = ws ? item_daughter(ws) : nullptr; syl; syl = item_next(syl)) {
      FliteSyllable s;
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
        if (!fw.phones.empty()) fw.phones += ' ';
        fw.phones += to_dict_phone(name);
        fw.end_s = item_feat_float(ph, "end");
      }
      if (s.text.empty()) continue;
      s.begin_s = begin;
      if (first) fw.begin_s = begin;
      first = false;
      fw.syls.push_back(std::move(s));
    }
    if (fw.syls.empty() || fw.word.empty()) continue;
    out.push_back(std::move(fw));
  }
  if (out.empty()) throw InputError(where("--text", "", "no words in the text; expected words to say"));
  return out;
}

}  // namespace im::phon
