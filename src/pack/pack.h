// Packed databases: one binary file that holds a database's manifest and all
// its images, so that loading is a map, a checksum and a copy to the device
// instead of thousands of PNG decodes (`innermouth db pack DIR --out FILE`).
//
// Layout (little-endian; docs/formats.md, "Packed databases"):
//   [0, 256)          header (PackHeader below)
//   [manifest_offset) the database's manifest.json text, UTF-8, as on disk
//   [data_offset)     count images of width x height RGBA8, row-major, one
//                     after another; data_offset is a multiple of 4096 so the
//                     mapping can be used (or imported) page-aligned
// Checksums are XXH3-64 (libxxhash): of the manifest bytes; of the data, as
// the XXH3-64 of the list of XXH3-64s of its 64 MiB chunks (so it can be
// verified on several threads); and of the header bytes before
// header_checksum. A reader refuses a file whose magic, version, sizes or any
// checksum is wrong.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace im {

constexpr uint32_t kPackVersion = 1;
constexpr char kPackMagic[8] = {'I', 'M', 'P', 'A', 'C', 'K', '\r', '\n'};
constexpr uint64_t kPackChunk = uint64_t(64) << 20;
constexpr uint64_t kPackAlign = 4096;

enum class PackKind : uint32_t { kMouthDb = 1, kTongueDb = 2 };
const char* pack_kind_name(PackKind k);

#pragma pack(push, 1)
struct PackHeader {
  char magic[8];
  uint32_t version;
  uint32_t kind;  // PackKind
  uint32_t width, height, count, channels;  // channels = 4
  uint64_t manifest_offset, manifest_bytes;
  uint64_t data_offset, data_bytes;
  uint64_t manifest_checksum, data_checksum;
  uint64_t header_checksum;  // of the bytes before this field
  // An optional extra section after the data (all zero: none), added without
  // a version change: a build that does not know it ignores these bytes, and
  // a version-1 pack written before it reads as having none. For a mouth
  // database: the pruned search's bound tables (kind 1, detail/patch_bounds.h).
  uint64_t extra_offset, extra_bytes, extra_checksum;  // checksum as the data's
  uint32_t extra_kind, extra_version;
  uint64_t extra_fields_checksum;  // XXH3-64 of the 32 bytes of extra_* above
  uint8_t reserved[256 - 88 - 40];
};
#pragma pack(pop)
static_assert(sizeof(PackHeader) == 256);

// Writes a pack (temp file, then rename). `pixels` holds count * width *
// height * 4 bytes. Throws InputError naming `path` when it cannot be written.
// `extra` (optional): the extra section (a multiple of 4096 bytes from the
// start of the file, after the data).
struct PackExtra {
  uint32_t kind = 0, version = 0;
  const void* data = nullptr;
  uint64_t bytes = 0;
};
constexpr uint32_t kPackExtraPatchBounds = 1;
void write_pack(const std::filesystem::path& path, PackKind kind, const std::string& manifest, int width,
                int height, int count, const uint8_t* pixels, const PackExtra& extra = {});

// An open, verified pack: the file is mapped read-only for its lifetime.
class Pack {
 public:
  // Maps `path` and verifies it. `expect` is the kind the caller can use;
  // another kind is refused. Throws InputError "FILE: FIELD: ..." naming what
  // is wrong (not a pack, version, kind, sizes, which checksum).
  static std::shared_ptr<const Pack> open(const std::filesystem::path& path, PackKind expect);
  // Maps and verifies without a kind expectation (for `db check FILE`).
  static std::shared_ptr<const Pack> open_any(const std::filesystem::path& path);
  ~Pack();
  Pack(const Pack&) = delete;
  Pack& operator=(const Pack&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const PackHeader& header() const { return h_; }
  PackKind kind() const { return PackKind(h_.kind); }
  std::string manifest() const;
  const uint8_t* data() const { return base_ + h_.data_offset; }
  // The extra section (verified on open), or data nullptr and bytes 0.
  PackExtra extra() const;
  // Empty when the stored manifest's image count and size (as the caller
  // parsed them) agree with the header, else the one-line reason.
  std::string mismatch(size_t count, int width, int height) const;

 private:
  Pack() = default;
  std::filesystem::path path_;
  PackHeader h_{};
  const uint8_t* base_ = nullptr;
  size_t size_ = 0;
};

// The extra section's kind, version and size from the header alone (no
// mapping, no checksum; data is null), for a cheap decision before a load
// that verifies everything. All zero for a file that is not a pack or has
// no extra section.
PackExtra peek_pack_extra(const std::filesystem::path& path);

// The data checksum as defined above (exposed for tests).
uint64_t pack_data_checksum(const uint8_t* data, uint64_t bytes);

}  // namespace im
