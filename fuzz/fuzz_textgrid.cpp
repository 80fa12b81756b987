// Praat TextGrids (long and short text forms, UTF-8 / UTF-16, the binary
// form): the grid, then the syllables of its phone tier at 30 and 24 fps,
// then the syllable checks the planner applies to them.
#include <string>

#include "fuzz_util.h"
#include "phonetics/syllables.h"
#include "phonetics/textgrid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  im::fuzz::run([&] { (void)im::phon::parse_textgrid(bytes, "in.TextGrid"); });
  for (double fps : {30.0, 24.0})
    im::fuzz::run([&] {
      const auto lines = im::phon::syllables_from_textgrid_text(bytes, "in.TextGrid", fps);
      (void)im::parse_syllable_lines(lines, "in.TextGrid");
    });
  return 0;
}
