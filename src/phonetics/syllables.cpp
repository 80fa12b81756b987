#include "phonetics/syllables.h"

#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/utf8.h"
#include "core/image.h"

namespace im {
namespace fs = std::filesystem;

namespace {


std::string at(const std::string& name, int line, int col, const std::string& msg) {
  return name + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + msg;
}

}  // namespace

std::vector<phon::ParsedSyllable> parse_syllable_file(const std::string& text, const std::string& name, int frames) {
  std::vector<phon::ParsedSyllable> out;
  size_t pos = 0;
  int line_no = 0;
  // A UTF-8 byte-order mark at the very start is tolerated.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) pos = 3;
  while (pos < text.size()) {
    ++line_no;
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // Validate UTF-8 first so later column numbers count characters.
    for (size_t i = 0, col = 1; i < line.size(); ++col) {
      const size_t n = utf8_len(line, i);
      if (n == 0) throw InputError(at(name, line_no, int(col), "invalid UTF-8 (the file must be UTF-8 text)"));
      i += n;
    }
    auto col_of = [&](size_t byte) {
      int col = 1;
      for (size_t i = 0; i < byte && i < line.size(); i += std::max<size_t>(1, utf8_len(line, i))) ++col;
      return col;
    };
    const size_t hash = line.find('#');
    const std::string body = line.substr(0, hash);
    size_t b = body.find_first_not_of(" \t");
    if (b == std::string::npos) continue;  // blank or comment only
    const size_t colon = body.find(':', b);
    if (colon == std::string::npos)
      throw InputError(at(name, line_no, col_of(body.find_last_not_of(" \t") + 1),
                          "expected \"SYLLABLE: FRAME\" (a ':' after the syllable), e.g. \"te: 79\""));
    size_t te = body.find_last_not_of(" \t", colon == 0 ? 0 : colon - 1);
    if (colon == b || te == std::string::npos || te < b)
      throw InputError(at(name, line_no, col_of(b), "empty syllable before ':' (expected e.g. \"te: 79\")"));
    const std::string syl = body.substr(b, te + 1 - b);
    if (syl.find_first_of(" \t") != std::string::npos)
      throw InputError(at(name, line_no, col_of(b + syl.find_first_of(" \t")),
                          "a syllable has no spaces (expected one syllable per line, e.g. \"te: 79\")"));
    phon::ParsedSyllable ps;
    if (syl == phon::kPauseText) {
      ps.pause = true;
    } else {
      phon::PhonemeParse pp = phon::parse_syllable_phonemes(syl);
      if (!pp.ok)
        throw InputError(at(name, line_no, col_of(b + pp.error_byte),
                            "unknown phoneme \"" + pp.error_text + "\" in syllable \"" + syl + "\" (" +
                                std::string(phon::expected_phonemes_hint()) + ")"));
      if (pp.phonemes.empty())
        throw InputError(at(name, line_no, col_of(b),
                            "empty syllable \"" + syl + "\": marks only, no phonemes (" +
                                std::string(phon::expected_phonemes_hint()) + ")"));
      ps.phonemes = std::move(pp.phonemes);
      ps.offsets = std::move(pp.offsets);
    }
    size_t f = body.find_first_not_of(" \t", colon + 1);
    if (f == std::string::npos)
      throw InputError(at(name, line_no, col_of(colon + 1), "missing frame number after ':'"));
    size_t fe = body.find_last_not_of(" \t");
    const std::string num = body.substr(f, fe + 1 - f);
    if (num[0] == '-')
      throw InputError(at(name, line_no, col_of(f), "negative frame " + num + " (frames count from 0)"));
    long long v = 0;
    for (size_t k = 0; k < num.size(); ++k) {
      if (num[k] < '0' || num[k] > '9')
        throw InputError(at(name, line_no, col_of(f + k),
                            "expected a frame number (digits 0-9), got \"" + num + "\""));
      v = v * 10 + (num[k] - '0');
      if (v > kMaxFrame)
        throw InputError(at(name, line_no, col_of(f), "frame number " + num + " is past the limit of " +
                                                          std::to_string(kMaxFrame) + " (docs/reliability.md)"));
    }
    if (frames > 0 && v >= frames)
      throw InputError(at(name, line_no, col_of(f), "frame " + std::to_string(v) + " is past the animation's end (" +
                                                        std::to_string(frames) + " frames: 0.." +
                                                        std::to_string(frames - 1) + ")"));
    if (!out.empty() && v <= out.back().frame)
      throw InputError(at(name, line_no, col_of(f),
                          "frame " + std::to_string(v) + " does not come after the previous syllable's frame " +
                              std::to_string(out.back().frame) + " (line " + std::to_string(out.back().line) +
                              "); frames must ascend"));
    ps.text = syl;
    ps.frame = int(v);
    ps.line = line_no;
    out.push_back(std::move(ps));
  }
  return out;
}

namespace {
std::vector<SyllableLine> strip(std::vector<phon::ParsedSyllable>&& v) {
  std::vector<SyllableLine> out;
  out.reserve(v.size());
  for (auto& s : v) out.push_back({std::move(s.text), s.frame, s.line});
  return out;
}
std::string read_syllable_text(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(where(path.string(), "", "no such file (expected a syllable file)"));
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(where(path.string(), "", "cannot open file for reading"));
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw InputError(where(path.string(), "", "cannot read file"));
  return ss.str();
}
}  // namespace

std::vector<SyllableLine> parse_syllables(const std::string& text, const std::string& name, int frames) {
  return strip(parse_syllable_file(text, name, frames));
}

std::vector<phon::ParsedSyllable> load_syllable_file(const fs::path& path, int frames) {
  return parse_syllable_file(read_syllable_text(path), path.string(), frames);
}

std::vector<phon::ParsedSyllable> parse_syllable_lines(const std::vector<SyllableLine>& lines,
                                                       const std::string& name, int frames) {
  std::vector<phon::ParsedSyllable> out;
  out.reserve(lines.size());
  for (size_t k = 0; k < lines.size(); ++k) {
    const SyllableLine& l = lines[k];
    const std::string ctx =
        l.line > 0 ? name + ":" + std::to_string(l.line) : name + ": syllable " + std::to_string(k + 1);
    phon::ParsedSyllable s = phon::make_syllable(l.text, l.frame, l.line, ctx);
    if (l.frame < 0) throw InputError(ctx + ": negative frame " + std::to_string(l.frame) + " (frames count from 0)");
    if (l.frame > kMaxFrame)
      throw InputError(ctx + ": frame " + std::to_string(l.frame) + " is past the limit of " +
                       std::to_string(kMaxFrame) + " (docs/reliability.md)");
    if (frames > 0 && l.frame >= frames)
      throw InputError(ctx + ": frame " + std::to_string(l.frame) + " is past the animation's end (" +
                       std::to_string(frames) + " frames: 0.." + std::to_string(frames - 1) + ")");
    if (!out.empty() && l.frame <= out.back().frame)
      throw InputError(ctx + ": frame " + std::to_string(l.frame) + " does not come after the previous syllable's frame " +
                       std::to_string(out.back().frame) + "; frames must ascend");
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<SyllableLine> load_syllables(const fs::path& path, int frames) {
  return strip(load_syllable_file(path, frames));
}

void write_syllables(const fs::path& path, const std::vector<SyllableLine>& s, const std::string& header_comment) {
  std::string t;
  if (!header_comment.empty()) {
    std::istringstream in(header_comment);
    for (std::string l; std::getline(in, l);) t += "# " + l + "\n";
  }
  for (const auto& x : s) t += x.text + ": " + std::to_string(x.frame) + "\n";
  write_text_atomic(path, t);
}

}  // namespace im
