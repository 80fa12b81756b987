// SPIR-V compiled from shaders/ at build time and embedded in the binary
// (cmake/embed_spirv.cmake). Nothing is read from the working directory.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace im::shaders {
struct Spirv {
  const char* name;      // file name without ".spv", e.g. "patch_search.comp"
  const uint32_t* code;  // SPIR-V words
  size_t words;
};
// nullptr when no shader of that name was built.
const Spirv* find(std::string_view name);
}  // namespace im::shaders
