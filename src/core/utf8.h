// Strict UTF-8 decoding, shared by the text readers (syllable files,
// phoneme spellings): overlong forms, surrogates and code points past
// U+10FFFF are invalid.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace im {

// Length of the valid UTF-8 sequence starting at s[i] (and its code point in
// cp), or 0 when it is invalid.
inline size_t utf8_decode(std::string_view s, size_t i, uint32_t& cp) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) {
    cp = c;
    return 1;
  }
  size_t n;
  if ((c & 0xE0) == 0xC0) { n = 2; cp = c & 0x1F; }
  else if ((c & 0xF0) == 0xE0) { n = 3; cp = c & 0x0F; }
  else if ((c & 0xF8) == 0xF0) { n = 4; cp = c & 0x07; }
  else return 0;
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    const unsigned char d = static_cast<unsigned char>(s[i + k]);
    if ((d & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (d & 0x3F);
  }
  if ((n == 2 && cp < 0x80) || (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) || cp > 0x10FFFF ||
      (cp >= 0xD800 && cp <= 0xDFFF))
    return 0;
  return n;
}

inline size_t utf8_len(std::string_view s, size_t i) {
  uint32_t cp;
  return utf8_decode(s, i, cp);
}

}  // namespace im
