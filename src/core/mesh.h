// A triangle mesh as the raster pass and the model builders exchange it.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace im {

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec2> uvs;     // empty (all zero) or one per position
  std::vector<uint32_t> indices;  // triangle list; empty = positions in order
};

}  // namespace im
