// The files of a render's output folder (pipeline/render_job.h): frame and
// mask names, the run key that says which inputs and options made a frame,
// the per-frame sidecars that make resuming safe, and the EXR writer.
#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "detail/detail.h"

namespace im::pipeline {

// XXH3-64 of a file's bytes, or of a directory's regular files (their
// relative paths, sizes and hashes, in name order), as 16 hex digits;
// `bytes` gets the total size. InputError when unreadable.
std::string hash_path(const std::filesystem::path& p, uint64_t* bytes = nullptr);
std::string hash_bytes(const void* data, size_t size);

// {"path", "bytes", "xxh3"} of an input file or directory (null for an
// empty path), as run keys and run reports list their inputs.
nlohmann::ordered_json input_entry(const std::filesystem::path& p);

// Detailization's options as run keys and reports write them: "seamless",
// "poisson_colour" (rgb|luma), "patch_colour" (database|shifted),
// "poisson_band".
nlohmann::ordered_json detail_options_json(const DetailOptions& o);

// "0042" for frame 42 (4 digits, more when needed).
std::string frame_stem(int frame);

// What made a frame: {"inputs": {name: {"path", "bytes", "xxh3"}}, "options":
// {...}} and the XXH3 of its compact dump without the paths (the same files
// elsewhere give the same key). Two runs share a key exactly when they would
// write the same bytes.
struct RunKey {
  nlohmann::ordered_json json;
  std::string hash;
};
RunKey make_run_key(nlohmann::ordered_json inputs, nlohmann::ordered_json options);

// What differs between two keys, for a message: "options.view: [33,0] -> [20,0]"
// (the first few differences).
std::string describe_key_change(const nlohmann::ordered_json& old_key, const nlohmann::ordered_json& new_key);

// A finished frame's sidecar (OUT/meta/NNNN.json).
struct FrameRecord {
  int frame = 0;
  std::string key;    // RunKey::hash
  nlohmann::ordered_json key_json;
  std::string file;   // relative to OUT: frames/NNNN.png
  uint64_t file_bytes = 0;
  std::string file_xxh3;
  std::string mask_file;
  uint64_t mask_bytes = 0;
  std::string mask_xxh3;
  nlohmann::ordered_json stats;  // stage times, searched patches, Poisson (render.json's per-frame entry)
};
nlohmann::ordered_json record_json(const FrameRecord& r);
// Reads a sidecar; nullopt when it is missing or unreadable (then the frame is
// not complete, and will be rendered again).
std::optional<FrameRecord> read_record(const std::filesystem::path& sidecar);
// True when `r`'s files exist under `out` with the sizes and hashes it names.
bool record_files_match(const std::filesystem::path& out, const FrameRecord& r);

// A frame as OpenEXR (ZIP compression): half R, G, B, A (the 8-bit sRGB
// colour decoded to linear, alpha / 255), half `mask` (alpha / 255), float
// `id` (the object ids) and float `Z` (depth in [0, 1]), written through a
// temporary name and renamed.
void write_exr_atomic(const std::filesystem::path& path, const Rgba8Image& colour, const std::vector<uint8_t>& mask,
                      const std::vector<uint32_t>& ids, const std::vector<float>& depth);
// The colour of such a file back as 8-bit sRGB (exactly the bytes written).
Rgba8Image read_exr_colour(const std::filesystem::path& path);

// sRGB <-> linear (IEC 61966-2-1), for 8-bit codes.
float srgb_to_linear(uint8_t v);
uint8_t linear_to_srgb8(float v);

}  // namespace im::pipeline
