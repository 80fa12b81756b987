// The paper's syllable file ("te: 79" a line), with and without an
// animation length to check against.
#include <string>

#include "fuzz_util.h"
#include "phonetics/syllables.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  im::fuzz::run([&] { (void)im::parse_syllable_file(text, "in.txt"); });
  im::fuzz::run([&] { (void)im::parse_syllables(text, "in.txt", 120); });
  return 0;
}
