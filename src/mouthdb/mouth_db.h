// The mouth database (method.md, "Mouth database on disk"): a directory with
// manifest.json {"format": "innermouth-mouth-db", "version": 2, "width": W,
// "height": H, "frame": {"mouth_centre": [x, y], "mouth_half_width": w,
// "measured": "..."}, "images": [{"file": ..., "subject": ..., "label": ...},
// ...]}. Version 1 has no "frame" and reads as centre (120.5, 93), half
// width 62 (the convention of the first databases, 241x201).
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace im {

class Problems;

struct MouthDbEntry {
  std::string file;     // as written in the manifest, relative to it
  std::string subject;  // may be empty
  std::string label;    // may be empty
};

// Where the mouth sits in the database's images (manifest "frame"), so that a
// rendered or filmed mouth can be aligned to them (composite/mouth_align.h):
// the rest mouth's centre and half its width (inner-lip corners), in pixels
// of the database images with pixel centres at +0.5. `measured` says how the
// numbers were found (free text, kept as written; may be empty).
struct MouthFrame {
  float centre_x = 120.5f, centre_y = 93.0f;
  float half_width = 62.0f;
  std::string measured;
};
constexpr int kMouthDbVersion = 2;  // what write_mouth_db writes; 1 and 2 are read

struct MouthDb {
  std::filesystem::path dir;
  int width = 0, height = 0;
  int version = kMouthDbVersion;  // as read (1 or 2)
  MouthFrame frame;               // version 1: the defaults above
  std::vector<MouthDbEntry> entries;
  // All images, RGBA8, one after another: count() * width * height * 4 bytes.
  // Either owned here (a directory load, or built in memory) ...
  std::vector<uint8_t> rgba;
  // ... or, for a pack, a read-only mapping of the pack file that `mapping`
  // keeps alive (then rgba is empty).
  const uint8_t* mapped = nullptr;
  std::shared_ptr<const void> mapping;
  // A pack's extra section when it holds the pruned search's bound tables
  // (detail/patch_bounds.h reads them; kept alive by `mapping`), else null.
  const void* bounds = nullptr;
  size_t bounds_bytes = 0;
  uint32_t bounds_version = 0;

  int count() const { return int(entries.size()); }
  size_t image_bytes() const { return size_t(width) * size_t(height) * 4; }
  const uint8_t* data() const { return mapped ? mapped : rgba.data(); }
  const uint8_t* image(int i) const { return data() + size_t(i) * image_bytes(); }
};

// A non-owning view of N images of W x H RGBA8 laid out as in MouthDb::rgba.
// This is what the search and blending take, so tests and benchmarks can
// build databases in memory without files.
struct MouthDbView {
  int width = 0, height = 0, count = 0;
  const uint8_t* rgba = nullptr;
  size_t image_bytes() const { return size_t(width) * size_t(height) * 4; }
  const uint8_t* image(int i) const { return rgba + size_t(i) * image_bytes(); }
};
inline MouthDbView view(const MouthDb& db) { return {db.width, db.height, db.count(), db.data()}; }

// Loads and validates a database directory, or a pack file written by
// `innermouth db pack` (then load_mouth_db_pack). Throws InputError with one line
// "FILE: FIELD: what was expected" for: missing or unreadable manifest, bad
// JSON, wrong or missing "format"/"version"/"width"/"height"/"images" keys or
// types, zero images, an entry without "file", a path that is absolute or
// leaves the database directory, a missing or corrupt image, an image whose
// size differs from width x height.
MouthDb load_mouth_db(const std::filesystem::path& dir_or_pack);

// Checks a database directory like load_mouth_db, but reports every problem
// to `p` (use Problems::Mode::kCollectAll) instead of stopping at the first:
// every manifest entry and every image is looked at.
void check_mouth_db(const std::filesystem::path& dir, Problems& p);

// Validates manifest text alone (no image files are read; file names are
// checked for form only). `label` names it in messages. Used for packs.
MouthDb parse_mouth_manifest(const std::string& text, const std::string& label, Problems& p);

// Maps a pack (src/pack/pack.h) of kind mouth database: verifies the header,
// version and checksums, validates the stored manifest, and returns a
// database whose pixels are the mapped file (no copy).
MouthDb load_mouth_db_pack(const std::filesystem::path& pack);

// The manifest alone of a database directory or pack (no image is read):
// its size, frame and entries, validated as load_mouth_db does (entries'
// file names for form only); rgba stays empty. For aligning to a database
// without loading its images.
MouthDb load_mouth_db_manifest(const std::filesystem::path& dir_or_pack);

// Streams a database's images in order without holding them all (for
// uploading a large database to a device): `sink(first, images)` is called
// with images [first, first + images.count), at most `batch` at a time;
// `images.rgba` is valid during the call only. A directory's images are
// decoded batch by batch (in parallel within a batch); a pack's are its
// mapping, released from memory (madvise) once handed over. Same checks and
// InputErrors as load_mouth_db; returns the header (rgba empty; no mapping
// unless the pack has bound tables, which stay mapped for `bounds`).
MouthDb stream_mouth_db(const std::filesystem::path& dir_or_pack, int batch,
                        const std::function<void(int first, const MouthDbView& images)>& sink);

// Reads manifest.json of a database directory as text (InputError when the
// directory or the file is missing or unreadable).
std::string read_db_manifest(const std::filesystem::path& dir);

// Writes a database directory (manifest + PNG files) from in-memory images;
// used by the example builder and tests. Files are written temp-then-rename.
void write_mouth_db(const std::filesystem::path& dir, const MouthDb& db);

}  // namespace im
