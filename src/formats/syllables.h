// The syllable file (method.md "Inputs" 3; docs/formats.md): one syllable per
// line, "TEXT: FRAME" (the syllable TEXT starts at animation frame FRAME),
// frames strictly ascending; '#' starts a comment; blank lines are ignored.
// This reader checks the file's form; what the syllable TEXT means (its
// phonemes) is the phonetics planner's business (issue 4).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace im {

struct SyllableLine {
  std::string text;  // UTF-8, as written (no surrounding spaces)
  int frame = 0;
  int line = 0;      // 1-based line in the file
};

// Parses the text of a syllable file. `name` is used in messages; every
// error is one line "NAME:LINE:COL: what was expected" (InputError).
// `frames` > 0: a frame >= frames (past the animation's end) is an error.
std::vector<SyllableLine> parse_syllables(const std::string& text, const std::string& name, int frames = 0);

// Reads and parses a file (InputError when missing or unreadable).
std::vector<SyllableLine> load_syllables(const std::filesystem::path& path, int frames = 0);

// Writes the paper's format, "te: 79" per line, temp-then-rename.
void write_syllables(const std::filesystem::path& path, const std::vector<SyllableLine>& s,
                     const std::string& header_comment = "");

}  // namespace im
