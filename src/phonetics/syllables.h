// The syllable file (method.md "Inputs" 3; docs/formats.md): one syllable per
// line, "TEXT: FRAME" (the syllable TEXT starts at animation frame FRAME),
// frames strictly ascending; '#' starts a comment; blank lines are ignored.
// The reader checks the file's form and each syllable's phonemes
// (phonetics/phonemes.h: IPA or ASCII spelling; "_" is a pause).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "phonetics/phonemes.h"

namespace im {

// The frame numbers a timing may name (issue 15): 0 .. kMaxFrame, i.e. at
// most 1,000,000 frames (9 h 15 min at 30 fps). The planner keeps a few
// words a frame, so this bounds its memory (about 25 MB); a syllable file,
// a TextGrid or `plan --frames` past it is refused before anything is made.
constexpr int kMaxFrame = 999999;

struct SyllableLine {
  std::string text;  // UTF-8, as written (no surrounding spaces)
  int frame = 0;
  int line = 0;      // 1-based line in the file
};

// Parses the text of a syllable file. `name` is used in messages; every
// error is one line "NAME:LINE:COL: what was expected" (InputError):
// a missing ':', an empty syllable, a space inside it, an unknown phoneme
// (COL = the phoneme's column), a syllable of marks only, a missing,
// negative, non-numeric or too large frame, a frame not after the previous
// one, a frame >= `frames` when `frames` > 0 (past the animation's end),
// invalid UTF-8 (COL = the bad byte's column).
std::vector<phon::ParsedSyllable> parse_syllable_file(const std::string& text, const std::string& name,
                                                      int frames = 0);
// The same checks; the lines without their phonemes.
std::vector<SyllableLine> parse_syllables(const std::string& text, const std::string& name, int frames = 0);

// Reads and parses a file (InputError when missing or unreadable).
std::vector<phon::ParsedSyllable> load_syllable_file(const std::filesystem::path& path, int frames = 0);
std::vector<SyllableLine> load_syllables(const std::filesystem::path& path, int frames = 0);

// Tokenises syllables made elsewhere (TextGrid, flite): the same phoneme,
// order and range checks as the file reader, errors "NAME:LINE: ..." (LINE =
// SyllableLine::line; "NAME: syllable K: ..." when line is 0).
std::vector<phon::ParsedSyllable> parse_syllable_lines(const std::vector<SyllableLine>& lines,
                                                       const std::string& name, int frames = 0);

// Writes the paper's format, "te: 79" per line, temp-then-rename.
void write_syllables(const std::filesystem::path& path, const std::vector<SyllableLine>& s,
                     const std::string& header_comment = "");

}  // namespace im
