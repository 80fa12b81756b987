// Syllable timings without a hand-written file (issue 4): Praat TextGrids as
// the Montreal Forced Aligner writes them (phonetics/textgrid.h) and plain
// text through flite (phonetics/flite_timing.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "phonetics/flite_timing.h"
#include "phonetics/textgrid.h"
#include "test_support.h"

namespace {

using Iv = std::tuple<double, double, std::string>;
struct Tier {
  std::string name;
  std::vector<Iv> iv;
};

std::string num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

// What Praat (and MFA through praatio) writes: the long text format...
std::string long_format(const std::vector<Tier>& tiers, double xmax) {
  std::string s = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0 \nxmax = " + num(xmax) +
                  " \ntiers? <exists> \nsize = " + std::to_string(tiers.size()) + " \nitem []: \n";
  for (size_t k = 0; k < tiers.size(); ++k) {
    s += "    item [" + std::to_string(k + 1) + "]:\n        class = \"IntervalTier\" \n        name = \"" +
         tiers[k].name + "\" \n        xmin = 0 \n        xmax = " + num(xmax) + " \n        intervals: size = " +
         std::to_string(tiers[k].iv.size()) + " \n";
    for (size_t j = 0; j < tiers[k].iv.size(); ++j) {
      const auto& [a, b, t] = tiers[k].iv[j];
      s += "        intervals [" + std::to_string(j + 1) + "]:\n            xmin = " + num(a) +
           " \n            xmax = " + num(b) + " \n            text = \"" + t + "\" \n";
    }
  }
  return s;
}

// ... and the short one.
std::string short_format(const std::vector<Tier>& tiers, double xmax) {
  std::string s = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n" + num(xmax) + "\n<exists>\n" +
                  std::to_string(tiers.size()) + "\n";
  for (const auto& t : tiers) {
    s += "\"IntervalTier\"\n\"" + t.name + "\"\n0\n" + num(xmax) + "\n" + std::to_string(t.iv.size()) + "\n";
    for (const auto& [a, b, x] : t.iv) s += num(a) + "\n" + num(b) + "\n\"" + x + "\"\n";
  }
  return s;
}

// "I take a yellow book and", timed like an MFA alignment.
const Tier kWords{"words",
                  {{0, 0.2, ""},
                   {0.2, 0.4, "i"},
                   {0.4, 0.76, "take"},
                   {0.76, 0.8, "a"},
                   {0.8, 1.2, "yellow"},
                   {1.2, 1.46, "book"},
                   {1.46, 1.7, "and"},
                   {1.7, 2.0, ""}}};
Tier paper_phones(const std::vector<std::string>& p) {
  const double t[] = {0, 0.2, 0.4, 0.5, 0.68, 0.76, 0.8, 0.87, 1.0, 1.07, 1.2, 1.28, 1.36, 1.46, 1.55, 1.62, 1.7, 2.0};
  Tier tier{"phones", {}};
  for (size_t i = 0; i < p.size(); ++i) tier.iv.emplace_back(t[i], t[i + 1], p[i]);
  return tier;
}
const std::vector<std::string> kArpabet = {"sil", "AY1", "T", "EY1", "K",  "AH0", "Y", "EH1", "L",
                                           "OW0", "B",   "UH1", "K", "AE1", "N",  "D", ""};
const std::vector<std::string> kIpa = {"", "aj", "tʰ", "eɪ", "k", "ə", "j", "ɛ", "ɫ",
                                       "oʊ", "b", "ʊ", "kʰ", "æ", "n", "d", "sil"};
const std::vector<std::string> kPaperTexts = {"ai", "teik", "a", "ye", "lou", "buk", "end"};
const std::vector<int> kPaperFrames = {6, 12, 23, 24, 30, 36, 44};

std::vector<std::string> texts(const std::vector<im::SyllableLine>& s) {
  std::vector<std::string> t;
  for (const auto& x : s) t.push_back(x.text);
  return t;
}
std::vector<int> frames(const std::vector<im::SyllableLine>& s) {
  std::vector<int> f;
  for (const auto& x : s) f.push_back(x.frame);
  return f;
}

std::vector<im::SyllableLine> from(const std::string& tg, double fps = 30.0, std::string* tier = nullptr,
                                   const std::string& name = "") {
  return im::phon::syllables_from_textgrid_text(tg, "a.TextGrid", fps, tier, name);
}

// The message of the InputError `f` throws ("" and a test failure if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const im::InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

// Expects "a.TextGrid:LINE: ..." (line > 0 when given) containing `part`.
void expect_tg_error(const std::string& tg, int line, const std::string& part, const std::string& tier = "") {
  const std::string m = error_of([&] { from(tg, 30.0, nullptr, tier); });
  const std::string prefix = "a.TextGrid:" + (line > 0 ? std::to_string(line) + ":" : std::string()) + " ";
  EXPECT_EQ(m.rfind(prefix, 0), 0u) << "expected prefix '" << prefix << "' in: " << m;
  EXPECT_NE(m.find(part), std::string::npos) << "'" << part << "' not in: " << m;
}

}  // namespace

TEST(TextGrid, LongFormatArpabetPaperSentence) {
  const std::string tg = long_format({kWords, paper_phones(kArpabet)}, 2.0);
  std::string tier;
  const auto s = from(tg, 30.0, &tier);
  EXPECT_EQ(tier, "phones");
  EXPECT_EQ(texts(s), kPaperTexts);
  EXPECT_EQ(frames(s), kPaperFrames);
  // line = the line of the first phone's text ("AY1").
  const size_t at = tg.find("\"AY1\"");
  EXPECT_EQ(s[0].line, 1 + static_cast<int>(std::count(tg.begin(), tg.begin() + static_cast<std::ptrdiff_t>(at), '\n')));
}

TEST(TextGrid, ShortFormatAndFileAndIpa) {
  const auto s = from(short_format({kWords, paper_phones(kArpabet)}, 2.0));
  EXPECT_EQ(texts(s), kPaperTexts);
  EXPECT_EQ(frames(s), kPaperFrames);

  // MFA's english_mfa IPA set (aspiration, dark l) gives the same spelling.
  const auto ipa = from(long_format({kWords, paper_phones(kIpa)}, 2.0));
  EXPECT_EQ(texts(ipa), kPaperTexts);
  EXPECT_EQ(frames(ipa), kPaperFrames);

  im::test::TempDir dir("tg");
  const auto p = dir.path() / "a.TextGrid";
  std::ofstream(p, std::ios::binary) << short_format({kWords, paper_phones(kIpa)}, 2.0);
  std::string tier;
  const auto f = im::phon::syllables_from_textgrid(p, 30.0, &tier);
  EXPECT_EQ(texts(f), kPaperTexts);
  EXPECT_EQ(tier, "phones");
  const auto g = im::phon::load_textgrid(p);
  ASSERT_EQ(g.tiers.size(), 2u);
  EXPECT_EQ(g.tiers[0].name, "words");
  EXPECT_EQ(g.tiers[1].intervals.size(), 17u);
  EXPECT_DOUBLE_EQ(g.xmax, 2.0);
}

TEST(TextGrid, LiteralShortFormatWithTextTierAndComments) {
  // A hand-written short file, with a TextTier, a "" quote and a comment.
  const std::string tg =
      "File type = \"ooTextFile\"\n"
      "Object class = \"TextGrid\"\n"
      "\n"
      "0\n1.0\n<exists>\n2\n"
      "\"TextTier\"\n\"notes \"\"x\"\"\"\n0\n1.0\n1\n0.5\n\"mid\"\n"
      "\"IntervalTier\"\n\"MFA phones\"\n0\n1.0\n4\n"
      "0 0.1 \"\"   ! leading silence\n"
      "0.1 0.3 \"DH\"\n"
      "0.3 0.5 \"AH0\"\n"
      "0.5 1.0 \"sp\"\n";
  std::string tier;
  const auto s = from(tg, 30.0, &tier);
  EXPECT_EQ(tier, "MFA phones");  // the only IntervalTier
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].text, "dha");
  EXPECT_EQ(s[0].frame, 3);
  EXPECT_EQ(s[0].line, 21);
  const auto g = im::phon::parse_textgrid(tg, "a.TextGrid");
  ASSERT_EQ(g.tiers.size(), 2u);
  EXPECT_FALSE(g.tiers[0].interval_tier);
  EXPECT_EQ(g.tiers[0].name, "notes \"x\"");
  EXPECT_EQ(g.tiers[0].intervals[0].text, "mid");
}

TEST(TextGrid, SilenceSplitsWordsWithoutAWordTier) {
  // "book and" with and without a word tier: the word tier keeps "k" in
  // "buk"; without it the phones between silences are one word.
  Tier ph{"phones",
          {{0, 0.1, "sil"}, {0.1, 0.2, "B"}, {0.2, 0.3, "UH1"}, {0.3, 0.4, "K"}, {0.4, 0.5, "AE1"},
           {0.5, 0.6, "N"}, {0.6, 0.7, "D"}, {0.7, 0.8, "spn"}, {0.8, 0.9, "S"}, {0.9, 1.0, "IY1"},
           {1.0, 1.1, "sp"}, {1.1, 1.2, "Z"}, {1.2, 1.3, ""}}};
  Tier w{"words", {{0, 0.1, ""}, {0.1, 0.4, "book"}, {0.4, 0.7, "and"}, {0.7, 0.8, "<unk>"},
                   {0.8, 1.0, "see"}, {1.0, 1.1, ""}, {1.1, 1.2, "z"}, {1.2, 1.3, ""}}};
  EXPECT_EQ(texts(from(long_format({ph, w}, 1.3))), (std::vector<std::string>{"buk", "end", "si", "z"}));
  EXPECT_EQ(frames(from(long_format({ph, w}, 1.3))), (std::vector<int>{3, 12, 24, 33}));
  EXPECT_EQ(texts(from(long_format({ph}, 1.3))), (std::vector<std::string>{"bu", "kend", "si", "z"}));
}

TEST(TextGrid, ConsonantOnlyWordsAndClusters) {
  Tier ph{"phones",
          {{0.0, 0.1, "N"}, {0.1, 0.2, "D"},                                        // "nd" (the paper's)
           {0.2, 0.3, "S"}, {0.3, 0.4, "T"}, {0.4, 0.5, "R"}, {0.5, 0.6, "EH1"},   // strength
           {0.6, 0.7, "NG"}, {0.7, 0.8, "TH"},
           {0.8, 0.9, "HH"}, {0.9, 1.0, "M"},                                       // "hmm"
           {1.0, 1.1, "JH"}, {1.1, 1.2, "ER1"}, {1.2, 1.3, "M"}, {1.3, 1.4, "AH0"}, {1.4, 1.5, "N"}}};  // german
  Tier w{"words", {{0, 0.2, "nd"}, {0.2, 0.8, "strength"}, {0.8, 1.0, "hmm"}, {1.0, 1.5, "german"}}};
  const auto s = from(short_format({w, ph}, 1.5));
  EXPECT_EQ(texts(s), (std::vector<std::string>{"nd", "strength", "hm", "jhar", "man"}));
  EXPECT_EQ(frames(s), (std::vector<int>{0, 6, 24, 30, 36}));
}

TEST(TextGrid, SeparatorWhereAJoinWouldReadAsADigraph) {
  // "adhere" AH0 D HH IH1 R -> "a" "d.hir" (not "dhir", ð); "ingrain"
  // IH0 N G R EY1 N -> "i" "n.grein" (not ŋ); "bathhouse" keeps "thh".
  Tier ph{"phones",
          {{0.0, 0.1, "AH0"}, {0.1, 0.2, "D"}, {0.2, 0.3, "HH"}, {0.3, 0.4, "IH1"}, {0.4, 0.5, "R"},
           {0.5, 0.6, "IH0"}, {0.6, 0.7, "N"}, {0.7, 0.8, "G"}, {0.8, 0.9, "R"}, {0.9, 1.0, "EY1"},
           {1.0, 1.1, "N"}, {1.1, 1.2, "S"}, {1.2, 1.3, "HH"}, {1.3, 1.4, "IY1"}, {1.4, 1.5, "TH"},
           {1.5, 1.6, "HH"}, {1.6, 1.7, "AW1"}}};
  Tier w{"words", {{0, 0.5, "adhere"}, {0.5, 1.1, "ingrain"}, {1.1, 1.4, "she"}, {1.4, 1.7, "thhow"}}};
  EXPECT_EQ(texts(from(long_format({w, ph}, 1.7))),
            (std::vector<std::string>{"a", "d.hir", "i", "n.grein", "s.hi", "thhau"}));
  std::string t = "ng";
  im::phon::append_phone(t, "g");
  EXPECT_EQ(t, "ngg");
}

TEST(TextGrid, FramesStrictlyAscendWhenSyllablesShareAFrame) {
  // Three syllables starting within 1/30 s: 3, then bumped to 4 and 5.
  Tier ph{"phones", {{0.100, 0.110, "AA1"}, {0.110, 0.120, "IY1"}, {0.120, 0.5, "UW1"}, {0.5, 1.0, "OW1"}}};
  const auto s = from(long_format({ph}, 1.0));
  EXPECT_EQ(texts(s), (std::vector<std::string>{"a", "i", "u", "ou"}));
  EXPECT_EQ(frames(s), (std::vector<int>{3, 4, 5, 15}));
  EXPECT_EQ(frames(from(long_format({ph}, 1.0), 100.0)), (std::vector<int>{10, 11, 12, 50}));
}

TEST(TextGrid, TierChoiceSpeakerPrefixAndEncodings) {
  Tier ph = paper_phones(kArpabet);
  ph.name = "spk1 - phones";
  Tier w = kWords;
  w.name = "spk1 - words";
  std::string tier;
  EXPECT_EQ(texts(from(long_format({w, ph}, 2.0), 30.0, &tier)), kPaperTexts);
  EXPECT_EQ(tier, "spk1 - phones");
  // An explicit name picks that tier, even where a "phones" tier exists.
  Tier other{"segments", {{0, 0.5, "M"}, {0.5, 1.0, "AA1"}}};
  EXPECT_EQ(texts(from(long_format({other, paper_phones(kArpabet)}, 2.0), 30.0, &tier, "segments")),
            (std::vector<std::string>{"ma"}));
  EXPECT_EQ(tier, "segments");

  // UTF-8 with BOM, UTF-16 LE and BE with BOM (the IPA labels exercise the
  // conversion of non-ASCII characters).
  const std::string utf8 = long_format({kWords, paper_phones(kIpa)}, 2.0);
  EXPECT_EQ(texts(from("\xEF\xBB\xBF" + utf8)), kPaperTexts);
  std::u32string cps;
  for (size_t i = 0; i < utf8.size();) {  // decode UTF-8
    unsigned char c = static_cast<unsigned char>(utf8[i]);
    int n = c < 0x80 ? 1 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
    char32_t cp = n == 1 ? c : (c & (0x7F >> n));
    for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(utf8[i + k]) & 0x3F);
    cps += cp;
    i += n;
  }
  std::string le = "\xFF\xFE", be = "\xFE\xFF";
  for (char32_t cp : cps) {
    ASSERT_LT(cp, 0x10000u);
    le += static_cast<char>(cp & 0xFF);
    le += static_cast<char>(cp >> 8);
    be += static_cast<char>(cp >> 8);
    be += static_cast<char>(cp & 0xFF);
  }
  EXPECT_EQ(texts(from(le)), kPaperTexts);
  EXPECT_EQ(texts(from(be)), kPaperTexts);
}

TEST(TextGrid, PhoneTable) {
  using im::phon::PhoneKind;
  auto a = [](const char* l) {
    auto m = im::phon::map_phone(l);
    return m ? m->ascii : std::string("?");
  };
  // ARPAbet, any case, stress digits ignored.
  EXPECT_EQ(a("EY1"), "ei");
  EXPECT_EQ(a("ey"), "ei");
  EXPECT_EQ(a("AE0"), "e");
  EXPECT_EQ(a("AH2"), "a");
  EXPECT_EQ(a("AO1"), "o");
  EXPECT_EQ(a("ER0"), "ar");
  EXPECT_EQ(a("OW0"), "ou");
  EXPECT_EQ(a("OY1"), "oi");
  EXPECT_EQ(a("AW1"), "au");
  EXPECT_EQ(a("IY1"), "i");
  EXPECT_EQ(a("UW1"), "u");
  EXPECT_EQ(a("TH"), "th");
  EXPECT_EQ(a("DH"), "dh");
  EXPECT_EQ(a("CH"), "ch");
  EXPECT_EQ(a("JH"), "jh");
  EXPECT_EQ(a("SH"), "sh");
  EXPECT_EQ(a("ZH"), "zh");
  EXPECT_EQ(a("Y"), "y");
  EXPECT_EQ(a("NG"), "ng");
  EXPECT_EQ(a("HH"), "h");
  EXPECT_EQ(a("ax"), "a");  // flite's schwa
  // IPA as MFA writes it.
  EXPECT_EQ(a("tʃ"), "ch");
  EXPECT_EQ(a("dʒ"), "jh");
  EXPECT_EQ(a("ɛ"), "e");
  EXPECT_EQ(a("ə"), "a");
  EXPECT_EQ(a("æ"), "e");
  EXPECT_EQ(a("ɪ"), "i");
  EXPECT_EQ(a("ʊ"), "u");
  EXPECT_EQ(a("ɔ"), "o");
  EXPECT_EQ(a("ŋ"), "ng");
  EXPECT_EQ(a("θ"), "th");
  EXPECT_EQ(a("ð"), "dh");
  EXPECT_EQ(a("ʃ"), "sh");
  EXPECT_EQ(a("ʒ"), "zh");
  EXPECT_EQ(a("j"), "y");
  EXPECT_EQ(a("ɹ"), "r");
  EXPECT_EQ(a("aɪ"), "ai");
  EXPECT_EQ(a("eɪ"), "ei");
  EXPECT_EQ(a("oʊ"), "ou");
  EXPECT_EQ(a("ɡ"), "g");
  EXPECT_EQ(a("iː"), "i");
  EXPECT_EQ(a("tʰ"), "t");
  EXPECT_EQ(a("ɾ"), "t");
  EXPECT_EQ(a("n̩"), "n");
  EXPECT_EQ(a("ɚ"), "ar");
  EXPECT_EQ(a("ʔ"), "h");
  EXPECT_EQ(im::phon::map_phone("n̩")->kind, PhoneKind::Consonant);
  EXPECT_EQ(im::phon::map_phone("EY1")->kind, PhoneKind::Vowel);
  for (const char* s : {"", "sil", "SIL", "sp", "spn", "pau", "<eps>"})
    EXPECT_EQ(im::phon::map_phone(s)->kind, PhoneKind::Silence) << s;
  for (const char* s : {"XX", "EY3", "ʘ", "tt", "I"}) EXPECT_FALSE(im::phon::map_phone(s)) << s;
}

TEST(TextGrid, EveryErrorNamesTheLine) {
  const std::string good = long_format({kWords, paper_phones(kArpabet)}, 2.0);
  auto replace = [&](std::string s, const std::string& from_, const std::string& to, size_t nth = 0) {
    size_t p = 0;
    for (size_t k = 0;; ++k) {
      p = s.find(from_, p);
      EXPECT_NE(p, std::string::npos) << from_;
      if (p == std::string::npos) return s;
      if (k == nth) break;
      p += from_.size();
    }
    return s.replace(p, from_.size(), to);
  };
  // line of the nth occurrence of `needle` (1-based)
  auto line_of = [](const std::string& s, const std::string& needle, size_t nth = 0) {
    size_t p = 0;
    for (size_t k = 0; k <= nth; ++k) p = s.find(needle, k == 0 ? 0 : p + 1);
    return 1 + static_cast<int>(std::count(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(p), '\n'));
  };
  const int first_phone_text = line_of(good, "\"AY1\"");

  expect_tg_error(replace(good, "ooTextFile", "ooBinaryFile"), 1, "binary TextGrid");
  expect_tg_error(replace(good, "ooTextFile", "something"), 1, "expected File type = \"ooTextFile\"");
  expect_tg_error(replace(good, "\"TextGrid\"", "\"Pitch\""), 2, "expected Object class = \"TextGrid\"");
  expect_tg_error("", 1, "unexpected end of file");
  expect_tg_error(replace(good, "xmax = 2 ", "xmax = two "), 5, "expected the TextGrid's xmax (a number)");
  expect_tg_error(replace(good, "xmin = 0 ", "xmax = 0 "), 4, "expected the TextGrid's xmin, found 'xmax'");
  expect_tg_error(replace(good, "<exists>", "<maybe>"), 6, "expected <exists> or <absent>");
  expect_tg_error(replace(good, "size = 2", "size = 1.5"), 7, "whole number");
  expect_tg_error(replace(good, "\"IntervalTier\"", "\"PitchTier\""), 10, "\"IntervalTier\" or \"TextTier\"");
  {  // truncated after the last interval's xmin: the line of that xmin
    const size_t cut = good.rfind("xmin = 1.7 ");
    const std::string t = good.substr(0, cut + 11);
    expect_tg_error(t, line_of(good, "xmin = 1.7 ", 1), "unexpected end of file, expected the xmax of interval [17]");
  }
  {  // unterminated string: at the line where it starts
    const std::string t = good.substr(0, good.rfind('"'));
    expect_tg_error(t, 1 + static_cast<int>(std::count(t.begin(), t.end(), '\n')), "unterminated string");
  }
  // an interval that goes backward (xmax < xmin): the line of its xmax
  expect_tg_error(replace(good, "xmax = 0.4 ", "xmax = 0.1 "), line_of(good, "xmax = 0.4 "), "goes backward");
  // overlapping intervals: the second phone starts before the first ends
  expect_tg_error(replace(good, "xmin = 0.4 ", "xmin = 0.3 ", 1), line_of(good, "xmin = 0.4 ", 1) + 1,
                  "before the previous interval ends");
  // unknown phone: named, with its line
  expect_tg_error(replace(good, "\"AY1\"", "\"AY9\""), first_phone_text, "unknown phone \"AY9\"");
  expect_tg_error(replace(good, "\"EY1\"", "\"ʘ\""), line_of(good, "\"EY1\""), "unknown phone \"ʘ\"");
  // negative time of a phone
  {
    Tier ph{"phones", {{-0.5, 0.2, "AA1"}, {0.2, 1.0, ""}}};
    expect_tg_error(short_format({ph}, 1.0), 15, "expected a time >= 0");
  }
  // tier choice
  {
    Tier a{"a", {{0, 1, "AA1"}}}, b{"b", {{0, 1, "IY1"}}};
    expect_tg_error(long_format({a, b}, 1.0), 0, "tier: expected an IntervalTier named \"phones\"");
    expect_tg_error(long_format({a, b}, 1.0), 0, "tier: no IntervalTier named \"c\"", "c");
    Tier s{"phones", {{0, 0.5, "sil"}, {0.5, 1, ""}}};
    expect_tg_error(long_format({s}, 1.0), 0, "no phones (only silence)");
    expect_tg_error(replace(good, "<exists>", "<absent>"), 0, "tiers: none");
  }
  // missing file, bad fps
  {
    const std::string m =
        error_of([] { im::phon::syllables_from_textgrid("/nonexistent/x.TextGrid", 30.0); });
    EXPECT_EQ(m.rfind("/nonexistent/x.TextGrid: ", 0), 0u) << m;
    EXPECT_EQ(error_of([&] { from(good, 0.0); }).rfind("--fps: ", 0), 0u);
  }
  // odd UTF-16
  expect_tg_error(std::string("\xFF\xFE") + "F", 0, "odd number of bytes");
}

TEST(Flite, PaperSentence) {
  const auto s = im::phon::syllables_from_text("I take a yellow book and", 30.0);
  EXPECT_EQ(texts(s), kPaperTexts);
  ASSERT_EQ(s.size(), 7u);
  EXPECT_GE(s[0].frame, 0);
  EXPECT_LE(s[0].frame, 10);  // flite's leading pause is about 0.22 s
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_GT(s[i].frame, s[i - 1].frame);
    EXPECT_EQ(s[i].line, static_cast<int>(i) + 1);
  }
  EXPECT_LT(s.back().frame, 30 * 3);  // a short sentence: well under 3 s
  // An offset shifts every frame by start_s * fps.
  const auto t = im::phon::syllables_from_text("I take a yellow book and", 30.0, 1.0);
  ASSERT_EQ(t.size(), s.size());
  for (size_t i = 0; i < s.size(); ++i) EXPECT_EQ(t[i].frame, s[i].frame + 30);
}

TEST(Flite, ErrorsAndThreads) {
  for (const char* text : {"", "   \n", "... !!! ,"}) {
    const std::string m = error_of([&] { im::phon::syllables_from_text(text, 30.0); });
    EXPECT_EQ(m.rfind("--text: ", 0), 0u) << "'" << text << "': " << m;
  }
  EXPECT_EQ(error_of([] { im::phon::syllables_from_text("hello", -1.0); }).rfind("--fps: ", 0), 0u);
  EXPECT_EQ(error_of([] { im::phon::syllables_from_text("hello", 30.0, -1.0); }).rfind("--start: ", 0), 0u);

  const auto ref = im::phon::syllables_from_text("strength and honour", 30.0);
  std::vector<std::vector<im::SyllableLine>> got(4);
  std::vector<std::thread> th;
  for (size_t k = 0; k < got.size(); ++k)
    th.emplace_back([&, k] { got[k] = im::phon::syllables_from_text("strength and honour", 30.0); });
  for (auto& t : th) t.join();
  for (const auto& g : got) {
    EXPECT_EQ(texts(g), texts(ref));
    EXPECT_EQ(frames(g), frames(ref));
  }
}

namespace {
// Duration in seconds of a PCM WAV file (0 when it cannot be read).
double wav_seconds(const std::string& path) {
  const std::string b = im::test::slurp(path);
  if (b.size() < 12 || b.compare(0, 4, "RIFF") != 0 || b.compare(8, 4, "WAVE") != 0) return 0.0;
  auto u32 = [&](size_t i) {
    return static_cast<uint32_t>(static_cast<unsigned char>(b[i])) |
           (static_cast<uint32_t>(static_cast<unsigned char>(b[i + 1])) << 8) |
           (static_cast<uint32_t>(static_cast<unsigned char>(b[i + 2])) << 16) |
           (static_cast<uint32_t>(static_cast<unsigned char>(b[i + 3])) << 24);
  };
  uint32_t byte_rate = 0, data = 0;
  for (size_t i = 12; i + 8 <= b.size();) {
    const uint32_t n = u32(i + 4);
    if (b.compare(i, 4, "fmt ") == 0 && i + 16 <= b.size()) byte_rate = u32(i + 16);
    if (b.compare(i, 4, "data") == 0) data = n;
    i += 8 + n + (n & 1);
  }
  return byte_rate ? static_cast<double>(data) / byte_rate : 0.0;
}
}  // namespace

TEST(Timings, LibriVoxTranscriptThroughFlite) {
  const std::string dir = "/usr/share/pocketsphinx/test/data/librivox/";
  std::ifstream f(dir + "transcription");
  std::string line;
  ASSERT_TRUE(f && std::getline(f, line)) << "pocketsphinx-testdata is not installed (tools/setup.sh installs it)";
  // "<s> and mister john ... </s> (sense_and_sensibility_01_austen_64kb-0870)"
  const size_t open = line.rfind('(');
  ASSERT_NE(open, std::string::npos);
  const std::string id = line.substr(open + 1, line.find(')', open) - open - 1);
  std::string text = line.substr(0, open);
  for (const char* tag : {"<s>", "</s>"})
    if (auto p = text.find(tag); p != std::string::npos) text.erase(p, std::string(tag).size());

  const auto s = im::phon::syllables_from_text(text, 30.0);
  // Vowel groups of the spelling ("mister" 2, "prudently" 3, a final "e" of a
  // longer word silent) approximate the syllable count.
  int groups = 0;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    int g = 0;
    bool in = false;
    for (size_t i = 0; i < w.size(); ++i) {
      const bool v = std::string("aeiouy").find(static_cast<char>(std::tolower(w[i]))) != std::string::npos;
      if (v && !in) ++g;
      in = v;
    }
    if (w.size() > 2 && w.back() == 'e' && g > 1 && std::string("aeiouy").find(w[w.size() - 2]) == std::string::npos)
      --g;
    groups += std::max(g, 1);
  }
  EXPECT_GE(static_cast<double>(s.size()), 0.8 * groups) << s.size() << " syllables, " << groups << " vowel groups";
  EXPECT_LE(static_cast<double>(s.size()), 1.2 * groups) << s.size() << " syllables, " << groups << " vowel groups";
  for (size_t i = 1; i < s.size(); ++i) ASSERT_GT(s[i].frame, s[i - 1].frame) << i;
  EXPECT_LE(s[0].frame, 10);
  EXPECT_EQ(s[0].text, "end");  // "and"
  // flite speaks at a normal rate: the last syllable starts within the
  // reader's own duration +- 50 %.
  const double secs = wav_seconds(dir + id + ".wav");
  const double last = s.back().frame / 30.0;
  if (secs > 0.0) {
    EXPECT_GT(last, 0.5 * secs) << last << " s vs the recording's " << secs << " s";
    EXPECT_LT(last, 1.5 * secs) << last << " s vs the recording's " << secs << " s";
  } else {
    EXPECT_GT(last, 3.0);
    EXPECT_LT(last, 15.0);
  }
}
