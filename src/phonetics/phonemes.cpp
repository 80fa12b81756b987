#include "phonetics/phonemes.h"

#include <algorithm>
#include <array>

#include "core/error.h"
#include "core/utf8.h"

namespace im::phon {

namespace {

using P = Phoneme;
using Pl = Place;

constexpr std::array<PhonemeInfo, kPhonemeCount> kInfo{{
    {P::kA, true, Pl::kBackVowel, false, "a", "a"},
    {P::kE, true, Pl::kFrontVowel, true, "e", "e"},
    {P::kI, true, Pl::kFrontVowel, false, "i", "i"},
    {P::kO, true, Pl::kBackVowel, false, "o", "o"},
    {P::kU, true, Pl::kBackVowel, false, "u", "u"},
    {P::kP, false, Pl::kBilabial, false, "p", "p"},
    {P::kB, false, Pl::kBilabial, false, "b", "b"},
    {P::kM, false, Pl::kBilabial, false, "m", "m"},
    {P::kW, false, Pl::kBilabial, false, "w", "w"},
    {P::kF, false, Pl::kLabioDental, false, "f", "f"},
    {P::kV, false, Pl::kLabioDental, false, "v", "v"},
    {P::kTh, false, Pl::kDental, true, "\xce\xb8", "th"},       // θ
    {P::kDh, false, Pl::kDental, true, "\xc3\xb0", "dh"},       // ð
    {P::kT, false, Pl::kAlveolar, true, "t", "t"},
    {P::kD, false, Pl::kAlveolar, true, "d", "d"},
    {P::kS, false, Pl::kAlveolar, true, "s", "s"},
    {P::kZ, false, Pl::kAlveolar, true, "z", "z"},
    {P::kN, false, Pl::kAlveolar, true, "n", "n"},
    {P::kL, false, Pl::kAlveolar, true, "l", "l"},
    {P::kCh, false, Pl::kPalatoAlveolar, true, "t\xca\x83", "ch"},  // tʃ
    {P::kJh, false, Pl::kPalatoAlveolar, true, "d\xca\x92", "jh"},  // dʒ
    {P::kSh, false, Pl::kPalatoAlveolar, true, "\xca\x83", "sh"},   // ʃ
    {P::kZh, false, Pl::kPalatoAlveolar, true, "\xca\x92", "zh"},   // ʒ
    {P::kR, false, Pl::kPalatoAlveolar, true, "r", "r"},
    {P::kJ, false, Pl::kPalatal, true, "j", "y"},
    {P::kK, false, Pl::kVelar, false, "k", "k"},
    {P::kG, false, Pl::kVelar, false, "g", "g"},
    {P::kNg, false, Pl::kVelar, false, "\xc5\x8b", "ng"},  // ŋ
    {P::kH, false, Pl::kGlottal, false, "h", "h"},
}};

struct Spelling {
  std::string_view text;
  P p0;
  int n;  // 1 or 2 phonemes
  P p1 = P::kA;
};

// Extra spellings (aliases); the IPA and ASCII spellings of kInfo are added
// to the table at start-up.
const Spelling kAliases[] = {
    {"\xc9\x9b", P::kE, 1},  // ɛ
    {"\xc3\xa6", P::kE, 1},  // æ
    {"\xc9\x99", P::kA, 1},  // ə
    {"\xca\x8c", P::kA, 1},  // ʌ
    {"\xc9\x91", P::kA, 1},  // ɑ
    {"\xc9\x90", P::kA, 1},  // ɐ
    {"\xc9\x94", P::kO, 1},  // ɔ
    {"\xc9\x92", P::kO, 1},  // ɒ
    {"\xc9\xaa", P::kI, 1},  // ɪ
    {"\xc9\xa8", P::kI, 1},  // ɨ
    {"\xca\x8a", P::kU, 1},  // ʊ
    {"\xca\x89", P::kU, 1},  // ʉ
    {"\xc9\x9c", P::kA, 2, P::kR},  // ɜ
    {"\xc9\x9d", P::kA, 2, P::kR},  // ɝ
    {"\xc9\x9a", P::kA, 2, P::kR},  // ɚ
    {"\xca\xa7", P::kCh, 1},  // ʧ
    {"\xca\xa4", P::kJh, 1},  // ʤ
    {"\xc9\xb9", P::kR, 1},   // ɹ
    {"\xc9\xbb", P::kR, 1},   // ɻ
    {"\xc9\xa1", P::kG, 1},   // ɡ
    {"\xc9\x9f", P::kG, 1},   // ɟ
    {"\xc9\xbe", P::kT, 1},   // ɾ
    {"\xc9\xab", P::kL, 1},   // ɫ
    {"\xca\x8e", P::kL, 1},   // ʎ
    {"\xc9\xb2", P::kN, 1},   // ɲ
    {"\xc9\xb1", P::kM, 1},   // ɱ
    {"\xca\x94", P::kH, 1},   // ʔ
    {"\xc3\xa7", P::kH, 1},   // ç
    {"\xca\x8d", P::kW, 1},   // ʍ
    {"\xca\x8b", P::kV, 1},   // ʋ
    {"\xc3\xa1", P::kA, 1},   // á
    {"\xc3\xa9", P::kE, 1},   // é
    {"\xc3\xad", P::kI, 1},   // í
    {"\xc3\xb3", P::kO, 1},   // ó
    {"\xc3\xba", P::kU, 1},   // ú
    {"\xc3\xa0", P::kA, 1},   // à
    {"\xc3\xa8", P::kE, 1},   // è
    {"\xc3\xac", P::kI, 1},   // ì
    {"\xc3\xb2", P::kO, 1},   // ò
    {"\xc3\xb9", P::kU, 1},   // ù
};

// Spellings bucketed by first byte, longest first.
struct Table {
  std::array<std::vector<Spelling>, 256> by_first;
};

const Table& table() {
  static const Table t = [] {
    Table r;
    auto add = [&](const Spelling& s) { r.by_first[static_cast<unsigned char>(s.text[0])].push_back(s); };
    for (const PhonemeInfo& i : kInfo) {
      add({i.ipa, i.phoneme, 1});
      if (i.ascii != i.ipa) add({i.ascii, i.phoneme, 1});
    }
    for (const Spelling& s : kAliases) add(s);
    for (auto& v : r.by_first)
      std::stable_sort(v.begin(), v.end(), [](const Spelling& a, const Spelling& b) { return a.text.size() > b.text.size(); });
    return r;
  }();
  return t;
}


bool ignorable(uint32_t cp) {
  return cp == '.' || cp == 0x02C8 || cp == 0x02CC || cp == 0x02D0 || cp == 0x02D1 || cp == 0x02B0 ||
         cp == 0x02B7 || cp == 0x02B2 || (cp >= 0x0300 && cp <= 0x036F);
}

}  // namespace

std::string_view place_name(Place p) {
  switch (p) {
    case Place::kFrontVowel: return "front vowel";
    case Place::kBackVowel: return "back vowel";
    case Place::kBilabial: return "bilabial";
    case Place::kLabioDental: return "labio-dental";
    case Place::kDental: return "dental";
    case Place::kAlveolar: return "alveolar";
    case Place::kPalatoAlveolar: return "palato-alveolar";
    case Place::kPalatal: return "palatal";
    case Place::kVelar: return "velar";
    case Place::kGlottal: return "glottal";
  }
  return "";
}

const PhonemeInfo& phoneme_info(Phoneme p) { return kInfo[size_t(p)]; }
std::span<const PhonemeInfo> all_phonemes() { return kInfo; }

PhonemeParse parse_syllable_phonemes(std::string_view text) {
  PhonemeParse r;
  const Table& t = table();
  // ASCII letters are case-insensitive: match against a lower-cased copy
  // (multi-byte sequences are unchanged, so offsets are the same).
  std::string low(text);
  for (char& c : low)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  const std::string_view s = low;
  int col = 1;
  for (size_t i = 0; i < s.size(); ++col) {
    uint32_t cp = 0;
    const size_t n = utf8_decode(s, i, cp);
    if (n == 0) {
      static const char* hex = "0123456789ABCDEF";
      const unsigned char c = static_cast<unsigned char>(s[i]);
      r.ok = false;
      r.error_byte = i;
      r.error_column = col;
      r.error_text = std::string("\\x") + hex[c >> 4] + hex[c & 15];
      return r;
    }
    if (ignorable(cp)) {
      i += n;
      continue;
    }
    const Spelling* best = nullptr;
    for (const Spelling& sp : t.by_first[static_cast<unsigned char>(s[i])])
      if (s.compare(i, sp.text.size(), sp.text) == 0) {
        best = &sp;  // longest first
        break;
      }
    if (!best) {
      r.ok = false;
      r.error_byte = i;
      r.error_column = col;
      r.error_text = std::string(text.substr(i, n));
      return r;
    }
    r.phonemes.push_back(best->p0);
    r.offsets.push_back(uint32_t(i));
    if (best->n == 2) {
      r.phonemes.push_back(best->p1);
      r.offsets.push_back(uint32_t(i));
    }
    // Columns count code points: a multi-code-point spelling ("tʃ", "th")
    // advances the column by each of them.
    for (size_t k = i + n; k < i + best->text.size();) {
      uint32_t c2;
      k += std::max<size_t>(1, utf8_decode(s, k, c2));
      ++col;
    }
    i += best->text.size();
  }
  return r;
}

std::string ascii_spelling(std::span<const Phoneme> ps) {
  std::string s;
  for (Phoneme p : ps) s += phoneme_info(p).ascii;
  return s;
}

std::string_view expected_phonemes_hint() {
  return "expected phonemes in IPA or ASCII: vowels a e i o u, consonants p b m w f v th/\xce\xb8 dh/\xc3\xb0 "
         "t d s z n l ch/t\xca\x83 jh/d\xca\x92 sh/\xca\x83 zh/\xca\x92 r y/j k g ng/\xc5\x8b h, "
         "or \"_\" for a pause";
}

ParsedSyllable make_syllable(std::string text, int frame, int line, const std::string& context) {
  ParsedSyllable s;
  s.frame = frame;
  s.line = line;
  const std::string pre = context.empty() ? "" : context + ": ";
  if (text == kPauseText) {
    s.pause = true;
    s.text = std::move(text);
    return s;
  }
  PhonemeParse p = parse_syllable_phonemes(text);
  if (!p.ok)
    throw InputError(pre + "syllable \"" + text + "\": unknown phoneme \"" + p.error_text + "\" at character " +
                     std::to_string(p.error_column) + " (" + std::string(expected_phonemes_hint()) + ")");
  if (p.phonemes.empty())
    throw InputError(pre + "syllable \"" + text + "\" has no phonemes (" + std::string(expected_phonemes_hint()) +
                     ")");
  s.phonemes = std::move(p.phonemes);
  s.offsets = std::move(p.offsets);
  s.text = std::move(text);
  return s;
}

}  // namespace im::phon
