// The tongue set database (paper 3.2 and 5.2.2; method.md "Tongue (paper
// 5.2)"): for each of the 149 phoneme combinations of Table 4 a sequence of
// frontal RGBA tongue images (tongue separated: alpha 0 outside it) in three
// parts: transit in, peak, transit out.
//
// On disk: a directory with manifest.json
//   {"format": "innermouth-tongue-db", "version": 1, "width": W, "height": H,
//    "luma": "rec601",
//    "combinations": [{"name": "C(pe)-B(ta)",
//                      "in": ["c000/in-00.png", ...], "peak": [...], "out": [...]},
//                     ...]}
// Files are relative to the manifest. The writer puts combination k of
// phon::all_combinations() in directory "cKKK" (c000..c148) as in-NN.png,
// peak-NN.png, out-NN.png; readers take any relative paths inside the
// directory. Names are the UTF-8 combination names (phon/combinations.h).
// A complete database lists each of the 149 combinations exactly once; the
// order of the array is free. Every part has at least one image; every image
// is W x H RGBA with at least one tongue pixel. More keys may be added.
//
// Tongue pixels and luminance (the pose rules of paper 5.2.4 read these):
// a tongue pixel has alpha > 127; its luminance is Rec.601 luma
// Y = 0.299 R + 0.587 G + 0.114 B on the 8-bit values ("luma": "rec601"; the
// only value; a manifest without "luma" means rec601).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/problems.h"

namespace im {

constexpr const char* kTongueDbFormat = "innermouth-tongue-db";
constexpr int kTongueMinSide = 8;
constexpr int kTongueMaxSide = 4096;

enum class TonguePart : uint8_t { kIn, kPeak, kOut };
const char* tongue_part_name(TonguePart p);  // "in", "peak", "out"

constexpr uint8_t kTongueAlphaMin = 128;  // alpha >= this (i.e. > 127) is a tongue pixel

// Luminance statistics of one image's tongue pixels.
struct TongueImageStats {
  int pixels = 0;          // tongue pixels (alpha > 127)
  double mean_luma = 0.0;  // their mean luma (0 when pixels == 0)
  // The brightest tongue pixel (maximum luma; ties: the first in row-major
  // order, i.e. the highest, then the leftmost). -1 when pixels == 0. The
  // pose rule reads the tongue tip height from by.
  int bx = -1, by = -1;
  double max_luma = 0.0;
};
TongueImageStats tongue_image_stats(const uint8_t* rgba, int width, int height);

struct TongueDb {
  std::filesystem::path dir;  // where it was loaded from (empty when generated)
  int width = 0, height = 0;

  struct Set {
    int combination = -1;  // index in phon::all_combinations()
    std::string name;      // its name
    // Files as written in the manifest, relative to it.
    std::vector<std::string> in, peak, out;
    int first_image = 0;  // index of its first image in rgba (in, then peak, then out)

    int count() const { return int(in.size() + peak.size() + out.size()); }
    const std::vector<std::string>& part(TonguePart p) const {
      return p == TonguePart::kIn ? in : p == TonguePart::kPeak ? peak : out;
    }
    // Index in rgba of the first image of a part.
    int part_first(TonguePart p) const {
      return first_image + (p == TonguePart::kIn ? 0 : p == TonguePart::kPeak ? int(in.size())
                                                                                : int(in.size() + peak.size()));
    }
  };
  std::vector<Set> sets;  // manifest order
  // All images, RGBA8, width x height each, one after another: for each set in
  // order its in, then peak, then out images (empty after parse_tongue_manifest).
  std::vector<uint8_t> rgba;

  size_t image_bytes() const { return size_t(width) * size_t(height) * 4; }
  int image_count() const;  // sum of the sets' counts
  const uint8_t* image(int i) const { return rgba.data() + size_t(i) * image_bytes(); }
  uint8_t* image(int i) { return rgba.data() + size_t(i) * image_bytes(); }

  // The set of a combination index, or nullptr.
  const Set* find(int combination) const;
  const Set* find(const std::string& name) const;

  // Per-image statistics (computed on each call).
  TongueImageStats stats(int i) const { return tongue_image_stats(image(i), width, height); }
  double image_mean_luma(int i) const { return stats(i).mean_luma; }
  // Mean over the images of a set (or of one part) of their tongue mean luma.
  double set_mean_luma(const Set& s) const;
  double part_mean_luma(const Set& s, TonguePart p) const;
  // The pose rule's two ends (paper 5.2.4: "the minimum value (tip line P)
  // is 54 and the maximum value (tip line A) is 137"): the lowest and the
  // highest tongue mean luma of any image in the database. A frame with the
  // darkest mean puts the tongue tip at the posterior teeth, one with the
  // brightest at the anterior teeth; z is linear in between.
  double darkest_set_mean() const;
  double brightest_set_mean() const;

  // Fills sets[k].first_image from the part sizes (manifest order).
  void assign_first_images();
};

// The writer's file names: "c007/peak-02.png" for combination 7.
std::string tongue_default_file(int combination, TonguePart part, int k);

// Validates a manifest's text alone (no file system access, no images: the
// file entries are checked lexically: relative, inside the directory, listed
// once), so a packed database can reuse it. `manifest_path` only names the
// file in messages. Problems are "FILE: FIELD: what was expected"; in
// kThrowFirst mode the first one throws InputError. Returns the sets found
// (those with a known name, each once), first_image assigned, rgba empty,
// dir = the manifest's parent directory.
TongueDb parse_tongue_manifest(const std::string& json_text, const std::filesystem::path& manifest_path,
                               Problems& p);

// Loads a database directory; throws InputError naming the file and field
// on the first problem (see check_tongue_db for the list). Requires all 149
// combinations. Images are decoded on a few threads.
TongueDb load_tongue_db(const std::filesystem::path& dir);

// Reports every problem of a database directory, continuing after each:
// missing directory or manifest, bad JSON (with the parser's byte position),
// wrong format/version/luma, bad width/height, missing or non-array
// "combinations", unknown or repeated combination names, each missing
// combination, missing or empty parts, file entries that are absolute, leave
// the directory (also through symlinks) or are listed twice, and per image:
// missing, truncated or corrupt, a declared size beyond read_image's limits
// (image bomb), the wrong size, no tongue pixels. Lines are in a stable order
// (manifest problems in manifest order, then image problems in image order).
void check_tongue_db(const std::filesystem::path& dir, Problems& p);

// Writes a database directory: PNG images (each temp-then-rename), the
// manifest last. Validates the in-memory database first (file names, image
// count) and throws InputError on a problem.
void write_tongue_db(const std::filesystem::path& dir, const TongueDb& db);

// A tongue database from a pack (`innermouth db pack`: manifest validated,
// pixels copied out of the mapping) or from a directory or a pack.
TongueDb load_tongue_db_pack(const std::filesystem::path& pack);
TongueDb load_tongue_db_any(const std::filesystem::path& dir_or_pack);

// The file (as the manifest writes it) of image `image` of db.rgba; "" when
// the index is outside the database.
std::string tongue_image_file(const TongueDb& db, int image);

}  // namespace im
