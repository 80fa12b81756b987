// Building a glTF 2.0 binary (.glb) from a JSON document and one binary
// buffer: buffer views (4-byte aligned), float and index accessors, and the
// GLB container (12-byte header, JSON chunk padded with spaces, BIN chunk).
// Shared by the synthetic head (synth/head_gltf) and the teeth model
// (model/teeth_model).
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <vector>

namespace im {

struct GlbBuilder {
  std::vector<uint8_t> bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

  // A buffer view over a copy of `bytes` bytes; target 0: none (animation data, images).
  int view(const void* data, size_t bytes, int target);
  // A float accessor of `comps` components a value (glTF type name `type`), with min/max when asked.
  int floats(const std::vector<float>& v, int comps, const char* type, int target, bool minmax);
  int vec3s(const std::vector<glm::vec3>& v, int target, bool minmax);
  // An unsigned-int index accessor (ELEMENT_ARRAY_BUFFER).
  int indices(const std::vector<uint32_t>& idx);
  // Puts accessors, bufferViews and the buffer into `doc` and returns the .glb bytes.
  std::vector<uint8_t> finish(nlohmann::json& doc);
};

}  // namespace im
