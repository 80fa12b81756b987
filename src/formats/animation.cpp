#include "formats/animation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tiny_gltf.h>

#include "core/error.h"
#include "core/manifest_util.h"
#include "core/problems.h"

namespace im {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr uintmax_t kMaxFileBytes = uintmax_t(1) << 30;  // tinygltf takes 32-bit lengths


// --- Image guard: header sizes first, then OpenCV decodes to RGBA8. ----------

struct ImageGuard {
  std::string file;
  std::string error;  // first refusal, already formatted "FIELD: message"
};

uint32_t be32(const unsigned char* p) { return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]; }

// Width and height from a PNG or JPEG header; false when neither.
bool header_size(const unsigned char* b, int n, int64_t& w, int64_t& h, std::string& kind) {
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 24 && std::memcmp(b, png, 8) == 0 && std::memcmp(b + 12, "IHDR", 4) == 0) {
    w = be32(b + 16);
    h = be32(b + 20);
    kind = "PNG";
    return true;
  }
  if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    kind = "JPEG";
    int i = 2;
    while (i + 9 < n) {
      if (b[i] != 0xFF) return false;
      const unsigned char m = b[i + 1];
      if (m == 0xFF) { ++i; continue; }
      if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) { i += 2; continue; }
      const int len = (b[i + 2] << 8) | b[i + 3];
      if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
        h = (b[i + 5] << 8) | b[i + 6];
        w = (b[i + 7] << 8) | b[i + 8];
        return true;
      }
      if (len < 2) return false;
      i += 2 + len;
    }
    return false;
  }
  return false;
}

bool load_image_guarded(tinygltf::Image* image, const int idx, std::string* err, std::string*, int, int,
                        const unsigned char* bytes, int size, void* user) {
  auto* g = static_cast<ImageGuard*>(user);
  const std::string field = "images[" + std::to_string(idx) + "]";
  auto refuse = [&](const std::string& msg) {
    if (g->error.empty()) g->error = where(g->file, field, msg);
    if (err) *err += msg + "\n";
    return false;
  };
  int64_t w = 0, h = 0;
  std::string kind;
  if (!bytes || size <= 0 || !header_size(bytes, size, w, h, kind))
    return refuse("expected a PNG or JPEG image");
  // A face texture of 8192 a side (256 MB of RGBA) is the largest taken.
  constexpr int64_t kMaxTextureSide = 8192;
  if (w <= 0 || h <= 0 || w > kMaxTextureSide || h > kMaxTextureSide)
    return refuse(kind + " declares " + std::to_string(w) + "x" + std::to_string(h) + " pixels; at most " +
                  std::to_string(kMaxTextureSide) + " a side is accepted for a texture");
  Rgba8Image rgba;
  try {
    rgba = decode_image(bytes, size_t(size), kind);
  } catch (const InputError&) {
    return refuse("cannot decode the " + kind + " image (corrupt)");
  }
  if (rgba.width != w || rgba.height != h) return refuse("decoded size differs from the " + kind + " header");
  image->width = rgba.width;
  image->height = rgba.height;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image = std::move(rgba.px);
  return true;
}

// --- Accessors -----------------------------------------------------------------

struct Reader {
  const tinygltf::Model& m;
  std::string file;

  [[noreturn]] void fail(const std::string& field, const std::string& msg) const {
    throw InputError(where(file, field, msg));
  }

  static double component(const unsigned char* p, int type, bool normalized) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const int8_t v = int8_t(p[0]);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v; std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v; std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return v; }
      default: return 0;
    }
  }

  // Bytes of bufferView `bv` from `offset`, `count` elements of `elem` bytes at `stride`.
  const unsigned char* span(int bv, size_t offset, size_t count, size_t elem, size_t stride,
                            const std::string& field) const {
    if (bv < 0 || size_t(bv) >= m.bufferViews.size()) fail(field, "bufferView index out of range");
    const tinygltf::BufferView& v = m.bufferViews[bv];
    if (v.buffer < 0 || size_t(v.buffer) >= m.buffers.size()) fail(field, "buffer index out of range");
    const tinygltf::Buffer& b = m.buffers[v.buffer];
    if (v.byteOffset > b.data.size() || v.byteLength > b.data.size() - v.byteOffset)
      fail(field, "bufferView exceeds its buffer");
    const size_t need = count == 0 ? 0 : offset + stride * (count - 1) + elem;
    if (need > v.byteLength || offset > v.byteLength) fail(field, "accessor exceeds its bufferView");
    return b.data.data() + v.byteOffset + offset;
  }

  // Accessor `ai` as doubles, `comps` a value; normalised integers scaled.
  std::vector<double> values(int ai, const std::string& field, int& comps) const {
    if (ai < 0 || size_t(ai) >= m.accessors.size()) fail(field, "accessor index out of range");
    const tinygltf::Accessor& a = m.accessors[ai];
    const std::string af = "accessors[" + std::to_string(ai) + "]";
    comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    const int csize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    if (comps <= 0 || csize <= 0) fail(af, "unknown accessor type or componentType");
    // A bound on what an accessor may make us allocate (256 MB of doubles);
    // data in a bufferView is bounded by the file anyway, checked below first.
    if (a.count * size_t(comps) > (size_t(1) << 25)) fail(af, "count too large");
    const size_t elem = size_t(comps) * csize;
    const unsigned char* p = nullptr;
    size_t stride = elem;
    if (a.bufferView >= 0) {
      if (size_t(a.bufferView) >= m.bufferViews.size()) fail(af, "bufferView index out of range");
      const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
      stride = v.byteStride ? v.byteStride : elem;
      if (stride < elem) fail(af, "byteStride smaller than the element");
      p = span(a.bufferView, a.byteOffset, a.count, elem, stride, af);
    }
    std::vector<double> out(a.count * comps, 0.0);
    if (p) {
      for (size_t i = 0; i < a.count; ++i)
        for (int c = 0; c < comps; ++c)
          out[i * comps + c] = component(p + i * stride + size_t(c) * csize, a.componentType, a.normalized);
    }
    if (a.sparse.isSparse) {
      const size_t n = size_t(std::max(0, a.sparse.count));
      const int isz = tinygltf::GetComponentSizeInBytes(uint32_t(a.sparse.indices.componentType));
      if (isz <= 0) fail(af + ".sparse.indices", "unknown componentType");
      const unsigned char* ip = span(a.sparse.indices.bufferView, size_t(std::max(0, a.sparse.indices.byteOffset)),
                                     n, isz, isz, af + ".sparse.indices");
      const unsigned char* vp = span(a.sparse.values.bufferView, size_t(std::max(0, a.sparse.values.byteOffset)),
                                     n, elem, elem, af + ".sparse.values");
      for (size_t k = 0; k < n; ++k) {
        const double di = component(ip + k * isz, a.sparse.indices.componentType, false);
        if (di < 0 || di >= double(a.count)) fail(af + ".sparse.indices", "index out of range");
        for (int c = 0; c < comps; ++c)
          out[size_t(di) * comps + c] = component(vp + k * elem + size_t(c) * csize, a.componentType, a.normalized);
      }
    }
    for (size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i])) fail(af, "non-finite value at element " + std::to_string(i / comps));
    return out;
  }

  std::vector<double> values(int ai, const std::string& field, int want_comps, const char* what) const {
    int comps = 0;
    std::vector<double> v = values(ai, field, comps);
    if (comps != want_comps) fail(field, std::string("expected ") + what);
    return v;
  }

  std::vector<glm::vec3> vec3s(int ai, const std::string& field) const {
    const std::vector<double> v = values(ai, field, 3, "a VEC3 accessor");
    std::vector<glm::vec3> out(v.size() / 3);
    for (size_t i = 0; i < out.size(); ++i) out[i] = glm::vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    return out;
  }
};

// --- Landmarks -----------------------------------------------------------------

LandmarkIndices parse_landmarks(const json& o, const std::string& file, const std::string& prefix, size_t meshes,
                                const std::function<size_t(int)>& vertices_of) {
  struct Fail {
    const std::string& file;
    const std::string& prefix;
    [[noreturn]] void operator()(const std::string& key, const std::string& msg) const {
      std::string f = prefix + key;
      if (!f.empty() && f.back() == '.') f.pop_back();
      throw InputError(where(file, f, msg));
    }
  } fail{file, prefix};
  if (!o.is_object()) fail("", "expected a JSON object");
  static const std::set<std::string> known = {"format", "version", "mesh", "ans", "chin", "eye_left", "eye_right", "inner_lip"};
  for (auto it = o.begin(); it != o.end(); ++it)
    if (!known.count(it.key()))
      fail(it.key(), "unknown key (expected format, version, mesh, ans, chin, eye_left, eye_right, inner_lip)");
  for (const std::string& k : known)
    if (!o.contains(k)) fail(k, "missing key");
  {
    Problems first;  // kThrowFirst: the first problem throws "FILE: FIELD: ..."
    check_format_version(o, file, "innermouth-landmarks", {1}, first, prefix);
  }
  LandmarkIndices lm;
  if (!o["mesh"].is_number_integer() || o["mesh"].get<int64_t>() < 0 || o["mesh"].get<int64_t>() >= int64_t(meshes))
    fail("mesh", "expected a mesh index in [0, " + std::to_string(meshes) + ")");
  lm.mesh = int(o["mesh"].get<int64_t>());
  const size_t nv = vertices_of(lm.mesh);
  auto index = [&](const json& v, const std::string& key) -> uint32_t {
    if (!v.is_number_integer()) fail(key, "expected an integer vertex index");
    const int64_t i = v.get<int64_t>();
    if (i < 0 || i >= int64_t(nv))
      fail(key, "vertex index " + std::to_string(i) + " out of range [0, " + std::to_string(nv) + ")");
    return uint32_t(i);
  };
  lm.ans = index(o["ans"], "ans");
  lm.chin = index(o["chin"], "chin");
  lm.eye_left = index(o["eye_left"], "eye_left");
  lm.eye_right = index(o["eye_right"], "eye_right");
  const json& il = o["inner_lip"];
  if (!il.is_array()) fail("inner_lip", "expected an array of vertex indices");
  if (il.size() < 8) fail("inner_lip", "expected at least 8 vertices, got " + std::to_string(il.size()));
  std::set<uint32_t> seen;
  for (size_t k = 0; k < il.size(); ++k) {
    const uint32_t i = index(il[k], "inner_lip[" + std::to_string(k) + "]");
    if (!seen.insert(i).second)
      fail("inner_lip[" + std::to_string(k) + "]", "vertex " + std::to_string(i) + " repeated (the loop must not repeat vertices)");
    lm.inner_lip.push_back(i);
  }
  return lm;
}

// The JSON part of a .glb or .gltf, parsed independently of tinygltf so the
// extras keep their exact JSON types (tinygltf narrows integers to int).
json json_part(const std::vector<unsigned char>& bytes, const std::string& file, bool& is_glb) {
  is_glb = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  std::string text;
  if (is_glb) {
    auto u32 = [&](size_t o) {
      uint32_t v;
      std::memcpy(&v, bytes.data() + o, 4);
      return v;
    };
    if (bytes.size() < 20) throw InputError(where(file, "", "truncated GLB header"));
    if (u32(4) != 2) throw InputError(where(file, "version", "expected GLB version 2"));
    if (u32(8) > bytes.size()) throw InputError(where(file, "length", "GLB is truncated (header says " + std::to_string(u32(8)) + " bytes)"));
    const uint32_t len = u32(12);
    if (u32(16) != 0x4E4F534Au || size_t(len) + 20 > bytes.size())
      throw InputError(where(file, "", "corrupt GLB: first chunk is not a complete JSON chunk"));
    text.assign(reinterpret_cast<const char*>(bytes.data()) + 20, len);
  } else {
    size_t i = 0;
    while (i < bytes.size() && std::isspace(bytes[i])) ++i;
    if (i == bytes.size() || bytes[i] != '{')
      throw InputError(where(file, "", "not a glTF file (expected a GLB or a glTF JSON document)"));
    text.assign(bytes.begin(), bytes.end());
  }
  // Before any parser sees it (this one, then tinygltf's, whose extras recurse).
  if (const std::string deep = json_nesting_problem(text); !deep.empty()) throw InputError(where(file, "", deep));
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw InputError(where(file, "", "corrupt glTF: the JSON does not parse"));
  if (!j.contains("asset") || !j["asset"].is_object() || !j["asset"].contains("version") ||
      !j["asset"]["version"].is_string() || j["asset"]["version"].get<std::string>().rfind("2.", 0) != 0)
    throw InputError(where(file, "asset.version", "expected glTF version \"2.0\""));
  return j;
}

// Every bufferView within its buffer's declared byteLength, so nothing
// (tinygltf's image loading included) reads past a buffer.
void check_views(const json& j, const std::string& file) {
  if (!j.contains("bufferViews")) return;
  const json& bvs = j["bufferViews"];
  const json bufs = j.contains("buffers") ? j["buffers"] : json::array();
  if (!bvs.is_array() || !bufs.is_array()) throw InputError(where(file, "bufferViews", "expected arrays of objects"));
  for (size_t i = 0; i < bvs.size(); ++i) {
    const std::string f = "bufferViews[" + std::to_string(i) + "]";
    const json& v = bvs[i];
    if (!v.is_object() || !v.contains("buffer") || !v["buffer"].is_number_unsigned() || !v.contains("byteLength") ||
        !v["byteLength"].is_number_unsigned())
      throw InputError(where(file, f, "expected buffer and byteLength (non-negative integers)"));
    const uint64_t b = v["buffer"].get<uint64_t>(), len = v["byteLength"].get<uint64_t>();
    const uint64_t off = v.contains("byteOffset") && v["byteOffset"].is_number_unsigned() ? v["byteOffset"].get<uint64_t>() : 0;
    if (b >= bufs.size() || !bufs[b].is_object() || !bufs[b].contains("byteLength") || !bufs[b]["byteLength"].is_number_unsigned())
      throw InputError(where(file, f + ".buffer", "buffer index out of range or buffer without byteLength"));
    const uint64_t blen = bufs[b]["byteLength"].get<uint64_t>();
    if (off > blen || len > blen - off) throw InputError(where(file, f, "byteOffset + byteLength exceeds the buffer"));
  }
}

// Morph weights are blend factors, usually in [0, 1]; a larger one (1e30)
// only throws the mesh away. And the animation's length: at most the
// syllable files' frame limit at 30 fps.
constexpr double kMaxMorphWeight = 1000;
const char* const beyond_weight = "; at most 1000 in magnitude";
constexpr double kMaxAnimationSeconds = 999999.0 / 30;

// Every accessor's fields of the right kind and range, from the JSON, so a
// broken one is named as itself (not later as the landmarks it moves):
// bufferView (when given) an index of one, byteOffset non-negative, count at
// least 1 and at most 2^25, a known componentType and type, a sparse count
// from 1 to count. tinygltf would wrap a negative byteOffset round.
void check_accessors(const json& j, const std::string& file) {
  if (!j.contains("accessors")) return;
  const json& as = j["accessors"];
  if (!as.is_array()) throw InputError(where(file, "accessors", "expected an array of objects"));
  const size_t views = j.contains("bufferViews") && j["bufferViews"].is_array() ? j["bufferViews"].size() : 0;
  auto index = [&](const json& o, const char* key, const std::string& f, size_t n, bool required) {
    if (!o.contains(key)) {
      if (required) throw InputError(where(file, f + "." + key, "missing"));
      return;
    }
    const json& v = o[key];
    if (!v.is_number_unsigned() || v.get<uint64_t>() >= n)
      throw InputError(where(file, f + "." + key, "expected a bufferView index below " + std::to_string(n) +
                                                      ", got " + describe(v)));
  };
  auto unsigned_at_most = [&](const json& o, const char* key, const std::string& f, uint64_t lo, uint64_t hi) {
    const json& v = o[key];
    if (!v.is_number_unsigned() || v.get<uint64_t>() < lo || v.get<uint64_t>() > hi)
      throw InputError(where(file, f + "." + key, "expected an integer from " + std::to_string(lo) + " to " +
                                                      std::to_string(hi) + ", got " + describe(v)));
  };
  static const std::set<int> kComponents = {5120, 5121, 5122, 5123, 5125, 5126};
  static const std::set<std::string> kTypes = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
  for (size_t i = 0; i < as.size(); ++i) {
    const std::string f = "accessors[" + std::to_string(i) + "]";
    const json& a = as[i];
    if (!a.is_object()) throw InputError(where(file, f, "expected an object"));
    index(a, "bufferView", f, views, false);
    if (a.contains("byteOffset")) unsigned_at_most(a, "byteOffset", f, 0, uint64_t(1) << 32);
    if (!a.contains("count")) throw InputError(where(file, f + ".count", "missing"));
    unsigned_at_most(a, "count", f, 1, uint64_t(1) << 25);
    if (!a.contains("componentType") || !a["componentType"].is_number_integer() ||
        !kComponents.count(a["componentType"].get<int>()))
      throw InputError(where(file, f + ".componentType", "expected 5120-5123, 5125 or 5126"));
    if (!a.contains("type") || !a["type"].is_string() || !kTypes.count(a["type"].get<std::string>()))
      throw InputError(where(file, f + ".type", "expected SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3 or MAT4"));
    if (a.contains("sparse")) {
      const json& sp = a["sparse"];
      const std::string sf = f + ".sparse";
      if (!sp.is_object() || !sp.contains("count") || !sp.contains("indices") || !sp.contains("values") ||
          !sp["indices"].is_object() || !sp["values"].is_object())
        throw InputError(where(file, sf, "expected count, indices and values"));
      unsigned_at_most(sp, "count", sf, 1, a["count"].get<uint64_t>());
      index(sp["indices"], "bufferView", sf + ".indices", views, true);
      index(sp["values"], "bufferView", sf + ".values", views, true);
      if (sp["indices"].contains("byteOffset")) unsigned_at_most(sp["indices"], "byteOffset", sf + ".indices", 0, uint64_t(1) << 32);
      if (sp["values"].contains("byteOffset")) unsigned_at_most(sp["values"], "byteOffset", sf + ".values", 0, uint64_t(1) << 32);
    } else if (!a.contains("bufferView")) {
      throw InputError(where(file, f + ".bufferView", "missing, and no sparse values: every element would be zero"));
    }
  }
}

glm::quat to_quat(const glm::vec4& v) { return glm::quat(v.w, v.x, v.y, v.z); }

}  // namespace

// --- Evaluation ---------------------------------------------------------------

std::vector<Animation::Node> Animation::local_pose(int frame) const {
  std::vector<Node> pose = nodes_;
  frame = std::clamp(frame, 0, std::max(0, frames_ - 1));
  const float t = float(frame) / kAnimationFps;
  for (const Channel& ch : channels_) {
    const size_t n = ch.in.size();
    if (n == 0) continue;
    const int C = ch.comps;
    const int stride = ch.interp == 2 ? 3 * C : C;
    const int voff = ch.interp == 2 ? C : 0;  // CUBICSPLINE: in-tangent, value, out-tangent
    std::vector<float> v(C);
    auto value_at = [&](size_t k, int c) { return ch.out[k * stride + voff + c]; };
    if (t <= ch.in.front() || n == 1) {
      for (int c = 0; c < C; ++c) v[c] = value_at(0, c);
    } else if (t >= ch.in.back()) {
      for (int c = 0; c < C; ++c) v[c] = value_at(n - 1, c);
    } else {
      const size_t k = size_t(std::upper_bound(ch.in.begin(), ch.in.end(), t) - ch.in.begin()) - 1;
      const float t0 = ch.in[k], t1 = ch.in[k + 1], dt = t1 - t0;
      const float s = dt > 0 ? (t - t0) / dt : 0.0f;
      if (ch.interp == 1) {
        for (int c = 0; c < C; ++c) v[c] = value_at(k, c);
      } else if (ch.interp == 2) {
        const float s2 = s * s, s3 = s2 * s;
        for (int c = 0; c < C; ++c) {
          const float p0 = value_at(k, c), p1 = value_at(k + 1, c);
          const float m0 = ch.out[k * stride + 2 * C + c] * dt, m1 = ch.out[(k + 1) * stride + c] * dt;
          v[c] = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
        }
      } else if (ch.path == 1) {
        const glm::quat a = to_quat({value_at(k, 0), value_at(k, 1), value_at(k, 2), value_at(k, 3)});
        const glm::quat b = to_quat({value_at(k + 1, 0), value_at(k + 1, 1), value_at(k + 1, 2), value_at(k + 1, 3)});
        const glm::quat q = glm::slerp(a, b, s);  // glm takes the short way
        v = {q.x, q.y, q.z, q.w};
      } else {
        for (int c = 0; c < C; ++c) v[c] = value_at(k, c) + (value_at(k + 1, c) - value_at(k, c)) * s;
      }
    }
    Node& nd = pose[ch.node];
    switch (ch.path) {
      case 0: nd.t = glm::vec3(v[0], v[1], v[2]); break;
      case 1: {
        glm::vec4 q(v[0], v[1], v[2], v[3]);
        const float len = glm::length(q);
        nd.r = len > 0 ? q / len : glm::vec4(0, 0, 0, 1);
        break;
      }
      case 2: nd.s = glm::vec3(v[0], v[1], v[2]); break;
      default: nd.weights = v; break;
    }
  }
  return pose;
}

glm::mat4 Animation::world_of(const std::vector<Node>& pose, int node) const {
  glm::mat4 m(1.0f);
  for (int n = node; n >= 0; n = pose[n].parent) {
    const Node& nd = pose[n];
    glm::mat4 local;
    if (nd.has_matrix) local = nd.matrix;
    else
      local = glm::translate(glm::mat4(1.0f), nd.t) * glm::mat4_cast(to_quat(nd.r)) * glm::scale(glm::mat4(1.0f), nd.s);
    m = local * m;
  }
  return m;
}

glm::mat4 Animation::node_world(int node, int frame) const {
  if (node < 0 || size_t(node) >= nodes_.size()) return glm::mat4(1.0f);
  return world_of(local_pose(frame), node);
}

std::vector<float> Animation::morph_weights(int frame) const {
  std::vector<float> w = local_pose(frame)[mesh_node_].weights;
  w.resize(targets_.size(), 0.0f);
  return w;
}

std::vector<glm::mat4> Animation::joint_matrices(int frame) const {
  const std::vector<Node> pose = local_pose(frame);
  std::vector<glm::mat4> out;
  if (skinned_) {
    for (size_t k = 0; k < skin_joints_.size(); ++k) out.push_back(world_of(pose, skin_joints_[k]) * ibm_[k]);
  } else {
    out.push_back(world_of(pose, mesh_node_));
  }
  return out;
}

glm::vec3 Animation::vertex(uint32_t i, const std::vector<float>& w, const std::vector<glm::mat4>& m) const {
  glm::vec3 p = base_[i];
  for (size_t k = 0; k < targets_.size(); ++k)
    if (w[k] != 0.0f) p += w[k] * targets_[k][i];
  const glm::vec4 h(p, 1.0f);
  if (!skinned_) return glm::vec3(m[0] * h);
  glm::vec4 acc(0.0f);
  for (int c = 0; c < 4; ++c)
    if (weights_[i][c] != 0.0f) acc += weights_[i][c] * (m[joints_[i][c]] * h);
  return glm::vec3(acc);
}

std::vector<glm::vec3> Animation::positions(int frame) const {
  const std::vector<float> w = morph_weights(frame);
  const std::vector<glm::mat4> m = joint_matrices(frame);
  std::vector<glm::vec3> out(base_.size());
  for (size_t i = 0; i < base_.size(); ++i) out[i] = vertex(uint32_t(i), w, m);
  return out;
}

Landmarks Animation::landmarks(int frame) const {
  const std::vector<float> w = morph_weights(frame);
  const std::vector<glm::mat4> m = joint_matrices(frame);
  Landmarks l;
  l.ans = vertex(lm_.ans, w, m);
  l.chin = vertex(lm_.chin, w, m);
  l.eye_left = vertex(lm_.eye_left, w, m);
  l.eye_right = vertex(lm_.eye_right, w, m);
  for (uint32_t i : lm_.inner_lip) l.inner_lip.push_back(vertex(i, w, m));
  return l;
}

float Animation::mouth_open_area(int frame) const {
  const Landmarks l = landmarks(frame);
  const glm::dvec3 X = glm::normalize(glm::dvec3(l.eye_left - l.eye_right));
  glm::dvec3 Y = glm::dvec3((l.eye_left + l.eye_right) * 0.5f - l.chin);
  Y = glm::normalize(Y - glm::dot(Y, X) * X);
  double a = 0;
  const size_t n = l.inner_lip.size();
  for (size_t k = 0; k < n; ++k) {
    const glm::dvec3 p(l.inner_lip[k]), q(l.inner_lip[(k + 1) % n]);
    a += glm::dot(p, X) * glm::dot(q, Y) - glm::dot(q, X) * glm::dot(p, Y);
  }
  return float(std::abs(a) * 0.5);
}

float Animation::head_yaw_deg(int frame) const {
  const Landmarks l = landmarks(frame);
  const glm::vec3 e = l.eye_left - l.eye_right;
  return float(std::atan2(-double(e.z), double(e.x)) * 180.0 / std::numbers::pi);
}

// --- Loading ------------------------------------------------------------------

namespace {

// The file's bytes; checks that it exists, is at most 1 GiB and reads whole.
std::vector<unsigned char> read_bytes(const fs::path& path, const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(where(file, "", "no such file"));
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(where(file, "", "cannot read the file"));
  if (size > kMaxFileBytes) throw InputError(where(file, "", "file larger than 1 GiB"));
  std::vector<unsigned char> bytes(size);
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
    throw InputError(where(file, "", "cannot read the file"));
  return bytes;
}

// tinygltf's model of the bytes, images through the guard; checks the guard's
// first refusal, then tinygltf's own verdict.
// tinygltf's file access for buffer and image uris (issue 15): only files
// inside the asset's own folder (after "..", links and percent-decoding);
// no shell-style expansion of the path (tinygltf's default runs wordexp).
struct FsGuard {
  std::string file;
  fs::path root;      // the asset's folder, canonical
  std::string error;  // first refusal
};
void refuse_outside(FsGuard& g, const std::string& abs) {
  if (g.error.empty())
    g.error = where(g.file, "", "a uri names " + one_line(abs) + ", outside the asset's folder " + g.root.string() +
                                    " (docs/reliability.md)");
}
bool fs_exists(const std::string& abs, void* user) {
  FsGuard& g = *static_cast<FsGuard*>(user);
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::path(abs), ec);
  if (ec) return false;
  if (!path_inside(g.root, c)) {
    refuse_outside(g, abs);
    return false;
  }
  if (fs::is_directory(c, ec)) {
    if (g.error.empty()) g.error = where(g.file, "uri", "a uri names " + one_line(abs) + ", a directory");
    return false;
  }
  return fs::is_regular_file(c, ec);
}
std::string fs_expand(const std::string& path, void*) { return path; }
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& abs, void* user) {
  FsGuard& g = *static_cast<FsGuard*>(user);
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::path(abs), ec);
  if (ec || !path_inside(g.root, c)) {
    refuse_outside(g, abs);
    if (err) *err = "outside the asset's folder";
    return false;
  }
  if (!fs::is_regular_file(c, ec)) {
    if (g.error.empty())
      g.error = where(g.file, "uri", "a uri names " + one_line(abs) +
                                         (fs::is_directory(c, ec) ? ", a directory" : ", no such file"));
    if (err) *err = "no such file: " + abs;
    return false;
  }
  std::ifstream in(c, std::ios::binary);
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return bool(in) || in.eof();
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is not allowed";
  return false;
}

void parse_model(const std::vector<unsigned char>& bytes, bool is_glb, const fs::path& path, const std::string& file,
                 tinygltf::Model& model) {
  tinygltf::TinyGLTF loader;
  ImageGuard guard{file, ""};
  loader.SetImageLoader(&load_image_guarded, &guard);
  FsGuard fsg{file, {}, ""};
  {
    std::error_code ec;
    fsg.root = fs::weakly_canonical(fs::absolute(path.parent_path().empty() ? fs::path(".") : path.parent_path()), ec);
  }
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&fs_exists, &fs_expand, &fs_read, &fs_write, &fsg});
  std::string err, warn;
  const std::string base_dir = path.parent_path().empty() ? "." : path.parent_path().string();
  const bool ok = is_glb ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), base_dir)
                         : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                                      unsigned(bytes.size()), base_dir);
  if (!fsg.error.empty()) throw InputError(fsg.error);
  if (!guard.error.empty()) throw InputError(guard.error);
  // tinygltf turns exceptions into its error text: running out of memory is not the file's fault.
  if (!ok && err.find("bad_alloc") != std::string::npos) throw std::bad_alloc();
  if (!ok) throw InputError(where(file, "", "corrupt glTF: " + one_line(err.empty() ? "tinygltf failed" : err)));
}

// The base colour of the mesh's first primitive's material.
struct BaseColor {
  glm::vec4 factor{1};
  int texcoord = 0;
  Rgba8Image texture;
};

// The mesh's vertex data, all primitives in order.
struct MeshData {
  std::vector<glm::vec3> base;
  std::vector<std::vector<glm::vec3>> targets;
  std::vector<glm::vec2> uvs;
  std::vector<uint32_t> tris;
  std::vector<glm::uvec4> joints;
  std::vector<glm::vec4> weights;
};

// The glTF camera of the first node with a perspective camera (node -1: none).
struct CameraData {
  int node = -1;
  float yfov = 0, znear = 0, aspect = 0, zfar = 0;
};

// The skin's joint nodes and inverse bind matrices.
struct SkinData {
  std::vector<int> joints;
  std::vector<glm::mat4> ibm;
};

// The loading steps after parsing, each reading the model (and the raw JSON
// `doc` where tinygltf loses types) and failing with the glTF field at fault.
struct Loader {
  const tinygltf::Model& model;
  const json& doc;
  const std::string& file;
  Reader rd{model, file};

  // Vertex count of mesh `mi` (all primitives); checks each has a POSITION accessor in range.
  size_t vertices_of(int mi) const {
    size_t n = 0;
    const tinygltf::Mesh& mesh = model.meshes[mi];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      auto it = mesh.primitives[p].attributes.find("POSITION");
      const std::string f = "meshes[" + std::to_string(mi) + "].primitives[" + std::to_string(p) + "].attributes.POSITION";
      if (it == mesh.primitives[p].attributes.end()) rd.fail(f, "missing (expected vertex positions)");
      if (it->second < 0 || size_t(it->second) >= model.accessors.size()) rd.fail(f, "accessor index out of range");
      n += model.accessors[it->second].count;
    }
    if (mesh.primitives.empty()) rd.fail("meshes[" + std::to_string(mi) + "].primitives", "expected at least one primitive");
    return n;
  }

  // Landmarks from the sidecar JSON; checks it exists and parses, then parse_landmarks' checks.
  LandmarkIndices sidecar_landmarks(const fs::path& landmarks_json) const {
    std::error_code ec;
    const std::string lf = landmarks_json.string();
    if (!fs::is_regular_file(landmarks_json, ec)) throw InputError(where(lf, "", "no such file"));
    std::ifstream in(landmarks_json);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (const std::string deep = json_nesting_problem(text); !deep.empty()) throw InputError(where(lf, "", deep));
    const json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) throw InputError(where(lf, "", "not valid JSON"));
    return parse_landmarks(j, lf, "", model.meshes.size(), [&](int mi) { return vertices_of(mi); });
  }

  // Landmarks from the extras of the first mesh, else node, that has them; fails when none has.
  LandmarkIndices extras_landmarks() const {
    for (const char* kind : {"meshes", "nodes"}) {
      if (!doc.contains(kind) || !doc[kind].is_array()) continue;
      for (size_t i = 0; i < doc[kind].size(); ++i) {
        const json& o = doc[kind][i];
        if (o.is_object() && o.contains("extras") && o["extras"].is_object() && o["extras"].contains("innermouth_landmarks")) {
          const std::string prefix = std::string(kind) + "[" + std::to_string(i) + "].extras.innermouth_landmarks.";
          return parse_landmarks(o["extras"]["innermouth_landmarks"], file, prefix, model.meshes.size(),
                                 [&](int mi) { return vertices_of(mi); });
        }
      }
    }
    throw InputError(where(file, "extras.innermouth_landmarks",
                           "no landmarks (expected a sidecar landmarks JSON or innermouth_landmarks in the extras of a mesh or node)"));
  }

  // Factor, UV set and texture of the first primitive's material; checks the
  // texture index and that its image decoded to RGBA8.
  BaseColor base_color(const tinygltf::Mesh& mesh) const {
    BaseColor bc;
    const int mat = mesh.primitives[0].material;
    if (mat < 0 || size_t(mat) >= model.materials.size()) return bc;
    const auto& pbr = model.materials[mat].pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      bc.factor = glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2], pbr.baseColorFactor[3]);
    bc.texcoord = std::max(0, pbr.baseColorTexture.texCoord);
    const int ti = pbr.baseColorTexture.index;
    if (ti < 0) return bc;
    if (size_t(ti) >= model.textures.size()) rd.fail("materials[" + std::to_string(mat) + "].pbrMetallicRoughness.baseColorTexture", "texture index out of range");
    const int si = model.textures[ti].source;
    if (si < 0 || size_t(si) >= model.images.size()) return bc;
    const tinygltf::Image& im = model.images[si];
    if (im.component == 4 && im.bits == 8 && im.width > 0 && im.height > 0 &&
        im.image.size() == size_t(im.width) * im.height * 4) {
      bc.texture = Rgba8Image(im.width, im.height);
      std::memcpy(bc.texture.px.data(), im.image.data(), im.image.size());
    } else {
      rd.fail("images[" + std::to_string(si) + "]", "image could not be loaded (expected an embedded or reachable PNG/JPEG)");
    }
    return bc;
  }

  // The first node (index order) that shows mesh `mi`; fails when none does.
  int mesh_node(int mi, const std::string& mf) const {
    for (size_t n = 0; n < model.nodes.size(); ++n)
      if (model.nodes[n].mesh == mi) return int(n);
    rd.fail(mf, "no node instantiates the landmarks' mesh");
  }

  // The mesh node's skin index (-1: unskinned); checks it is in range.
  int skin_of(int node) const {
    const int skin = model.nodes[node].skin;
    if (skin >= 0 && size_t(skin) >= model.skins.size()) rd.fail("nodes[" + std::to_string(node) + "].skin", "skin index out of range");
    return skin;
  }

  // Appends one primitive's positions, UVs, triangles, morph targets and skin
  // attributes; checks the mode is TRIANGLES, then each part's own checks.
  void add_primitive(const tinygltf::Primitive& pr, const std::string& pf, int texcoord, int skin, MeshData& md) const {
    if (pr.mode != TINYGLTF_MODE_TRIANGLES && pr.mode != -1) rd.fail(pf + ".mode", "expected 4 (TRIANGLES)");
    const uint32_t first = uint32_t(md.base.size());
    const std::vector<glm::vec3> pos = rd.vec3s(pr.attributes.at("POSITION"), pf + ".attributes.POSITION");
    if (pos.size() > 1 && std::all_of(pos.begin(), pos.end(), [&](const glm::vec3& p) { return p == pos[0]; }))
      rd.fail(pf + ".attributes.POSITION", "every vertex is at the same place (" + std::to_string(pos.size()) +
                                               " equal positions): not a mesh");
    md.base.insert(md.base.end(), pos.begin(), pos.end());
    const size_t n = pos.size();
    add_uvs(pr, pf, texcoord, n, md);
    add_triangles(pr, pf, first, n, md);
    add_targets(pr, pf, n, md);
    if (skin >= 0) add_skin_attributes(pr, pf, model.skins[skin].joints.size(), n, md);
  }

  // UVs of the base colour texture (zeros without them); checks a VEC2 per vertex.
  void add_uvs(const tinygltf::Primitive& pr, const std::string& pf, int texcoord, size_t n, MeshData& md) const {
    const auto uvit = pr.attributes.find("TEXCOORD_" + std::to_string(texcoord));
    if (uvit != pr.attributes.end()) {
      const std::vector<double> uv = rd.values(uvit->second, pf + ".attributes.TEXCOORD_" + std::to_string(texcoord), 2, "a VEC2 accessor");
      if (uv.size() != 2 * n) rd.fail(pf + ".attributes.TEXCOORD_" + std::to_string(texcoord), "count differs from POSITION");
      for (size_t i = 0; i < n; ++i) md.uvs.push_back(glm::vec2(uv[2 * i], uv[2 * i + 1]));
    } else {
      md.uvs.resize(md.base.size(), glm::vec2(0));
    }
  }

  // Triangles, indexed or not; checks whole triangles and indices within the primitive.
  void add_triangles(const tinygltf::Primitive& pr, const std::string& pf, uint32_t first, size_t n, MeshData& md) const {
    if (pr.indices >= 0) {
      if (size_t(pr.indices) < model.accessors.size()) {
        const int ct = model.accessors[pr.indices].componentType;
        if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
          rd.fail(pf + ".indices", "expected unsigned integer indices (componentType 5121, 5123 or 5125), got " +
                                       std::to_string(ct));
      }
      const std::vector<double> ix = rd.values(pr.indices, pf + ".indices", 1, "a SCALAR accessor");
      if (ix.size() % 3) rd.fail(pf + ".indices", "count not a multiple of 3");
      for (double d : ix) {
        if (d < 0 || d >= double(n)) rd.fail(pf + ".indices", "vertex index out of range");
        md.tris.push_back(first + uint32_t(d));
      }
    } else {
      if (n % 3) rd.fail(pf, "non-indexed vertex count not a multiple of 3");
      for (size_t i = 0; i < n; ++i) md.tris.push_back(first + uint32_t(i));
    }
  }

  // Morph targets (POSITION only; a target without it displaces nothing);
  // checks the target count matches the first primitive's and each count the POSITION's.
  void add_targets(const tinygltf::Primitive& pr, const std::string& pf, size_t n, MeshData& md) const {
    const size_t ntargets = md.targets.size();
    if (pr.targets.size() != ntargets) rd.fail(pf + ".targets", "every primitive must have the same number of targets");
    for (size_t t = 0; t < ntargets; ++t) {
      const auto it = pr.targets[t].find("POSITION");
      if (it == pr.targets[t].end()) {
        md.targets[t].resize(md.base.size(), glm::vec3(0));
        continue;
      }
      const std::vector<glm::vec3> d = rd.vec3s(it->second, pf + ".targets[" + std::to_string(t) + "].POSITION");
      if (d.size() != n) rd.fail(pf + ".targets[" + std::to_string(t) + "].POSITION", "count differs from POSITION");
      md.targets[t].insert(md.targets[t].end(), d.begin(), d.end());
    }
  }

  // JOINTS_0 / WEIGHTS_0; checks both exist with a VEC4 per vertex, joints
  // within the skin's `nj` and weights that are not negative and sum to one.
  void add_skin_attributes(const tinygltf::Primitive& pr, const std::string& pf, size_t nj, size_t n, MeshData& md) const {
    const auto ji = pr.attributes.find("JOINTS_0"), wi = pr.attributes.find("WEIGHTS_0");
    if (ji == pr.attributes.end() || wi == pr.attributes.end())
      rd.fail(pf + ".attributes", "skinned mesh without JOINTS_0 and WEIGHTS_0");
    const std::vector<double> j = rd.values(ji->second, pf + ".attributes.JOINTS_0", 4, "a VEC4 accessor");
    const std::vector<double> w = rd.values(wi->second, pf + ".attributes.WEIGHTS_0", 4, "a VEC4 accessor");
    if (j.size() != 4 * n || w.size() != 4 * n) rd.fail(pf + ".attributes", "JOINTS_0/WEIGHTS_0 count differs from POSITION");
    for (size_t i = 0; i < n; ++i) {
      glm::uvec4 jj;
      glm::vec4 ww;
      for (int c = 0; c < 4; ++c) {
        ww[c] = float(w[4 * i + c]);
        jj[c] = uint32_t(j[4 * i + c]);
        if (ww[c] != 0 && jj[c] >= nj) rd.fail(pf + ".attributes.JOINTS_0", "joint index out of range of the skin");
        if (ww[c] == 0) jj[c] = 0;
      }
      // glTF: weights are not negative and sum to one (the validator's
      // tolerance: 2e-3 for float weights). Otherwise skinning would grow or
      // shrink the mesh silently.
      const float sum = ww[0] + ww[1] + ww[2] + ww[3];
      if (ww[0] < 0 || ww[1] < 0 || ww[2] < 0 || ww[3] < 0 || std::fabs(sum - 1.0f) > 2e-3f)
        rd.fail(pf + ".attributes.WEIGHTS_0",
                "vertex " + std::to_string(i) + ": weights must be non-negative and sum to 1 (sum " +
                    std::to_string(sum) + ")");
      md.joints.push_back(jj);
      md.weights.push_back(ww);
    }
  }

  // All primitives of mesh `mi`; checks each, then that there are triangles.
  MeshData mesh_data(int mi, const std::string& mf, int texcoord, int skin) const {
    const tinygltf::Mesh& mesh = model.meshes[mi];
    MeshData md;
    md.targets.assign(mesh.primitives[0].targets.size(), {});
    for (size_t p = 0; p < mesh.primitives.size(); ++p)
      add_primitive(mesh.primitives[p], mf + ".primitives[" + std::to_string(p) + "]", texcoord, skin, md);
    if (md.tris.empty()) rd.fail(mf, "no triangles");
    return md;
  }

  // Target names from the mesh's extras, if the exporter wrote them (no checks: non-strings become "").
  std::vector<std::string> target_names(int mi) const {
    std::vector<std::string> names;
    if (doc.contains("meshes") && doc["meshes"].is_array() && doc["meshes"].size() > size_t(mi)) {
      const json& jm = doc["meshes"][mi];
      if (jm.contains("extras") && jm["extras"].is_object() && jm["extras"].contains("targetNames") &&
          jm["extras"]["targetNames"].is_array())
        for (const json& n : jm["extras"]["targetNames"]) names.push_back(n.is_string() ? n.get<std::string>() : "");
    }
    return names;
  }

  // Nodes: rest TRS or matrix, parents, default weights; checks finite values
  // and children in range with one parent each.
  std::vector<Animation::Node> nodes() const {
    std::vector<Animation::Node> nodes(model.nodes.size());
    for (size_t n = 0; n < model.nodes.size(); ++n) {
      const tinygltf::Node& src = model.nodes[n];
      Animation::Node& nd = nodes[n];
      const std::string nf = "nodes[" + std::to_string(n) + "]";
      auto finite = [&](const std::vector<double>& v, const char* key) {
        for (double x : v)
          if (!std::isfinite(x)) rd.fail(nf + "." + key, "non-finite value");
      };
      finite(src.translation, "translation");
      finite(src.rotation, "rotation");
      finite(src.scale, "scale");
      finite(src.matrix, "matrix");
      finite(src.weights, "weights");
      if (src.translation.size() == 3) nd.t = glm::vec3(src.translation[0], src.translation[1], src.translation[2]);
      if (src.rotation.size() == 4) nd.r = glm::vec4(src.rotation[0], src.rotation[1], src.rotation[2], src.rotation[3]);
      if (src.scale.size() == 3) nd.s = glm::vec3(src.scale[0], src.scale[1], src.scale[2]);
      if (src.matrix.size() == 16) {
        nd.has_matrix = true;
        for (int k = 0; k < 16; ++k) glm::value_ptr(nd.matrix)[k] = float(src.matrix[k]);
      }
      for (double x : src.weights) nd.weights.push_back(float(x));
      for (int c : src.children) {
        if (c < 0 || size_t(c) >= model.nodes.size()) rd.fail(nf + ".children", "node index out of range");
        if (nodes[c].parent >= 0 || size_t(c) == n) rd.fail(nf + ".children", "node " + std::to_string(c) + " has two parents");
        nodes[c].parent = int(n);
      }
    }
    return nodes;
  }

  // The first node with a perspective camera (glTF camera: looks down its -Z,
  // +Y up); checks camera indices up to it, yfov in (0, pi), znear > 0, zfar.
  CameraData camera() const {
    CameraData cd;
    for (size_t n = 0; n < model.nodes.size() && cd.node < 0; ++n) {
      const int c = model.nodes[n].camera;
      if (c < 0) continue;
      const std::string cf = "cameras[" + std::to_string(c) + "]";
      if (size_t(c) >= model.cameras.size()) rd.fail("nodes[" + std::to_string(n) + "].camera", "camera index out of range");
      const tinygltf::Camera& cam = model.cameras[size_t(c)];
      if (cam.type != "perspective") continue;
      const double yfov = cam.perspective.yfov, zn = cam.perspective.znear;
      if (!std::isfinite(yfov) || yfov <= 0 || yfov >= std::numbers::pi) rd.fail(cf + ".perspective.yfov", "expected an angle in (0, pi) radians");
      if (!std::isfinite(zn) || zn <= 0) rd.fail(cf + ".perspective.znear", "expected a positive number");
      cd.node = int(n);
      cd.yfov = float(yfov);
      cd.znear = float(zn);
      cd.aspect = cam.perspective.aspectRatio > 0 ? float(cam.perspective.aspectRatio) : 0.0f;
      const double zf = cam.perspective.zfar;  // 0: infinite (glTF)
      if (!std::isfinite(zf) || zf < 0 || (zf > 0 && zf <= zn))
        rd.fail(cf + ".perspective.zfar", "expected a number greater than znear (or none: infinite)");
      cd.zfar = float(zf);
    }
    return cd;
  }

  // Checks that following parents from any node ends (no cycles).
  void check_acyclic(const std::vector<Animation::Node>& nodes) const {
    for (size_t n = 0; n < nodes.size(); ++n) {
      size_t steps = 0;
      for (int p = nodes[n].parent; p >= 0; p = nodes[p].parent)
        if (++steps > nodes.size()) rd.fail("nodes", "the node hierarchy has a cycle");
    }
  }

  // The mesh node's default morph weights: its own, else the mesh's (checked
  // finite), padded or cut to `ntargets`.
  void default_weights(Animation::Node& mn, const tinygltf::Mesh& mesh, const std::string& mf, size_t ntargets) const {
    if (mn.weights.empty())
      for (double x : mesh.weights) {
        if (!std::isfinite(x)) rd.fail(mf + ".weights", "non-finite value");
        if (std::abs(x) > kMaxMorphWeight) rd.fail(mf + ".weights", "a weight of " + std::to_string(x) + beyond_weight);
        mn.weights.push_back(float(x));
      }
    mn.weights.resize(ntargets, 0.0f);
  }

  // Joints and inverse bind matrices of skin `skin`; checks at least one
  // joint, joint nodes in range and a MAT4 per joint.
  SkinData skin_data(int skin) const {
    SkinData sd;
    const tinygltf::Skin& sk = model.skins[skin];
    const std::string sf = "skins[" + std::to_string(skin) + "]";
    if (sk.joints.empty()) rd.fail(sf + ".joints", "expected at least one joint");
    for (int j : sk.joints) {
      if (j < 0 || size_t(j) >= model.nodes.size()) rd.fail(sf + ".joints", "node index out of range");
      sd.joints.push_back(j);
    }
    sd.ibm.assign(sk.joints.size(), glm::mat4(1.0f));
    if (sk.inverseBindMatrices >= 0) {
      const std::vector<double> m = rd.values(sk.inverseBindMatrices, sf + ".inverseBindMatrices", 16, "a MAT4 accessor");
      if (m.size() < 16 * sk.joints.size()) rd.fail(sf + ".inverseBindMatrices", "fewer matrices than joints");
      for (size_t k = 0; k < sk.joints.size(); ++k) {
        for (int e = 0; e < 16; ++e) glm::value_ptr(sd.ibm[k])[e] = float(m[16 * k + e]);
        const double det = glm::determinant(glm::dmat4(sd.ibm[k]));
        if (!(std::abs(det) > 1e-12) || !std::isfinite(det))
          rd.fail(sf + ".inverseBindMatrices", "matrix " + std::to_string(k) + " is singular (determinant " +
                                                  std::to_string(det) + ")");
      }
    }
    return sd;
  }

  // Channel `c` of the first animation into `out`; false for one that does
  // not move the mesh (another path, another mesh's weights). Checks the
  // target node (in range, no matrix), weights only with morph targets, the
  // sampler (in range, known interpolation, increasing non-negative times,
  // the output's count).
  bool channel(const tinygltf::Animation& an, size_t c, const std::vector<Animation::Node>& nodes, int mesh_node,
               size_t ntargets, Animation::Channel& out, double& last_time) const {
    const tinygltf::AnimationChannel& ch = an.channels[c];
    const std::string cf = "animations[0].channels[" + std::to_string(c) + "]";
    if (ch.target_path == "translation") out.path = 0, out.comps = 3;
    else if (ch.target_path == "rotation") out.path = 1, out.comps = 4;
    else if (ch.target_path == "scale") out.path = 2, out.comps = 3;
    else if (ch.target_path == "weights") out.path = 3, out.comps = int(ntargets);
    else return false;  // other paths (extensions) do not move the mesh
    if (ch.target_node < 0 || size_t(ch.target_node) >= model.nodes.size()) rd.fail(cf + ".target.node", "node index out of range");
    out.node = ch.target_node;
    if (nodes[out.node].has_matrix) rd.fail(cf + ".target.node", "an animated node must not have a matrix");
    if (out.path == 3) {
      if (out.node != mesh_node) return false;  // weights of another mesh
      if (ntargets == 0) rd.fail(cf, "weights animated on a mesh without morph targets");
    }
    if (ch.sampler < 0 || size_t(ch.sampler) >= an.samplers.size()) rd.fail(cf + ".sampler", "sampler index out of range");
    const tinygltf::AnimationSampler& s = an.samplers[ch.sampler];
    const std::string sf = "animations[0].samplers[" + std::to_string(ch.sampler) + "]";
    if (s.interpolation == "STEP") out.interp = 1;
    else if (s.interpolation == "CUBICSPLINE") out.interp = 2;
    else if (s.interpolation == "LINEAR" || s.interpolation.empty()) out.interp = 0;
    else rd.fail(sf + ".interpolation", "expected LINEAR, STEP or CUBICSPLINE");
    const std::vector<double> in = rd.values(s.input, sf + ".input", 1, "a SCALAR accessor");
    int oc = 0;
    const std::vector<double> ov = rd.values(s.output, sf + ".output", oc);
    if (in.empty()) rd.fail(sf + ".input", "no keyframes");
    if (out.path == 3)
      for (double w : ov)
        if (std::abs(w) > kMaxMorphWeight) rd.fail(sf + ".output", "a morph weight of " + std::to_string(w) + beyond_weight);
    for (size_t k = 0; k < in.size(); ++k) {
      if (in[k] < 0) rd.fail(sf + ".input", "negative time");
      if (in[k] > kMaxAnimationSeconds)
        rd.fail(sf + ".input", "a time of " + std::to_string(in[k]) + " s; at most " +
                                   std::to_string(int(kMaxAnimationSeconds)) + " s (the frame limit at 30 fps)");
      if (k && in[k] <= in[k - 1]) rd.fail(sf + ".input", "times must increase strictly");
    }
    const size_t per_key = size_t(out.comps) * (out.interp == 2 ? 3 : 1);
    if (ov.size() != in.size() * per_key)
      rd.fail(sf + ".output", "expected " + std::to_string(per_key) + " values per keyframe");
    for (double x : in) out.in.push_back(float(x));
    for (double x : ov) out.out.push_back(float(x));
    last_time = in.back();
    return true;
  }

  // The first animation's channels that move the mesh, and its duration
  // (latest keyframe); checks there is an animation, each channel, at least
  // one kept and at most an hour.
  std::vector<Animation::Channel> channels(const std::vector<Animation::Node>& nodes, int mesh_node, size_t ntargets,
                                           double& duration) const {
    if (model.animations.empty()) rd.fail("animations", "no animation (expected the speech animation)");
    const tinygltf::Animation& an = model.animations[0];
    std::vector<Animation::Channel> out;
    duration = 0;
    for (size_t c = 0; c < an.channels.size(); ++c) {
      Animation::Channel ch;
      double last_time = 0;
      if (!channel(an, c, nodes, mesh_node, ntargets, ch, last_time)) continue;
      duration = std::max(duration, last_time);
      out.push_back(std::move(ch));
    }
    if (out.empty()) rd.fail("animations[0].channels", "no channel moves a node or the mesh's weights");
    if (duration > 3600) rd.fail("animations[0]", "longer than an hour");
    return out;
  }
};

}  // namespace

Animation load_animation(const fs::path& path, const fs::path& landmarks_json) {
  return load_animation_bytes(read_bytes(path, path.string()), path, landmarks_json);
}

Animation load_animation_bytes(std::vector<unsigned char> bytes, const fs::path& path, const fs::path& landmarks_json) {
  const std::string file = path.string();
  json doc;
  tinygltf::Model model;
  {
    bool is_glb = false;
    doc = json_part(bytes, file, is_glb);
    check_views(doc, file);
    check_accessors(doc, file);
    parse_model(bytes, is_glb, path, file, model);
  }

  Animation A;
  A.source_ = file;
  const Loader ld{model, doc, file};
  if (model.meshes.empty()) ld.rd.fail("meshes", "no mesh (expected a face mesh)");
  // Landmarks: the sidecar, else the extras of a mesh or a node.
  A.lm_ = landmarks_json.empty() ? ld.extras_landmarks() : ld.sidecar_landmarks(landmarks_json);

  // The mesh: every primitive a triangle list; morph targets and skin data.
  const int mi = A.lm_.mesh;
  const tinygltf::Mesh& mesh = model.meshes[mi];
  const std::string mf = "meshes[" + std::to_string(mi) + "]";
  BaseColor bc = ld.base_color(mesh);
  A.base_color_factor_ = bc.factor;
  A.texture_ = std::move(bc.texture);
  A.mesh_node_ = ld.mesh_node(mi, mf);
  const int skin = ld.skin_of(A.mesh_node_);
  A.skinned_ = skin >= 0;
  MeshData md = ld.mesh_data(mi, mf, bc.texcoord, skin);
  const size_t ntargets = md.targets.size();
  A.base_ = std::move(md.base);
  A.targets_ = std::move(md.targets);
  A.uvs_ = std::move(md.uvs);
  A.tris_ = std::move(md.tris);
  A.joints_ = std::move(md.joints);
  A.weights_ = std::move(md.weights);
  A.target_names_ = ld.target_names(mi);

  // Nodes, the camera, the mesh node's default weights, the skin.
  A.nodes_ = ld.nodes();
  const CameraData cd = ld.camera();
  A.camera_node_ = cd.node;
  A.camera_yfov_ = cd.yfov;
  A.camera_znear_ = cd.znear;
  A.camera_aspect_ = cd.aspect;
  A.camera_zfar_ = cd.zfar;
  ld.check_acyclic(A.nodes_);
  ld.default_weights(A.nodes_[A.mesh_node_], mesh, mf, ntargets);
  if (A.skinned_) {
    SkinData sd = ld.skin_data(skin);
    A.skin_joints_ = std::move(sd.joints);
    A.ibm_ = std::move(sd.ibm);
  }

  // The animation: the first one; its channels sampled at 30 fps.
  double duration = 0;
  A.channels_ = ld.channels(A.nodes_, A.mesh_node_, ntargets, duration);
  A.frames_ = int(std::lround(duration * kAnimationFps)) + 1;
  return A;
}

}  // namespace im
