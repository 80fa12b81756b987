#include "pipeline/databases.h"

#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/manifest_util.h"
#include "core/problems.h"
#include "detail/patch_bounds.h"
#include "pack/pack.h"

namespace im {
namespace fs = std::filesystem;

const char* db_kind_name(DbKind k) { return k == DbKind::kMouth ? "mouth database" : "tongue database"; }

namespace {

constexpr const char* kMouthFormat = "innermouth-mouth-db";
constexpr const char* kTongueFormat = "innermouth-tongue-db";

DbKind kind_of_pack(PackKind k) { return k == PackKind::kMouthDb ? DbKind::kMouth : DbKind::kTongue; }

std::string mouth_detail(const MouthDb& db) {
  std::set<std::string> subjects, labels;
  for (const auto& e : db.entries) {
    subjects.insert(e.subject);
    labels.insert(e.label);
  }
  char frame[160];
  std::snprintf(frame, sizeof frame, "; version %d, mouth centre (%g, %g), half width %g px", db.version,
                double(db.frame.centre_x), double(db.frame.centre_y), double(db.frame.half_width));
  return std::to_string(subjects.size()) + " subjects, " + std::to_string(labels.size()) + " labels" + frame;
}

}  // namespace

DbKind detect_db(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    return kind_of_pack(Pack::open_any(path)->kind());
  }
  const std::string text = read_db_manifest(path);  // throws: missing dir or manifest
  const std::string mp = (path / "manifest.json").string();
  nlohmann::json m;
  if (const std::string deep = json_nesting_problem(text); !deep.empty()) throw InputError(where(mp, "", deep));
  try {
    m = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(where(mp, "", "invalid JSON at byte " + std::to_string(e.byte) + ": " + e.what()));
  }
  auto f = m.is_object() ? m.find("format") : m.end();
  if (m.is_object() && f != m.end() && f->is_string()) {
    if (*f == kMouthFormat) return DbKind::kMouth;
    if (*f == kTongueFormat) return DbKind::kTongue;
  }
  throw InputError(where(mp, "format", std::string("expected \"") + kMouthFormat + "\" or \"" + kTongueFormat + "\"" +
                                           (m.is_object() && f != m.end() ? ", got " + f->dump() : ", missing")));
}

DbSummary check_db(const fs::path& path, Problems& p) {
  DbSummary s;
  DbKind kind;
  try {
    kind = detect_db(path);
  } catch (const InputError& e) {
    p.add_line(e.what());
    return s;
  }
  s.kind = kind;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    s.packed = true;
    std::shared_ptr<const Pack> pack;
    try {
      pack = Pack::open_any(path);  // verifies header, sizes and both checksums
    } catch (const InputError& e) {
      p.add_line(e.what());
      return s;
    }
    const PackHeader& h = pack->header();
    s.images = int(h.count);
    s.width = int(h.width);
    s.height = int(h.height);
    const std::string label = path.string() + ": manifest";
    if (kind == DbKind::kMouth) {
      MouthDb db = parse_mouth_manifest(pack->manifest(), label, p);
      const std::string bad = pack->mismatch(size_t(db.count()), db.width, db.height);
      if (!bad.empty()) p.add(path.string(), "header", bad);
      s.detail = mouth_detail(db);
      // The pruned search's bound tables, when packed: their checksum was
      // verified on open; here their content against the images.
      const PackExtra extra = pack->extra();
      if (extra.kind == kPackExtraPatchBounds && bad.empty()) {
        const size_t want = PatchBounds::bytes_for(int(h.width), int(h.height), int(h.count));
        if (extra.version != kPatchBoundsVersion)
          p.add(path.string(), "extra.version",
                "bound tables of layout version " + std::to_string(extra.version) + ", this build reads version " +
                    std::to_string(kPatchBoundsVersion) + " (they are computed at load instead; re-pack to store them)");
        else if (extra.bytes != want)
          p.add(path.string(), "extra.bytes",
                "bound tables of " + std::to_string(extra.bytes) + " bytes, expected " + std::to_string(want));
        else {
          const MouthDbView v{int(h.width), int(h.height), int(h.count), pack->data()};
          const std::string diff =
              PatchBounds::wrap(v.width, v.height, v.count, extra.data, nullptr).verify(v);
          if (!diff.empty()) p.add(path.string(), "extra", "bound tables do not match the images: " + diff);
        }
        char mb[64];
        std::snprintf(mb, sizeof mb, "; bound tables %.1f MB", double(extra.bytes) / 1e6);
        s.detail += mb;
      }
    } else {
      TongueDb t = parse_tongue_manifest(pack->manifest(), fs::path(label), p);
      const std::string bad = pack->mismatch(size_t(t.image_count()), t.width, t.height);
      if (!bad.empty()) p.add(path.string(), "header", bad);
      s.detail = std::to_string(t.sets.size()) + " combinations";
    }
    return s;
  }
  if (kind == DbKind::kMouth) {
    check_mouth_db(path, p);
    if (p.empty()) {
      Problems none;
      MouthDb db = parse_mouth_manifest(read_db_manifest(path), (path / "manifest.json").string(), none);
      s.images = db.count();
      s.width = db.width;
      s.height = db.height;
      s.detail = mouth_detail(db);
    }
  } else {
    check_tongue_db(path, p);
    if (p.empty()) {
      Problems none;
      TongueDb t = parse_tongue_manifest(read_db_manifest(path), path / "manifest.json", none);
      s.images = t.image_count();
      s.width = t.width;
      s.height = t.height;
      s.detail = std::to_string(t.sets.size()) + " combinations";
    }
  }
  return s;
}

DbSummary pack_db(const fs::path& dir, const fs::path& out) {
  std::error_code ec;
  if (fs::is_regular_file(dir, ec))
    throw InputError(where(dir.string(), "", "is already a pack (expected a database directory to pack)"));
  const DbKind kind = detect_db(dir);
  const std::string manifest = read_db_manifest(dir);
  DbSummary s;
  s.kind = kind;
  if (kind == DbKind::kMouth) {
    MouthDb db = load_mouth_db(dir);
    // With the pruned search's bound tables, so that a pack loads them mapped.
    const PatchBounds b = PatchBounds::compute(view(db));
    PackExtra extra;
    extra.kind = kPackExtraPatchBounds;
    extra.version = kPatchBoundsVersion;
    extra.data = b.blob();
    extra.bytes = b.bytes();
    write_pack(out, PackKind::kMouthDb, manifest, db.width, db.height, db.count(), db.data(), extra);
    s.images = db.count();
    s.width = db.width;
    s.height = db.height;
    s.detail = mouth_detail(db);
  } else {
    TongueDb t = load_tongue_db(dir);
    s.images = t.image_count();
    write_pack(out, PackKind::kTongueDb, manifest, t.width, t.height, s.images, t.rgba.data());
    s.width = t.width;
    s.height = t.height;
    s.detail = std::to_string(t.sets.size()) + " combinations";
  }
  s.packed = true;
  return s;
}

}  // namespace im
