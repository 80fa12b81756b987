// The mouth database (method.md, "Mouth database on disk"): a directory with
// manifest.json {"format": "innermouth-mouth-db", "version": 1, "width": W,
// "height": H, "images": [{"file": ..., "subject": ..., "label": ...}, ...]}.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace im {

struct MouthDbEntry {
  std::string file;     // as written in the manifest, relative to it
  std::string subject;  // may be empty
  std::string label;    // may be empty
};

struct MouthDb {
  std::filesystem::path dir;
  int width = 0, height = 0;
  std::vector<MouthDbEntry> entries;
  // All images, RGBA8, one after another: count() * width * height * 4 bytes.
  std::vector<uint8_t> rgba;

  int count() const { return int(entries.size()); }
  size_t image_bytes() const { return size_t(width) * size_t(height) * 4; }
  const uint8_t* image(int i) const { return rgba.data() + size_t(i) * image_bytes(); }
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
inline MouthDbView view(const MouthDb& db) { return {db.width, db.height, db.count(), db.rgba.data()}; }

// Loads and validates a database directory. Throws InputError with one line
// "FILE: FIELD: what was expected" for: missing or unreadable manifest, bad
// JSON, wrong or missing "format"/"version"/"width"/"height"/"images" keys or
// types, zero images, an entry without "file", a path that is absolute or
// leaves the database directory, a missing or corrupt image, an image whose
// size differs from width x height.
MouthDb load_mouth_db(const std::filesystem::path& dir);

// Writes a database directory (manifest + PNG files) from in-memory images;
// used by the example builder and tests. Files are written temp-then-rename.
void write_mouth_db(const std::filesystem::path& dir, const MouthDb& db);

}  // namespace im
