#include "pipeline/render_files.h"

#include <OpenImageIO/imageio.h>
#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "core/fault.h"
#include "core/error.h"
#include "core/manifest_util.h"

namespace im::pipeline {

namespace fs = std::filesystem;

namespace {

std::string hex64(uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

uint64_t hash_file(const fs::path& p, uint64_t* bytes) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw InputError(where(p.string(), "", "cannot read the file (to hash it)"));
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset(st);
  std::vector<char> buf(1 << 20);
  uint64_t n = 0;
  while (f) {
    f.read(buf.data(), std::streamsize(buf.size()));
    const std::streamsize got = f.gcount();
    if (got <= 0) break;
    XXH3_64bits_update(st, buf.data(), size_t(got));
    n += uint64_t(got);
  }
  const bool bad = f.bad();
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  if (bad) throw InputError(where(p.string(), "", "read error (while hashing it)"));
  if (bytes) *bytes = n;
  return h;
}

}  // namespace

std::string hash_bytes(const void* data, size_t size) { return hex64(XXH3_64bits(data, size)); }

nlohmann::ordered_json input_entry(const fs::path& p) {
  if (p.empty()) return nullptr;
  uint64_t bytes = 0;
  const std::string h = hash_path(p, &bytes);
  return {{"path", p.string()}, {"bytes", bytes}, {"xxh3", h}};
}

nlohmann::ordered_json detail_options_json(const DetailOptions& o) {
  return {{"seamless", o.seamless},
          {"poisson_colour", o.luma_poisson ? "luma" : "rgb"},
          {"patch_colour", o.shift_patches ? "shifted" : "database"},
          {"poisson_band", o.poisson_band},
          {"poisson_agree", o.poisson_agree},
          {"patch_distance", o.mean_removed_search ? "mean-removed" : "ssd"}};
}

std::string hash_path(const fs::path& p, uint64_t* bytes) {
  std::error_code ec;
  if (!fs::is_directory(p, ec)) return hex64(hash_file(p, bytes));
  std::vector<fs::path> files;
  for (fs::recursive_directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) files.push_back(it->path());
  if (ec) throw InputError(where(p.string(), "", "cannot list the directory (to hash it): " + ec.message()));
  std::sort(files.begin(), files.end());
  std::string list;
  uint64_t total = 0;
  for (const fs::path& f : files) {
    uint64_t n = 0;
    const uint64_t h = hash_file(f, &n);
    list += fs::relative(f, p).generic_string() + " " + std::to_string(n) + " " + hex64(h) + "\n";
    total += n;
  }
  if (bytes) *bytes = total;
  return hash_bytes(list.data(), list.size());
}

std::string frame_stem(int frame) {
  char b[16];
  std::snprintf(b, sizeof b, "%04d", frame);
  return b;
}

RunKey make_run_key(nlohmann::ordered_json inputs, nlohmann::ordered_json options) {
  RunKey k;
  k.json["inputs"] = std::move(inputs);
  k.json["options"] = std::move(options);
  // The bytes decide, not where they were read from: a farm's nodes may see
  // the same files under other paths.
  nlohmann::ordered_json h = k.json;
  for (auto& [name, v] : h["inputs"].items()) v.erase("path");
  const std::string s = h.dump();
  k.hash = hash_bytes(s.data(), s.size());
  return k;
}

std::string describe_key_change(const nlohmann::ordered_json& a, const nlohmann::ordered_json& b) {
  std::string out;
  int n = 0;
  for (const char* part : {"inputs", "options"}) {
    if (!a.contains(part) || !b.contains(part) || !a[part].is_object() || !b[part].is_object()) continue;
    for (const auto& [name, v] : b[part].items()) {
      const bool had = a[part].contains(name);
      if (had && a[part][name] == v) continue;
      if (n++ < 3) {
        if (!out.empty()) out += ", ";
        std::string before = had ? a[part][name].dump() : "none";
        std::string after = v.dump();
        if (std::string(part) == "inputs") {  // the path, and whether its bytes changed
          before = had && a[part][name].contains("path") ? a[part][name]["path"].dump() : before;
          after = v.contains("path") ? v["path"].dump() : after;
          if (before == after) after += " (its contents changed)";
        }
        out += std::string(part) + "." + name + ": " + before + " -> " + after;
      }
    }
  }
  if (n > 3) out += " and " + std::to_string(n - 3) + " more";
  return out.empty() ? "the innermouth version or the key's layout" : out;
}

nlohmann::ordered_json record_json(const FrameRecord& r) {
  nlohmann::ordered_json j;
  j["format"] = "innermouth-render-frame";
  j["version"] = 1;
  j["frame"] = r.frame;
  j["key"] = r.key;
  j["file"] = {{"path", r.file}, {"bytes", r.file_bytes}, {"xxh3", r.file_xxh3}};
  j["mask"] = {{"path", r.mask_file}, {"bytes", r.mask_bytes}, {"xxh3", r.mask_xxh3}};
  j["stats"] = r.stats;
  j["run"] = r.key_json;
  return j;
}

std::optional<FrameRecord> read_record(const fs::path& sidecar) {
  std::ifstream f(sidecar, std::ios::binary);
  if (!f) return std::nullopt;
  try {
    // A sidecar is ours, but OUT is a shared folder: one nested too deep
    // is not ours (and would overflow the parse).
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (!json_nesting_problem(text).empty()) return std::nullopt;
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
    if (j.value("format", "") != "innermouth-render-frame" || j.value("version", 0) != 1) return std::nullopt;
    FrameRecord r;
    r.frame = j.at("frame").get<int>();
    r.key = j.at("key").get<std::string>();
    r.file = j.at("file").at("path").get<std::string>();
    r.file_bytes = j.at("file").at("bytes").get<uint64_t>();
    r.file_xxh3 = j.at("file").at("xxh3").get<std::string>();
    r.mask_file = j.at("mask").at("path").get<std::string>();
    r.mask_bytes = j.at("mask").at("bytes").get<uint64_t>();
    r.mask_xxh3 = j.at("mask").at("xxh3").get<std::string>();
    r.stats = j.value("stats", nlohmann::ordered_json::object());
    r.key_json = j.value("run", nlohmann::ordered_json::object());
    return r;
  } catch (const std::bad_alloc&) {
    throw;  // not a sidecar of another kind
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool record_files_match(const fs::path& out, const FrameRecord& r) {
  for (const auto& [rel, bytes, hash] :
       {std::tuple{r.file, r.file_bytes, r.file_xxh3}, std::tuple{r.mask_file, r.mask_bytes, r.mask_xxh3}}) {
    std::error_code ec;
    const fs::path p = out / rel;
    if (rel.empty() || rel.find("..") != std::string::npos || !fs::is_regular_file(p, ec)) return false;
    if (fs::file_size(p, ec) != bytes || ec) return false;
    try {
      uint64_t n = 0;
      if (hash_path(p, &n) != hash || n != bytes) return false;
    } catch (const InputError&) {
      return false;
    }
  }
  return true;
}

float srgb_to_linear(uint8_t v) {
  const double c = v / 255.0;
  return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

uint8_t linear_to_srgb8(float v) {
  const double c = std::clamp(double(v), 0.0, 1.0);
  const double s = c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return uint8_t(std::lround(std::clamp(s, 0.0, 1.0) * 255.0));
}

void write_exr_atomic(const fs::path& path, const Rgba8Image& colour, const std::vector<uint8_t>& mask,
                      const std::vector<uint32_t>& ids, const std::vector<float>& depth) {
  const int w = colour.width, h = colour.height;
  const size_t n = size_t(w) * h;
  if (mask.size() != n || ids.size() != n || depth.size() != n)
    throw InputError(where(path.string(), "", "EXR channels of different sizes"));
  float lut[256];
  for (int i = 0; i < 256; ++i) lut[i] = srgb_to_linear(uint8_t(i));
  std::vector<float> px(n * 7);
  for (size_t i = 0; i < n; ++i) {
    float* o = px.data() + i * 7;
    const uint8_t* c = colour.px.data() + i * 4;
    o[0] = lut[c[0]];
    o[1] = lut[c[1]];
    o[2] = lut[c[2]];
    o[3] = c[3] / 255.0f;
    o[4] = mask[i] / 255.0f;
    o[5] = float(ids[i]);
    o[6] = depth[i];
  }
  OIIO::ImageSpec spec(w, h, 7, OIIO::TypeDesc::HALF);
  spec.channelnames = {"R", "G", "B", "A", "mask", "id", "Z"};
  spec.channelformats = {OIIO::TypeDesc::HALF, OIIO::TypeDesc::HALF, OIIO::TypeDesc::HALF, OIIO::TypeDesc::HALF,
                         OIIO::TypeDesc::HALF, OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::FLOAT};
  spec.alpha_channel = 3;
  spec.z_channel = 6;
  spec.attribute("compression", "zip");
  spec.attribute("oiio:ColorSpace", "Linear");
  const fs::path tmp = temp_beside(path);
  std::error_code ec;
  auto fail = [&](const std::string& why) {
    fs::remove(tmp, ec);
    return InputError(where(path.string(), "", "cannot write the EXR: " + why));
  };
  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) throw fail(OIIO::geterror());
  if (fault_now(Fault::kWrite)) throw fail("No space left on device");
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, px.data())) {
    const std::string why = out->geterror();
    out->close();
    throw fail(why);
  }
  if (!out->close()) throw fail(out->geterror());
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(tmp, path, ec);
  if (ec) throw fail("cannot rename the temporary file into place");
}

Rgba8Image read_exr_colour(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw InputError(where(path.string(), "", "cannot read the EXR: " + OIIO::geterror()));
  const OIIO::ImageSpec& s = in->spec();
  if (s.nchannels < 4 || s.width <= 0 || s.height <= 0 || int64_t(s.width) * s.height > kMaxImagePixels)
    throw InputError(where(path.string(), "", "not a render's EXR (expected R, G, B, A)"));
  // R, G, B, A by name (EXR files keep their channels in name order).
  const int ci[4] = {s.channelindex("R"), s.channelindex("G"), s.channelindex("B"), s.channelindex("A")};
  if (*std::min_element(ci, ci + 4) < 0) throw InputError(where(path.string(), "", "not a render's EXR (expected R, G, B, A)"));
  std::vector<float> all(size_t(s.width) * s.height * size_t(s.nchannels));
  if (!in->read_image(0, 0, 0, s.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
    throw InputError(where(path.string(), "", "cannot read the EXR: " + in->geterror()));
  std::vector<float> px(size_t(s.width) * s.height * 4);
  for (size_t i = 0; i < size_t(s.width) * s.height; ++i)
    for (int c = 0; c < 4; ++c) px[i * 4 + c] = all[i * size_t(s.nchannels) + size_t(ci[c])];
  Rgba8Image img(s.width, s.height);
  for (size_t i = 0; i < size_t(s.width) * s.height; ++i) {
    for (int c = 0; c < 3; ++c) img.px[i * 4 + c] = linear_to_srgb8(px[i * 4 + c]);
    img.px[i * 4 + 3] = uint8_t(std::lround(std::clamp(px[i * 4 + 3], 0.0f, 1.0f) * 255.0f));
  }
  return img;
}

}  // namespace im::pipeline
