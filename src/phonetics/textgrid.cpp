#include "phonetics/textgrid.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "core/error.h"

namespace im::phon {
namespace {

[[noreturn]] void fail_at(const std::string& name, int line, const std::string& msg) {
  throw InputError(name + ":" + std::to_string(line) + ": " + msg);
}

std::string num_str(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// A label as it may be quoted in a one-line message (no control bytes).
std::string shown(std::string_view s) {
  std::string out;
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// UTF-8 without BOM from UTF-8 (BOM optional) or UTF-16 with BOM.
std::string to_utf8(const std::string& bytes, const std::string& name) {
  auto b = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() >= 3 && b(0) == 0xEF && b(1) == 0xBB && b(2) == 0xBF) return bytes.substr(3);
  const bool le = bytes.size() >= 2 && b(0) == 0xFF && b(1) == 0xFE;
  const bool be = bytes.size() >= 2 && b(0) == 0xFE && b(1) == 0xFF;
  if (!le && !be) return bytes;
  if (bytes.size() % 2 != 0) throw InputError(where(name, "", "UTF-16 file with an odd number of bytes"));
  std::string out;
  out.reserve(bytes.size() / 2);
  int line = 1;
  for (size_t i = 2; i < bytes.size(); i += 2) {
    uint32_t u = le ? (b(i) | (b(i + 1) << 8)) : ((b(i) << 8) | b(i + 1));
    if (u >= 0xD800 && u < 0xDC00) {
      if (i + 3 >= bytes.size()) fail_at(name, line, "invalid UTF-16: a lone high surrogate");
      i += 2;
      uint32_t lo = le ? (b(i) | (b(i + 1) << 8)) : ((b(i) << 8) | b(i + 1));
      if (lo < 0xDC00 || lo >= 0xE000) fail_at(name, line, "invalid UTF-16: a high surrogate without a low one");
      u = 0x10000 + ((u - 0xD800) << 10) + (lo - 0xDC00);
    } else if (u >= 0xDC00 && u < 0xE000) {
      fail_at(name, line, "invalid UTF-16: a lone low surrogate");
    }
    if (u == '\n') ++line;
    append_utf8(out, u);
  }
  return out;
}

// --- Tokens of Praat's text format -----------------------------------------

struct Token {
  enum Kind { Number, String, Flag, Bad } kind = Bad;
  std::string text;    // string value, flag, or the bad span
  double number = 0.0;
  int line = 0;
  std::string label;   // the word before "=" on the same line, if any
};

std::vector<Token> tokenize(const std::string& s, const std::string& name) {
  std::vector<Token> out;
  std::string pending;
  int pending_line = 0;
  int line = 1;
  size_t i = 0;
  int equals_line = 0;  // line of an '=' not yet followed by its value
  auto push = [&](Token t) {
    if (!pending.empty() && pending_line == t.line) t.label = pending;
    pending.clear();
    equals_line = 0;
    out.push_back(std::move(t));
  };
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; };
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (is_space(c)) {
      ++i;
    } else if (c == '!') {  // comment to the end of the line
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (c == '"') {
      Token t;
      t.kind = Token::String;
      t.line = line;
      ++i;
      bool closed = false;
      while (i < s.size()) {
        if (s[i] == '"') {
          if (i + 1 < s.size() && s[i + 1] == '"') {
            t.text += '"';
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        if (s[i] == '\n') ++line;
        t.text += s[i++];
      }
      if (!closed) fail_at(name, t.line, "unterminated string, expected a closing '\"'");
      push(std::move(t));
    } else if (c == '<') {
      Token t;
      t.kind = Token::Flag;
      t.line = line;
      while (i < s.size() && !is_space(s[i])) {
        t.text += s[i];
        if (s[i++] == '>') break;
      }
      push(std::move(t));
    } else if (c == '[') {  // "[1]" indices of the long format
      while (i < s.size() && s[i] != ']' && s[i] != '\n') ++i;
      if (i < s.size() && s[i] == ']') ++i;
    } else if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') {
      Token t;
      t.line = line;
      const size_t start = i;
      while (i < s.size() && !is_space(s[i])) ++i;
      t.text = s.substr(start, i - start);
      const char* first = t.text.data() + (t.text[0] == '+' ? 1 : 0);
      const char* last = t.text.data() + t.text.size();
      auto [p, ec] = std::from_chars(first, last, t.number);
      t.kind = (ec == std::errc() && p == last && std::isfinite(t.number)) ? Token::Number : Token::Bad;
      push(std::move(t));
    } else if (c == '=' || c == ':') {
      if (c == '=') equals_line = line;
      ++i;
    } else {  // a word: a label such as "xmin", "intervals", "tiers?"
      const size_t start = i;
      while (i < s.size() && !is_space(s[i]) && s[i] != '=' && s[i] != ':' && s[i] != '[' && s[i] != '"' &&
             s[i] != '<' && s[i] != '!')
        ++i;
      if (equals_line == line) {  // "xmax = two": a bad value, not a label
        Token t;
        t.line = line;
        t.text = s.substr(start, i - start);
        push(std::move(t));
        continue;
      }
      pending = s.substr(start, i - start);
      pending_line = line;
    }
  }
  return out;
}

class Reader {
 public:
  Reader(std::vector<Token> t, std::string name) : t_(std::move(t)), name_(std::move(name)) {}

  const Token& next(const std::string& what) {
    if (pos_ >= t_.size()) {
      const int line = t_.empty() ? 1 : t_.back().line;
      fail_at(name_, line, "unexpected end of file, expected " + what);
    }
    return t_[pos_++];
  }

  // `labels`: accepted labels ("a|b"); a value without a label is accepted too.
  void check_label(const Token& t, const std::string& labels, const std::string& what) {
    if (t.label.empty() || labels.empty()) return;
    size_t a = 0;
    while (a <= labels.size()) {
      size_t b = labels.find('|', a);
      if (b == std::string::npos) b = labels.size();
      if (labels.compare(a, b - a, t.label) == 0) return;
      a = b + 1;
    }
    fail_at(name_, t.line, "expected " + what + ", found '" + shown(t.label) + "'");
  }

  double number(const std::string& labels, const std::string& what) {
    const Token& t = next(what);
    if (t.kind != Token::Number)
      fail_at(name_, t.line, "expected " + what + " (a number), found " + describe(t));
    check_label(t, labels, what);
    // Every number here is a time: at most 1,000,000 s either way (the frame
    // limit, 999,999, at the lowest frame rate, 1 fps), so that no later
    // product with a frame rate can overflow.
    if (!(std::abs(t.number) <= 1e6))
      fail_at(name_, t.line, what + " is " + num_str(t.number) + " s; times are at most 1000000 s either way");
    return t.number;
  }

  size_t count(const std::string& labels, const std::string& what) {
    const Token& t = next(what);
    if (t.kind != Token::Number || t.number < 0 || t.number != std::floor(t.number) || t.number > 1e8)
      fail_at(name_, t.line, "expected " + what + " (a whole number >= 0), found " + describe(t));
    check_label(t, labels, what);
    return static_cast<size_t>(t.number);
  }

  const Token& string(const std::string& labels, const std::string& what) {
    const Token& t = next(what);
    if (t.kind != Token::String)
      fail_at(name_, t.line, "expected " + what + " (a \"string\"), found " + describe(t));
    check_label(t, labels, what);
    return t;
  }

  const Token& flag(const std::string& what) {
    const Token& t = next(what);
    if (t.kind != Token::Flag) fail_at(name_, t.line, "expected " + what + ", found " + describe(t));
    return t;
  }

  int last_line() const { return pos_ == 0 ? 1 : t_[pos_ - 1].line; }

 private:
  static std::string describe(const Token& t) {
    switch (t.kind) {
      case Token::Number: return "the number " + t.text;
      case Token::String: return "the string \"" + shown(t.text.substr(0, 40)) + "\"";
      case Token::Flag: return "'" + shown(t.text) + "'";
      default: return "'" + shown(t.text.substr(0, 40)) + "'";
    }
  }

  std::vector<Token> t_;
  size_t pos_ = 0;
  std::string name_;
};

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return o;
}

bool tier_is(const std::string& tier_name, const std::string& want) {
  const std::string n = lower(tier_name);
  if (n == want) return true;
  const std::string suffix = " - " + want;  // MFA multi-speaker: "SPEAKER - phones"
  return n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string tier_list(const TextGrid& g) {
  std::string s;
  for (const auto& t : g.tiers) {
    if (!s.empty()) s += ", ";
    s += "\"" + shown(t.name) + "\"" + (t.interval_tier ? "" : " (TextTier)");
  }
  return s.empty() ? "none" : s;
}

// --- Phone table ------------------------------------------------------------

struct Entry {
  const char* ascii;
  PhoneKind kind;
};
constexpr PhoneKind V = PhoneKind::Vowel;
constexpr PhoneKind C = PhoneKind::Consonant;

const std::unordered_map<std::string, Entry>& arpabet_table() {
  static const std::unordered_map<std::string, Entry> t = {
      {"AA", {"a", V}},   {"AE", {"e", V}},   {"AH", {"a", V}},   {"AO", {"o", V}},  {"AW", {"au", V}},
      {"AY", {"ai", V}},  {"AX", {"a", V}},   {"AXR", {"ar", V}}, {"EH", {"e", V}},  {"ER", {"ar", V}},
      {"EY", {"ei", V}},  {"IH", {"i", V}},   {"IX", {"i", V}},   {"IY", {"i", V}},  {"OW", {"ou", V}},
      {"OY", {"oi", V}},  {"UH", {"u", V}},   {"UW", {"u", V}},   {"UX", {"u", V}},  {"B", {"b", C}},
      {"CH", {"ch", C}},  {"D", {"d", C}},    {"DH", {"dh", C}},  {"DX", {"t", C}},  {"EL", {"l", C}},
      {"EM", {"m", C}},   {"EN", {"n", C}},   {"F", {"f", C}},    {"G", {"g", C}},   {"HH", {"h", C}},
      {"HV", {"h", C}},   {"JH", {"jh", C}},  {"K", {"k", C}},    {"L", {"l", C}},   {"M", {"m", C}},
      {"N", {"n", C}},    {"NG", {"ng", C}},  {"NX", {"n", C}},   {"P", {"p", C}},   {"Q", {"h", C}},
      {"R", {"r", C}},    {"S", {"s", C}},    {"SH", {"sh", C}},  {"T", {"t", C}},   {"TH", {"th", C}},
      {"V", {"v", C}},    {"W", {"w", C}},    {"WH", {"w", C}},   {"Y", {"y", C}},   {"Z", {"z", C}},
      {"ZH", {"zh", C}},
  };
  return t;
}

const std::unordered_map<std::string, Entry>& ipa_table() {
  static const std::unordered_map<std::string, Entry> t = {
      // vowels
      {"ɑ", {"a", V}}, {"a", {"a", V}}, {"ʌ", {"a", V}}, {"ə", {"a", V}}, {"ɐ", {"a", V}},
      {"ɛ", {"e", V}}, {"æ", {"e", V}}, {"e", {"e", V}},
      {"ɪ", {"i", V}}, {"i", {"i", V}}, {"ɨ", {"i", V}},
      {"ɔ", {"o", V}}, {"ɒ", {"o", V}}, {"o", {"o", V}},
      {"ʊ", {"u", V}}, {"u", {"u", V}}, {"ʉ", {"u", V}},
      {"ɝ", {"ar", V}}, {"ɚ", {"ar", V}}, {"ɜ", {"ar", V}},
      {"aɪ", {"ai", V}}, {"aj", {"ai", V}}, {"ɑɪ", {"ai", V}},
      {"aʊ", {"au", V}}, {"aw", {"au", V}}, {"ɑʊ", {"au", V}},
      {"eɪ", {"ei", V}}, {"ej", {"ei", V}},
      {"oʊ", {"ou", V}}, {"ow", {"ou", V}}, {"əʊ", {"ou", V}}, {"əw", {"ou", V}},
      {"ɔɪ", {"oi", V}}, {"ɔj", {"oi", V}}, {"oɪ", {"oi", V}},
      {"ɪə", {"i", V}}, {"ɛə", {"e", V}}, {"eə", {"e", V}}, {"ʊə", {"u", V}},
      // consonants
      {"p", {"p", C}}, {"b", {"b", C}}, {"m", {"m", C}}, {"f", {"f", C}}, {"v", {"v", C}},
      {"θ", {"th", C}}, {"ð", {"dh", C}},
      {"t", {"t", C}}, {"d", {"d", C}}, {"s", {"s", C}}, {"z", {"z", C}}, {"n", {"n", C}}, {"l", {"l", C}},
      {"tʃ", {"ch", C}}, {"ʧ", {"ch", C}}, {"dʒ", {"jh", C}}, {"ʤ", {"jh", C}},
      {"ʃ", {"sh", C}}, {"ʒ", {"zh", C}}, {"ɹ", {"r", C}}, {"r", {"r", C}}, {"ɻ", {"r", C}},
      {"j", {"y", C}}, {"k", {"k", C}}, {"g", {"g", C}}, {"ɡ", {"g", C}}, {"ŋ", {"ng", C}},
      {"h", {"h", C}}, {"ɦ", {"h", C}}, {"w", {"w", C}}, {"ʍ", {"w", C}},
      // allophones of MFA's english_mfa set
      {"ɾ", {"t", C}}, {"ɫ", {"l", C}}, {"ʎ", {"l", C}}, {"ɲ", {"n", C}}, {"ɱ", {"m", C}},
      {"c", {"k", C}}, {"ɟ", {"g", C}}, {"ʔ", {"h", C}}, {"ç", {"h", C}}, {"x", {"h", C}},
      {"ʋ", {"v", C}},
  };
  return t;
}

// IPA modifier letters and combining marks that do not change the phoneme.
std::string strip_modifiers(std::string_view s) {
  static const char* const mods[] = {
      "ʰ", "ʷ", "ʲ", "ː", "ˑ", "\xCC\xAA" /* U+032A dental */, "\xCC\xA9" /* U+0329 syllabic */,
      "\xCC\x83" /* U+0303 nasal */, "ˈ", "ˌ", "\xCD\xA1" /* U+0361 tie */, "\xCC\xAF" /* U+032F */,
      "\xCC\x9A" /* U+031A unreleased */, "\xCC\x8D" /* U+030D syllabic above */};
  std::string out;
  size_t i = 0;
  while (i < s.size()) {
    bool skipped = false;
    for (const char* m : mods) {
      const std::string_view mv(m);
      if (s.substr(i, mv.size()) == mv) {
        i += mv.size();
        skipped = true;
        break;
      }
    }
    if (!skipped) out += s[i++];
  }
  return out;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(where(path.string(), "", "cannot open the TextGrid file"));
  std::stringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw InputError(where(path.string(), "", "cannot read the TextGrid file"));
  return ss.str();
}

}  // namespace

std::optional<AsciiPhone> map_phone(std::string_view label) {
  while (!label.empty() && (label.front() == ' ' || label.front() == '\t')) label.remove_prefix(1);
  while (!label.empty() && (label.back() == ' ' || label.back() == '\t' || label.back() == '\r' ||
                            label.back() == '\n'))
    label.remove_suffix(1);
  const std::string lo = lower(label);
  if (lo.empty() || lo == "sil" || lo == "sp" || lo == "spn" || lo == "pau" || lo == "h#" || lo == "brth" ||
      lo == "<eps>" || lo == "<sil>")
    return AsciiPhone{"", PhoneKind::Silence};
  const bool ascii = std::all_of(label.begin(), label.end(), [](char c) { return (c & 0x80) == 0; });
  if (ascii) {
    std::string up(label);
    for (char& c : up)
      if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    if (!up.empty() && (up.back() == '0' || up.back() == '1' || up.back() == '2')) up.pop_back();
    const auto& a = arpabet_table();
    if (auto it = a.find(up); it != a.end()) return AsciiPhone{it->second.ascii, it->second.kind};
  }
  const auto& ipa = ipa_table();
  const std::string base = strip_modifiers(label);
  if (auto it = ipa.find(base); it != ipa.end()) return AsciiPhone{it->second.ascii, it->second.kind};
  return std::nullopt;
}

TextGrid parse_textgrid(const std::string& bytes, const std::string& name) {
  Reader r(tokenize(to_utf8(bytes, name), name), name);
  TextGrid g;
  {
    const Token& t = r.string("type", "File type = \"ooTextFile\"");
    if (t.text == "ooBinaryFile")
      fail_at(name, t.line, "binary TextGrid; expected a text TextGrid (File type = \"ooTextFile\")");
    if (t.text != "ooTextFile" && t.text != "ooTextFile short")
      fail_at(name, t.line, "expected File type = \"ooTextFile\", found \"" + shown(t.text) + "\"");
    const Token& c = r.string("class", "Object class = \"TextGrid\"");
    if (c.text != "TextGrid")
      fail_at(name, c.line, "expected Object class = \"TextGrid\", found \"" + shown(c.text) + "\"");
  }
  g.xmin = r.number("xmin", "the TextGrid's xmin");
  g.xmax = r.number("xmax", "the TextGrid's xmax");
  if (g.xmax < g.xmin) fail_at(name, r.last_line(), "the TextGrid's xmax is before its xmin");
  const Token& f = r.flag("tiers? <exists> or <absent>");
  if (f.text != "<exists>" && f.text != "<absent>")
    fail_at(name, f.line, "expected <exists> or <absent>, found '" + shown(f.text) + "'");
  if (f.text == "<absent>") return g;
  const size_t ntiers = r.count("size", "the number of tiers (size = N)");
  for (size_t k = 0; k < ntiers; ++k) {
    TextGridTier tier;
    const std::string tno = "tier " + std::to_string(k + 1);
    const Token& cls = r.string("class", "class = \"IntervalTier\" or \"TextTier\" of " + tno);
    tier.line = cls.line;
    if (cls.text == "IntervalTier") {
      tier.interval_tier = true;
    } else if (cls.text == "TextTier") {
      tier.interval_tier = false;
    } else {
      fail_at(name, cls.line, "expected class = \"IntervalTier\" or \"TextTier\", found \"" + shown(cls.text) + "\"");
    }
    tier.name = r.string("name", "the name of " + tno).text;
    const std::string tn = "tier \"" + shown(tier.name) + "\"";
    tier.xmin = r.number("xmin", "the xmin of " + tn);
    tier.xmax = r.number("xmax", "the xmax of " + tn);
    if (tier.xmax < tier.xmin) fail_at(name, r.last_line(), "the xmax of " + tn + " is before its xmin");
    const size_t n = r.count("size", std::string("the number of ") + (tier.interval_tier ? "intervals" : "points") +
                                         " of " + tn + " (size = N)");
    tier.intervals.reserve(std::min<size_t>(n, 1u << 16));
    for (size_t j = 0; j < n; ++j) {
      TextGridInterval iv;
      const std::string ino = (tier.interval_tier ? "interval [" : "point [") + std::to_string(j + 1) + "] of " + tn;
      if (tier.interval_tier) {
        iv.xmin = r.number("xmin", "the xmin of " + ino);
        iv.xmax = r.number("xmax", "the xmax of " + ino);
        const int xline = r.last_line();
        const Token& text = r.string("text", "the text of " + ino);
        iv.text = text.text;
        iv.line = text.line;
        if (iv.xmax < iv.xmin)
          fail_at(name, xline, ino + " goes backward: xmax " + num_str(iv.xmax) + " < xmin " + num_str(iv.xmin) +
                                   ", expected xmin <= xmax");
        if (!tier.intervals.empty() && iv.xmin < tier.intervals.back().xmax - 1e-9)
          fail_at(name, xline, ino + " starts at " + num_str(iv.xmin) + ", before the previous interval ends (" +
                                   num_str(tier.intervals.back().xmax) +
                                   "); expected intervals in time order without overlap");
      } else {
        iv.xmin = iv.xmax = r.number("number|time", "the time of " + ino);
        const Token& mark = r.string("mark", "the mark of " + ino);
        iv.text = mark.text;
        iv.line = mark.line;
      }
      tier.intervals.push_back(std::move(iv));
    }
    g.tiers.push_back(std::move(tier));
  }
  return g;
}

TextGrid load_textgrid(const std::filesystem::path& path) {
  return parse_textgrid(read_file(path), path.string());
}

void append_phone(std::string& syllable, std::string_view ascii) {
  if (!syllable.empty() && !ascii.empty()) {
    const char a = syllable.back(), b = ascii.front();
    if ((b == 'h' && (a == 't' || a == 'd' || a == 's' || a == 'z')) || (b == 'g' && a == 'n')) syllable += '.';
  }
  syllable += ascii;
}

std::vector<SyllableLine> group_syllables(const std::vector<TimedPhone>& phones, double fps,
                                          const std::string& name) {
  std::vector<SyllableLine> out;
  auto emit = [&](size_t a, size_t b) {  // phones [a, b) are one syllable
    SyllableLine s;
    for (size_t i = a; i < b; ++i) append_phone(s.text, phones[i].ascii);
    const double f = std::round(phones[a].start_s * fps);
    if (!(f >= 0.0) || f > static_cast<double>(kMaxFrame))
      throw InputError(where(name, "", "syllable \"" + s.text + "\" at " + num_str(phones[a].start_s) +
                                           " s: expected a time >= 0 within the frame range (frames 0.." +
                                           std::to_string(kMaxFrame) + ", docs/reliability.md)"));
    s.frame = static_cast<int>(f);
    if (!out.empty() && s.frame <= out.back().frame) s.frame = out.back().frame + 1;  // strictly ascending
    s.line = phones[a].line;
    out.push_back(std::move(s));
  };
  size_t i = 0;
  while (i < phones.size()) {
    if (phones[i].kind == PhoneKind::Silence) {
      ++i;
      continue;
    }
    size_t e = i;  // one word: a run of non-silent phones with the same word id
    while (e < phones.size() && phones[e].kind != PhoneKind::Silence && phones[e].word == phones[i].word) ++e;
    std::vector<size_t> vowels;
    for (size_t k = i; k < e; ++k)
      if (phones[k].kind == PhoneKind::Vowel) vowels.push_back(k);
    if (vowels.empty()) {
      emit(i, e);
    } else {
      size_t start = i;
      for (size_t v = 0; v < vowels.size(); ++v) {
        const size_t end = (v + 1 == vowels.size()) ? e : vowels[v] + 1;
        emit(start, end);
        start = end;
      }
    }
    i = e;
  }
  return out;
}

std::vector<SyllableLine> syllables_from_textgrid_text(const std::string& bytes, const std::string& name,
                                                       double fps, std::string* tier_used,
                                                       const std::string& tier_name) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError(where("--fps", "", "expected a positive number"));
  const TextGrid g = parse_textgrid(bytes, name);
  const TextGridTier* phones = nullptr;
  if (!tier_name.empty()) {
    for (const auto& t : g.tiers)
      if (t.interval_tier && t.name == tier_name) phones = &t;
    if (!phones)
      throw InputError(where(name, "tier", "no IntervalTier named \"" + shown(tier_name) +
                                               "\"; tiers: " + tier_list(g)));
  } else {
    for (const auto& t : g.tiers)
      if (t.interval_tier && tier_is(t.name, "phones") && !phones) phones = &t;
    if (!phones) {
      int n = 0;
      for (const auto& t : g.tiers)
        if (t.interval_tier) {
          ++n;
          phones = &t;
        }
      if (n != 1)
        throw InputError(where(name, "tier",
                               "expected an IntervalTier named \"phones\" or a single IntervalTier; tiers: " +
                                   tier_list(g)));
    }
  }
  const TextGridTier* words = nullptr;
  for (const auto& t : g.tiers)
    if (&t != phones && t.interval_tier && tier_is(t.name, "words") && !words) words = &t;
  // With a speaker prefix, prefer the word tier of the same speaker.
  if (phones->name.size() > 9 && tier_is(phones->name, "phones")) {
    const std::string want = phones->name.substr(0, phones->name.size() - 6) + "words";
    for (const auto& t : g.tiers)
      if (t.interval_tier && t.name == want) words = &t;
  }
  if (tier_used) *tier_used = phones->name;

  std::vector<TimedPhone> timed;
  timed.reserve(phones->intervals.size());
  int run = 0;  // without a word tier: a word is a run between silences
  for (const auto& iv : phones->intervals) {
    auto m = map_phone(iv.text);
    if (!m)
      fail_at(name, iv.line, "unknown phone \"" + shown(iv.text) + "\" in tier \"" + shown(phones->name) +
                                 "\"; expected ARPAbet (e.g. \"EY1\"), IPA (e.g. \"eɪ\") or silence (\"\", \"sil\", "
                                 "\"sp\", \"spn\")");
    TimedPhone p;
    p.ascii = m->ascii;
    p.kind = m->kind;
    p.start_s = iv.xmin;
    p.line = iv.line;
    if (p.kind == PhoneKind::Silence) {
      ++run;
    } else if (iv.xmin < 0.0) {
      fail_at(name, iv.line, "phone \"" + shown(iv.text) + "\" starts at " + num_str(iv.xmin) +
                                 " s; expected a time >= 0");
    }
    if (words) {
      const double mid = 0.5 * (iv.xmin + iv.xmax);
      const auto& w = words->intervals;
      auto it = std::upper_bound(w.begin(), w.end(), mid,
                                 [](double t, const TextGridInterval& x) { return t < x.xmin; });
      p.word = -1;
      if (it != w.begin() && mid <= std::prev(it)->xmax) p.word = static_cast<int>(std::prev(it) - w.begin());
    } else {
      p.word = run;
    }
    timed.push_back(std::move(p));
  }
  auto out = group_syllables(timed, fps, name);
  if (out.empty())
    throw InputError(where(name, "tier \"" + shown(phones->name) + "\"",
                           "no phones (only silence); expected at least one syllable"));
  return out;
}

std::vector<SyllableLine> syllables_from_textgrid(const std::filesystem::path& path, double fps,
                                                  std::string* tier_used, const std::string& tier_name) {
  return syllables_from_textgrid_text(read_file(path), path.string(), fps, tier_used, tier_name);
}

}  // namespace im::phon
