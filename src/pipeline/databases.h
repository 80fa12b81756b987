// Both databases (mouth, tongue) behind one front door, for `innermouth db
// check|pack` and for loaders that accept either a directory or a pack.
#pragma once
#include <filesystem>
#include <string>

#include "mouthdb/mouth_db.h"
#include "tonguedb/tongue_db.h"

namespace im {

class Problems;

enum class DbKind { kMouth, kTongue };
const char* db_kind_name(DbKind k);

struct DbSummary {
  DbKind kind = DbKind::kMouth;
  bool packed = false;
  int images = 0, width = 0, height = 0;
  std::string detail;  // e.g. "7 subjects, 11 labels" or "149 combinations"
};

// What a path holds: a directory whose manifest.json names its "format", or
// a pack file. InputError (one line, file and field named) when neither.
DbKind detect_db(const std::filesystem::path& path);

// Checks a database directory or pack; every problem goes to `p` (collect
// mode reports them all). The summary is filled as far as it could be read.
DbSummary check_db(const std::filesystem::path& path, Problems& p);

// Loads a database directory (InputError on the first problem) and writes it
// as a pack (temp-then-rename). Returns what was packed.
DbSummary pack_db(const std::filesystem::path& dir, const std::filesystem::path& out);

}  // namespace im
