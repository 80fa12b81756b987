// Mouth database loader / writer (method.md, "Mouth database on disk").
#include "mouthdb/mouth_db.h"

#include <algorithm>
#include <cmath>
#include <atomic>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/manifest_util.h"
#include "core/image.h"
#include "core/problems.h"
#include "pack/pack.h"

#include <sys/mman.h>
#include <unistd.h>

namespace im {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "innermouth-mouth-db";
constexpr int kMinSide = 6;       // one patch (method.md: P = 6)
constexpr int kMaxSide = 16384;   // keeps count * W * H * 4 far from overflow





std::string entry_field(size_t k, const char* key) {
  return "images[" + std::to_string(k) + "]." + key;
}

// Reads "width"/"height": a positive integer of at least kMinSide.
int read_side(const nlohmann::json& m, const std::string& mp, const char* key) {
  auto it = m.find(key);
  if (it == m.end()) throw InputError(where(mp, key, "missing; expected a positive integer >= 6"));
  if (!it->is_number_integer())
    throw InputError(where(mp, key, "expected a positive integer >= 6, got " + describe(*it)));
  long long v;
  if (it->is_number_unsigned()) {
    uint64_t u = it->get<uint64_t>();
    v = u > uint64_t(std::numeric_limits<long long>::max()) ? std::numeric_limits<long long>::max()
                                                            : (long long)u;
  } else {
    v = it->get<long long>();
  }
  if (v <= 0) throw InputError(where(mp, key, "expected a positive integer >= 6, got " + std::to_string(v)));
  if (v < kMinSide)
    throw InputError(where(mp, key, "expected at least 6 pixels (one 6x6 patch), got " + std::to_string(v)));
  if (v > kMaxSide)
    throw InputError(where(mp, key, "expected at most " + std::to_string(kMaxSide) + " pixels, got " +
                                        std::to_string(v)));
  return int(v);
}


// Checks that a manifest file entry is a relative path staying inside `dir`;
// returns its canonical location (used to find duplicates).
fs::path check_entry_path(const fs::path& dir_canon, const fs::path& dir, const std::string& file,
                          const std::string& mp, const std::string& field) {
  if (file.empty()) throw InputError(where(mp, field, "expected a non-empty relative file name"));
  if (file.find('\0') != std::string::npos)
    throw InputError(where(mp, field, "expected a file name without NUL characters"));
  fs::path p(file);
  if (p.is_absolute() || p.has_root_directory() || p.has_root_name())
    throw InputError(where(mp, field, "expected a path relative to the database directory, got absolute " +
                                          quote_str(file)));
  fs::path norm = p.lexically_normal();
  if (norm.empty() || norm == "." || *norm.begin() == "..")
    throw InputError(where(mp, field, "expected a file inside the database directory, got " + quote_str(file)));
  std::error_code ec;
  fs::path canon = fs::weakly_canonical(dir / norm, ec);
  if (ec) throw InputError(where(mp, field, "cannot resolve " + quote_str(file) + ": " + one_line(ec.message())));
  if (!path_inside(dir_canon, canon))
    throw InputError(where(mp, field, "expected a file inside the database directory, but " + quote_str(file) +
                                          " resolves to " + quote_str(canon.string())));
  return canon;
}

std::string read_manifest_text(const fs::path& dir, const fs::path& manifest) {
  const std::string mp = manifest.string();
  std::error_code ec;
  if (!fs::exists(dir, ec))
    throw InputError(where(mp, "", "database directory " + quote_str(dir.string()) +
                                       " does not exist (expected a directory holding manifest.json)"));
  if (!fs::is_directory(dir, ec))
    throw InputError(where(mp, "", quote_str(dir.string()) +
                                       " is not a directory (expected a database directory)"));
  if (!fs::exists(manifest, ec)) throw InputError(where(mp, "", "no such file (expected the database manifest)"));
  if (!fs::is_regular_file(manifest, ec))
    throw InputError(where(mp, "", "not a regular file (expected the database manifest)"));
  std::ifstream f(manifest, std::ios::binary);
  if (!f) throw InputError(where(mp, "", "cannot open file for reading"));
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw InputError(where(mp, "", "cannot read file"));
  return ss.str();
}

// The lowest failing index and its message ({n, ""} when none failed),
// independent of the scheduling.
template <class Job>
std::pair<size_t, std::string> parallel_for_first_error(size_t n, Job job) {
  const std::vector<std::string> err = parallel_errors(n, true, job);
  for (size_t i = 0; i < n; ++i)
    if (!err[i].empty()) return {i, err[i]};
  return {n, std::string()};
}

}  // namespace

namespace {

// The frame's rules, for the reader and the writer: the centre inside the
// images, the half width positive and at most their width (a side <= 0 is
// not known yet and not checked).
bool centre_fits(double x, double y, int width, int height) {
  return std::isfinite(x) && std::isfinite(y) && x >= 0 && y >= 0 && (width <= 0 || x <= width) &&
         (height <= 0 || y <= height);
}
bool half_width_fits(double w, int width) { return std::isfinite(w) && w > 0 && (width <= 0 || w <= width); }

// Reads version 2's "frame" (docs/formats.md): {"mouth_centre": [x, y],
// "mouth_half_width": w, "measured": "..."} in pixels of the images; the
// centre inside the image, the half width positive and at most the width.
// Every problem goes to `p`; returns false when any was found.
bool read_frame(const nlohmann::json& m, const std::string& mp, MouthDb& db, Problems& p) {
  auto fr = m.find("frame");
  if (fr == m.end()) {
    p.add(mp, "frame", "missing; version 2 expects {\"mouth_centre\": [x, y], \"mouth_half_width\": w}");
    return false;
  }
  if (!fr->is_object()) {
    p.add(mp, "frame", "expected an object {\"mouth_centre\": [x, y], \"mouth_half_width\": w}, got " +
                           describe(*fr));
    return false;
  }
  bool ok = true;
  auto c = fr->find("mouth_centre");
  if (c == fr->end()) {
    p.add(mp, "frame.mouth_centre", "missing; expected [x, y] in pixels of the images");
    ok = false;
  } else if (!c->is_array() || c->size() != 2 || !(*c)[0].is_number() || !(*c)[1].is_number()) {
    p.add(mp, "frame.mouth_centre", "expected [x, y], two numbers in pixels of the images, got " + describe(*c));
    ok = false;
  } else {
    const double x = (*c)[0].get<double>(), y = (*c)[1].get<double>();
    if (!centre_fits(x, y, db.width, db.height)) {
      p.add(mp, "frame.mouth_centre",
            "expected a point inside the " + std::to_string(db.width) + "x" + std::to_string(db.height) +
                " images, got " + describe(*c));
      ok = false;
    } else {
      db.frame.centre_x = float(x);
      db.frame.centre_y = float(y);
    }
  }
  auto w = fr->find("mouth_half_width");
  if (w == fr->end()) {
    p.add(mp, "frame.mouth_half_width", "missing; expected the rest mouth's half width in pixels");
    ok = false;
  } else if (!w->is_number() || !half_width_fits(w->get<double>(), db.width)) {
    p.add(mp, "frame.mouth_half_width",
          "expected a positive number of pixels, at most the image width " + std::to_string(db.width) + ", got " +
              describe(*w));
    ok = false;
  } else {
    db.frame.half_width = float(w->get<double>());
  }
  auto how = fr->find("measured");
  if (how != fr->end()) {
    if (how->is_string())
      db.frame.measured = how->get<std::string>();
    else {
      p.add(mp, "frame.measured", "expected a string saying how the frame was measured, got " + describe(*how));
      ok = false;
    }
  }
  return ok;
}

// Parses and validates the manifest text. Entry-level problems (a bad file
// name, a duplicate) are reported and the entry is skipped, so `db check`
// sees all of them; a problem that makes the rest meaningless (bad JSON, no
// "images") ends the parse. Returns false when the manifest is unusable.
// `dir` empty: the manifest came from a pack, whose images are not files, so
// paths are checked for form only.
bool parse_manifest(const std::string& text, const std::string& mp, const fs::path& dir, Problems& p, MouthDb& db,
                    std::vector<fs::path>* paths, std::vector<size_t>* entry_index) {
  nlohmann::json m;
  if (!parse_json_object(text, mp, p, m)) return false;
  bool ok = true;
  db.version = check_format_version(m, mp, kFormat, {1, 2}, p);
  if (db.version == 0) ok = false;
  for (const char* key : {"width", "height"}) {
    try {
      (std::string(key) == "width" ? db.width : db.height) = read_side(m, mp, key);
    } catch (const InputError& e) {
      p.add_line(e.what());
      ok = false;
    }
  }

  if (db.version >= 2 && !read_frame(m, mp, db, p)) ok = false;

  auto imgs = m.find("images");
  if (imgs == m.end()) {
    p.add(mp, "images", "missing; expected a non-empty array of images");
    return false;
  }
  if (!imgs->is_array()) {
    p.add(mp, "images", "expected an array of images, got " + describe(*imgs));
    return false;
  }
  if (imgs->empty()) {
    p.add(mp, "images", "zero images; expected at least one");
    return false;
  }

  fs::path dir_canon;
  if (!dir.empty()) {
    std::error_code ec;
    dir_canon = fs::weakly_canonical(fs::absolute(dir, ec), ec);
    if (ec) {
      p.add(mp, "", "cannot resolve the database directory: " + one_line(ec.message()));
      return false;
    }
  }

  std::map<std::string, size_t> seen;  // canonical path -> first entry index
  db.entries.reserve(imgs->size());
  for (size_t k = 0; k < imgs->size(); ++k) {
    const nlohmann::json& e = (*imgs)[k];
    const std::string base = "images[" + std::to_string(k) + "]";
    if (!e.is_object()) {
      p.add(mp, base, "expected an object with a \"file\" string, got " + describe(e));
      ok = false;
      continue;
    }
    MouthDbEntry ent;
    auto f = e.find("file");
    if (f == e.end()) {
      p.add(mp, entry_field(k, "file"), "missing; expected a file name string");
      ok = false;
      continue;
    }
    if (!f->is_string()) {
      p.add(mp, entry_field(k, "file"), "expected a file name string, got " + describe(*f));
      ok = false;
      continue;
    }
    ent.file = f->get<std::string>();
    bool entry_ok = true;
    for (const char* key : {"subject", "label"}) {
      auto s = e.find(key);
      if (s == e.end()) continue;
      if (!s->is_string()) {
        p.add(mp, entry_field(k, key), "expected a string, got " + describe(*s));
        entry_ok = false;
        continue;
      }
      (std::string(key) == "subject" ? ent.subject : ent.label) = s->get<std::string>();
    }
    std::string key_for_dup;
    try {
      if (dir.empty()) {
        // Packed: the same rules of form, against a notional root.
        check_entry_path(fs::path("/"), fs::path("/"), ent.file, mp, entry_field(k, "file"));
        key_for_dup = fs::path(ent.file).lexically_normal().string();
      } else {
        key_for_dup = check_entry_path(dir_canon, dir, ent.file, mp, entry_field(k, "file")).string();
      }
    } catch (const InputError& ex) {
      p.add_line(ex.what());
      ok = false;
      continue;
    }
    auto [it, fresh] = seen.emplace(key_for_dup, k);
    if (!fresh) {
      p.add(mp, entry_field(k, "file"), "expected each image once, but " + quote_str(ent.file) +
                                            " is also images[" + std::to_string(it->second) + "].file");
      ok = false;
      continue;
    }
    if (!entry_ok) {
      ok = false;
      continue;
    }
    if (paths) paths->push_back(dir / fs::path(ent.file).lexically_normal());
    if (entry_index) entry_index->push_back(k);
    db.entries.push_back(std::move(ent));
  }
  return ok;
}

// Loads (into db.rgba when `store`) or only checks every image file, on a
// few threads. Every problem goes to `p`, in entry order.
void load_images(const std::string& mp, Problems& p, MouthDb& db, const std::vector<fs::path>& paths,
                 const std::vector<size_t>& entry_index, bool store) {
  const size_t n = paths.size();
  const size_t bytes = db.image_bytes();
  const bool sized = db.width > 0 && db.height > 0;
  auto wrong_size = [&](size_t k, const ImageSize& s) {
    return where(mp, entry_field(entry_index[k], "file"),
                 "image " + paths[k].string() + " has the wrong size: expected " + std::to_string(db.width) + "x" +
                     std::to_string(db.height) + ", got " + std::to_string(s.width) + "x" + std::to_string(s.height));
  };
  auto unloadable = [&](size_t k, const InputError& e) {
    return where(mp, entry_field(entry_index[k], "file"), "cannot load image (" + one_line(e.what()) + ")");
  };
  if (store && !p.collecting()) {
    // Every header first (for a PNG or JPEG its whole structure: the walk
    // of read_image_size), so a damaged image is refused before the pixels
    // of all of them are allocated.
    const std::vector<std::string> head = parallel_errors(n, true, [&](size_t k) -> std::string {
      try {
        const ImageSize s = read_image_size(paths[k]);
        if (sized && (s.width != db.width || s.height != db.height)) return wrong_size(k, s);
      } catch (const InputError& e) {
        return unloadable(k, e);
      }
      return {};
    });
    for (size_t k = 0; k < n; ++k)
      if (!head[k].empty()) p.add_line(head[k]);  // throws: not collecting
  }
  if (store) {
    try {
      db.rgba.assign(n * bytes, 0);
    } catch (const std::bad_alloc&) {
      p.add(mp, "images", "not enough memory for " + std::to_string(n) + " images of " + std::to_string(db.width) +
                              "x" + std::to_string(db.height));
      return;
    }
  }
  auto job = [&](size_t k) -> std::string {
    const size_t ek = entry_index[k];
    Rgba8Image img;
    std::string wrong;  // a wrong size, seen in the header: refused before decoding
    try {
      img = read_image(paths[k], [&](const ImageSize& s) {
        if (sized && (s.width != db.width || s.height != db.height)) wrong = wrong_size(k, s);
        return wrong.empty();
      });
    } catch (const InputError& e) {
      return unloadable(k, e);
    }
    if (!wrong.empty()) return wrong;
    if (store) std::copy(img.px.begin(), img.px.end(), db.rgba.begin() + std::ptrdiff_t(k * bytes));
    return {};
  };
  // Loading stops at the lowest failing image (the first add_line throws);
  // checking looks at every image. Either way problems come in entry order.
  const std::vector<std::string> errs = parallel_errors(n, !p.collecting(), job);
  for (size_t k = 0; k < n; ++k) {
    if (errs[k].empty()) continue;
    // Errors from outside read_image (e.g. bad_alloc) come without a location.
    p.add_line(errs[k].rfind(mp, 0) == 0 ? errs[k] : where(mp, entry_field(entry_index[k], "file"), errs[k]));
  }
}

}  // namespace

namespace {

// A database directory's manifest, read and validated (first problem
// thrown), with its images' paths in entry order.
struct DirManifest {
  std::string mp;  // the manifest's path, for messages
  MouthDb db;      // no pixels yet
  std::vector<fs::path> paths;
  std::vector<size_t> index;
};
DirManifest read_dir_manifest(const fs::path& path, Problems& p) {
  DirManifest m;
  const fs::path manifest = path / "manifest.json";
  m.mp = manifest.string();
  const std::string text = read_manifest_text(path, manifest);
  m.db.dir = path;
  parse_manifest(text, m.mp, path, p, m.db, &m.paths, &m.index);
  return m;
}

}  // namespace

MouthDb load_mouth_db(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return load_mouth_db_pack(path);
  Problems p(Problems::Mode::kThrowFirst);
  DirManifest m = read_dir_manifest(path, p);
  load_images(m.mp, p, m.db, m.paths, m.index, true);
  return std::move(m.db);
}

MouthDb stream_mouth_db(const fs::path& path, int batch,
                        const std::function<void(int first, const MouthDbView& images)>& sink) {
  batch = std::max(1, batch);
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    MouthDb db = load_mouth_db_pack(path);
    const size_t bytes = db.image_bytes();
    const uintptr_t page = uintptr_t(::sysconf(_SC_PAGESIZE));
    for (int first = 0; first < db.count(); first += batch) {
      const int n = std::min(batch, db.count() - first);
      const uint8_t* at = db.image(first);
      sink(first, MouthDbView{db.width, db.height, n, at});
      // Handed over: drop these pages from memory (a private read-only file
      // mapping: they would be read again from the file if touched).
      const uintptr_t a = uintptr_t(at) & ~(page - 1), b = uintptr_t(at + size_t(n) * bytes) & ~(page - 1);
      if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_DONTNEED);
    }
    db.mapped = nullptr;
    // The pack stays mapped only for its bound tables (the images' pages were
    // dropped above): db.bounds points into it.
    if (db.bounds == nullptr) db.mapping.reset();
    return db;
  }
  Problems p(Problems::Mode::kThrowFirst);
  DirManifest m = read_dir_manifest(path, p);
  const std::string& mp = m.mp;
  MouthDb& db = m.db;
  const std::vector<fs::path>& paths = m.paths;
  const std::vector<size_t>& index = m.index;
  MouthDb part;
  part.width = db.width;
  part.height = db.height;
  for (size_t first = 0; first < paths.size(); first += size_t(batch)) {
    const size_t n = std::min(size_t(batch), paths.size() - first);
    const std::vector<fs::path> ps(paths.begin() + std::ptrdiff_t(first), paths.begin() + std::ptrdiff_t(first + n));
    const std::vector<size_t> is(index.begin() + std::ptrdiff_t(first), index.begin() + std::ptrdiff_t(first + n));
    load_images(mp, p, part, ps, is, true);
    sink(int(first), MouthDbView{db.width, db.height, int(n), part.rgba.data()});
  }
  return std::move(db);
}

void check_mouth_db(const fs::path& dir, Problems& p) {
  const fs::path manifest = dir / "manifest.json";
  const std::string mp = manifest.string();
  std::string text;
  try {
    text = read_manifest_text(dir, manifest);
  } catch (const InputError& e) {
    p.add_line(e.what());
    return;
  }
  MouthDb db;
  db.dir = dir;
  std::vector<fs::path> paths;
  std::vector<size_t> index;
  parse_manifest(text, mp, dir, p, db, &paths, &index);
  load_images(mp, p, db, paths, index, false);
}

MouthDb parse_mouth_manifest(const std::string& text, const std::string& label, Problems& p) {
  MouthDb db;
  parse_manifest(text, label, fs::path(), p, db, nullptr, nullptr);
  return db;
}

void write_mouth_db(const fs::path& dir, const MouthDb& db) {
  const fs::path manifest = dir / "manifest.json";
  const std::string mp = manifest.string();
  if (db.width < kMinSide || db.height < kMinSide || db.width > kMaxSide || db.height > kMaxSide)
    throw InputError(where(mp, "width", "cannot write a database of " + std::to_string(db.width) + "x" +
                                            std::to_string(db.height) + " images (expected sides 6.." +
                                            std::to_string(kMaxSide) + ")"));
  if (db.entries.empty()) throw InputError(where(mp, "images", "cannot write a database of zero images"));
  {
    const MouthFrame& f = db.frame;
    if (!centre_fits(f.centre_x, f.centre_y, db.width, db.height))
      throw InputError(where(mp, "frame.mouth_centre",
                             "cannot write a mouth centre outside the " + std::to_string(db.width) + "x" +
                                 std::to_string(db.height) + " images"));
    if (!half_width_fits(f.half_width, db.width))
      throw InputError(where(mp, "frame.mouth_half_width",
                             "cannot write a half width outside (0, " + std::to_string(db.width) + "] pixels"));
  }
  if (db.rgba.size() != db.entries.size() * db.image_bytes())
    throw InputError(where(mp, "images", "in-memory database holds " + std::to_string(db.rgba.size()) +
                                             " bytes, expected " +
                                             std::to_string(db.entries.size() * db.image_bytes())));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError(where(dir.string(), "", "cannot create the database directory: " + one_line(ec.message())));
  fs::path dir_canon = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (ec) throw InputError(where(dir.string(), "", "cannot resolve the database directory: " + one_line(ec.message())));

  std::map<std::string, size_t> seen;
  std::vector<fs::path> paths;
  for (size_t k = 0; k < db.entries.size(); ++k) {
    fs::path canon = check_entry_path(dir_canon, dir, db.entries[k].file, mp, entry_field(k, "file"));
    auto [it, fresh] = seen.emplace(canon.string(), k);
    if (!fresh)
      throw InputError(where(mp, entry_field(k, "file"), "expected each image once, but " +
                                                           quote_str(db.entries[k].file) + " is also images[" +
                                                           std::to_string(it->second) + "].file"));
    fs::path p = dir / fs::path(db.entries[k].file).lexically_normal();
    if (p.has_parent_path() && p.parent_path() != dir) {
      fs::create_directories(p.parent_path(), ec);
      if (ec) throw InputError(where(p.parent_path().string(), "", "cannot create directory: " + one_line(ec.message())));
    }
    paths.push_back(std::move(p));
  }

  const size_t bytes = db.image_bytes();
  auto [bad, msg] = parallel_for_first_error(db.entries.size(), [&](size_t k) -> std::string {
    Rgba8Image img(db.width, db.height);
    std::copy(db.rgba.begin() + std::ptrdiff_t(k * bytes), db.rgba.begin() + std::ptrdiff_t((k + 1) * bytes),
              img.px.begin());
    write_image_atomic(paths[k], img);
    return {};
  });
  if (bad < db.entries.size()) throw InputError(msg);

  // The manifest goes last, so an interrupted write never leaves a manifest
  // that points at missing images.
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = kMouthDbVersion;
  j["width"] = db.width;
  j["height"] = db.height;
  j["frame"] = {{"mouth_centre", {db.frame.centre_x, db.frame.centre_y}},
                {"mouth_half_width", db.frame.half_width},
                {"measured", db.frame.measured}};
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const auto& e : db.entries) {
    nlohmann::ordered_json o;
    o["file"] = e.file;
    o["subject"] = e.subject;
    o["label"] = e.label;
    arr.push_back(std::move(o));
  }
  j["images"] = std::move(arr);
  std::string text;
  try {
    text = j.dump(2) + "\n";
  } catch (const nlohmann::json::type_error& e) {  // invalid UTF-8 in a name
    throw InputError(where(mp, "images", "cannot encode the manifest: " + one_line(e.what())));
  }
  write_text_atomic(manifest, text);
}

}  // namespace im

namespace im {

std::string read_db_manifest(const std::filesystem::path& dir) { return read_manifest_text(dir, dir / "manifest.json"); }

MouthDb load_mouth_db_pack(const std::filesystem::path& path) {
  auto pack = Pack::open(path, PackKind::kMouthDb);
  const std::string label = path.string() + ": manifest";
  Problems p(Problems::Mode::kThrowFirst);
  MouthDb db = parse_mouth_manifest(pack->manifest(), label, p);
  const std::string bad = pack->mismatch(size_t(db.count()), db.width, db.height);
  if (!bad.empty()) throw InputError(where(path.string(), "header", bad));
  db.dir = path;
  db.mapped = pack->data();
  const PackExtra extra = pack->extra();
  if (extra.kind == kPackExtraPatchBounds) {
    db.bounds = extra.data;
    db.bounds_bytes = size_t(extra.bytes);
    db.bounds_version = extra.version;
  }
  db.mapping = pack;
  return db;
}

MouthDb load_mouth_db_manifest(const std::filesystem::path& path) {
  std::error_code ec;
  Problems p(Problems::Mode::kThrowFirst);
  if (fs::is_regular_file(path, ec)) {
    MouthDb db = parse_mouth_manifest(Pack::open(path, PackKind::kMouthDb)->manifest(), path.string() + ": manifest", p);
    db.dir = path;
    return db;
  }
  const fs::path manifest = path / "manifest.json";
  MouthDb db = parse_mouth_manifest(read_manifest_text(path, manifest), manifest.string(), p);
  db.dir = path;
  return db;
}

}  // namespace im
