#include "formats/glb_builder.h"

#include <algorithm>
#include <string>

namespace im {

using nlohmann::json;

int GlbBuilder::view(const void* data, size_t bytes, int target) {
  while (bin.size() % 4) bin.push_back(0);
  json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
  if (target) v["target"] = target;
  const auto* p = static_cast<const uint8_t*>(data);
  bin.insert(bin.end(), p, p + bytes);
  views.push_back(v);
  return int(views.size()) - 1;
}

int GlbBuilder::floats(const std::vector<float>& v, int comps, const char* type, int target, bool minmax) {
  const int vw = view(v.data(), v.size() * 4, target);
  json acc = {{"bufferView", vw}, {"componentType", 5126}, {"count", v.size() / comps}, {"type", type}};
  if (minmax && !v.empty()) {
    std::vector<float> mn(v.begin(), v.begin() + comps), mx = mn;
    for (size_t i = 0; i < v.size(); ++i) {
      mn[i % comps] = std::min(mn[i % comps], v[i]);
      mx[i % comps] = std::max(mx[i % comps], v[i]);
    }
    json jmn = json::array(), jmx = json::array();
    for (int c = 0; c < comps; ++c) {
      jmn.push_back(double(mn[c]));
      jmx.push_back(double(mx[c]));
    }
    acc["min"] = jmn;
    acc["max"] = jmx;
  }
  accessors.push_back(acc);
  return int(accessors.size()) - 1;
}

int GlbBuilder::vec3s(const std::vector<glm::vec3>& v, int target, bool minmax) {
  std::vector<float> f;
  f.reserve(v.size() * 3);
  for (const auto& p : v) f.insert(f.end(), {p.x, p.y, p.z});
  return floats(f, 3, "VEC3", target, minmax);
}

int GlbBuilder::indices(const std::vector<uint32_t>& idx) {
  const int vw = view(idx.data(), idx.size() * 4, 34963);
  accessors.push_back({{"bufferView", vw}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
  return int(accessors.size()) - 1;
}

std::vector<uint8_t> GlbBuilder::finish(json& doc) {
  while (bin.size() % 4) bin.push_back(0);
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["buffers"] = json::array({{{"byteLength", bin.size()}}});
  std::string js = doc.dump();
  while (js.size() % 4) js.push_back(' ');
  std::vector<uint8_t> glb;
  glb.reserve(28 + js.size() + bin.size());
  auto put32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) glb.push_back(uint8_t(v >> (8 * k)));
  };
  put32(0x46546C67u);  // "glTF"
  put32(2);
  put32(uint32_t(12 + 8 + js.size() + 8 + bin.size()));
  put32(uint32_t(js.size()));
  put32(0x4E4F534Au);  // "JSON"
  glb.insert(glb.end(), js.begin(), js.end());
  put32(uint32_t(bin.size()));
  put32(0x004E4942u);  // "BIN\0"
  glb.insert(glb.end(), bin.begin(), bin.end());
  return glb;
}

}  // namespace im
