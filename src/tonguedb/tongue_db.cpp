// Tongue set database: manifest parser, loader, checker, writer (see
// tongue_db.h). The path-safety rules and messages follow the mouth
// database's loader (src/mouthdb/mouth_db.cpp); problems go through a
// Problems collector so `db check` can report all of them in one run.
#include "tonguedb/tongue_db.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/manifest_util.h"
#include "core/image.h"
#include "pack/pack.h"
#include "phonetics/combinations.h"

namespace im {
namespace fs = std::filesystem;

namespace {

constexpr TonguePart kParts[3] = {TonguePart::kIn, TonguePart::kPeak, TonguePart::kOut};



std::string set_field(size_t k) { return "combinations[" + std::to_string(k) + "]"; }
std::string part_field(size_t k, TonguePart p) { return set_field(k) + "." + tongue_part_name(p); }
std::string entry_field(size_t k, TonguePart p, size_t j) {
  return part_field(k, p) + "[" + std::to_string(j) + "]";
}


// The lexical rules for a file entry: a non-empty relative path that stays
// inside the directory. Returns what was expected, or "" when it is fine.
std::string lexical_path_problem(const std::string& file) {
  if (file.empty()) return "expected a non-empty relative file name";
  if (file.find('\0') != std::string::npos) return "expected a file name without NUL characters";
  fs::path p(file);
  if (p.is_absolute() || p.has_root_directory() || p.has_root_name())
    return "expected a path relative to the database directory, got absolute " + quote_str(file);
  fs::path norm = p.lexically_normal();
  if (norm.empty() || norm == "." || *norm.begin() == ".." || !norm.has_filename())
    return "expected a file inside the database directory, got " + quote_str(file);
  return {};
}

// Reads "width"/"height"; reports and returns 0 when it is not an integer
// in [kTongueMinSide, kTongueMaxSide].
int read_side(const nlohmann::json& m, const std::string& mp, const char* key, Problems& pr) {
  const std::string expect = "expected an integer from " + std::to_string(kTongueMinSide) + " to " +
                             std::to_string(kTongueMaxSide) + " (pixels)";
  auto it = m.find(key);
  if (it == m.end()) {
    pr.add(mp, key, "missing; " + expect);
    return 0;
  }
  if (!it->is_number_integer()) {
    pr.add(mp, key, expect + ", got " + describe(*it));
    return 0;
  }
  long long v = it->is_number_unsigned()
                    ? (long long)std::min<uint64_t>(it->get<uint64_t>(), uint64_t(std::numeric_limits<long long>::max()))
                    : it->get<long long>();
  if (v < kTongueMinSide || v > kTongueMaxSide) {
    pr.add(mp, key, expect + ", got " + std::to_string(v));
    return 0;
  }
  return int(v);
}

// One file entry of the manifest.
struct Entry {
  std::string file;   // as written
  std::string field;  // "combinations[3].in[1]"
  int set = -1;       // index in the returned db's sets, -1 when its set is not kept
  int image = -1;     // index in the returned db's rgba, -1 when its set is not kept
  bool path_ok = false;  // passed the lexical checks and is not listed twice
};

struct Parsed {
  TongueDb db;
  std::vector<Entry> entries;  // every string entry, manifest order
  bool readable = false;       // the JSON parsed to an object (image checks make sense)
};

Parsed parse_manifest(const std::string& text, const std::string& mp, Problems& pr) {
  Parsed out;
  nlohmann::json m;
  if (!parse_json_object(text, mp, pr, m)) return out;
  out.readable = true;

  check_format_version(m, mp, kTongueDbFormat, {1}, pr);

  auto luma = m.find("luma");
  if (luma != m.end() && (!luma->is_string() || luma->get<std::string>() != "rec601"))
    pr.add(mp, "luma", "expected \"rec601\" (Rec.601 luma, the only one defined), got " + describe(*luma));

  TongueDb& db = out.db;
  db.width = read_side(m, mp, "width", pr);
  db.height = read_side(m, mp, "height", pr);

  auto combos = m.find("combinations");
  if (combos == m.end()) {
    pr.add(mp, "combinations", "missing; expected an array of the 149 combination image sets");
    return out;
  }
  if (!combos->is_array()) {
    pr.add(mp, "combinations", "expected an array of the 149 combination image sets, got " + describe(*combos));
    return out;
  }

  const auto& all = phon::all_combinations();
  std::vector<int> seen_combo(all.size(), -1);            // combination -> first set index in the manifest
  std::map<std::string, std::string> seen_file;          // normalised path -> field of its first listing
  for (size_t k = 0; k < combos->size(); ++k) {
    const nlohmann::json& s = (*combos)[k];
    const std::string sf = set_field(k);
    if (!s.is_object()) {
      pr.add(mp, sf, "expected an object with \"name\", \"in\", \"peak\" and \"out\", got " + describe(s));
      continue;
    }
    TongueDb::Set set;
    bool keep = true;
    auto name = s.find("name");
    if (name == s.end()) {
      pr.add(mp, sf + ".name", "missing; expected a combination name such as \"C(pe)-A(te)-B(ta)\"");
      keep = false;
    } else if (!name->is_string()) {
      pr.add(mp, sf + ".name", "expected a combination name string, got " + describe(*name));
      keep = false;
    } else {
      set.name = name->get<std::string>();
      set.combination = phon::combination_index(set.name);
      if (set.combination < 0) {
        pr.add(mp, sf + ".name",
               "unknown combination " + quote_str(set.name) + " (" + phon::explain_unknown_combination(set.name) +
                   "); expected one of the 149 names of Table 4, patterns joined with \"-\" like \"C(pe)-A(te)-B(ta)\"");
        keep = false;
      } else if (seen_combo[size_t(set.combination)] >= 0) {
        pr.add(mp, sf + ".name",
               quote_str(set.name) + " is listed again (first as " + set_field(size_t(seen_combo[size_t(set.combination)])) +
                   "); expected each combination once");
        keep = false;
      } else {
        seen_combo[size_t(set.combination)] = int(k);
      }
    }
    const size_t entries_begin = out.entries.size();
    for (TonguePart part : kParts) {
      const std::string pf = part_field(k, part);
      const char* what = part == TonguePart::kIn ? "transit in" : part == TonguePart::kPeak ? "peak" : "transit out";
      auto arr = s.find(tongue_part_name(part));
      if (arr == s.end()) {
        pr.add(mp, pf, std::string("missing; expected a non-empty array of image files (") + what + ")");
        keep = false;
        continue;
      }
      if (!arr->is_array()) {
        pr.add(mp, pf, std::string("expected a non-empty array of image files (") + what + "), got " + describe(*arr));
        keep = false;
        continue;
      }
      if (arr->empty()) {
        pr.add(mp, pf, std::string("empty; expected at least one image file (") + what + ")");
        keep = false;
        continue;
      }
      auto& files = part == TonguePart::kIn ? set.in : part == TonguePart::kPeak ? set.peak : set.out;
      for (size_t j = 0; j < arr->size(); ++j) {
        const nlohmann::json& f = (*arr)[j];
        const std::string ef = entry_field(k, part, j);
        if (!f.is_string()) {
          pr.add(mp, ef, "expected a file name string, got " + describe(f));
          keep = false;
          continue;
        }
        Entry e;
        e.file = f.get<std::string>();
        e.field = ef;
        std::string bad = lexical_path_problem(e.file);
        if (!bad.empty()) {
          pr.add(mp, ef, bad);
        } else {
          auto [it, fresh] = seen_file.emplace(fs::path(e.file).lexically_normal().string(), ef);
          if (!fresh)
            pr.add(mp, ef, "expected each image file once, but " + quote_str(e.file) + " is also " + it->second);
          else
            e.path_ok = true;
        }
        files.push_back(e.file);
        out.entries.push_back(std::move(e));
      }
    }
    // Entries of a set that is not kept are still image-checked, but have
    // no place in rgba.
    if (keep) {
      for (size_t e = entries_begin, q = 0; e < out.entries.size(); ++e, ++q) {
        out.entries[e].set = int(db.sets.size());
        out.entries[e].image = int(q);  // position in the set for now
      }
      db.sets.push_back(std::move(set));
    }
  }

  // A complete database has every combination.
  for (size_t c = 0; c < all.size(); ++c)
    if (seen_combo[c] < 0)
      pr.add(mp, "combinations",
             "missing combination " + quote_str(all[c].name) +
                 " (a complete tongue set database has all 149 combinations of Table 4)");

  db.assign_first_images();
  // Turn the positions within the sets into image indices.
  for (Entry& e : out.entries)
    if (e.set >= 0) e.image += db.sets[size_t(e.set)].first_image;
  return out;
}

std::string read_manifest_text(const fs::path& dir, const fs::path& manifest, Problems& pr, bool& ok) {
  const std::string mp = manifest.string();
  ok = false;
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    pr.add(mp, "", "tongue database directory " + quote_str(dir.string()) +
                       " does not exist (expected a directory holding manifest.json)");
    return {};
  }
  if (!fs::is_directory(dir, ec)) {
    pr.add(mp, "", quote_str(dir.string()) + " is not a directory (expected a tongue database directory)");
    return {};
  }
  if (!fs::exists(manifest, ec)) {
    pr.add(mp, "", "no such file (expected the tongue database manifest)");
    return {};
  }
  if (!fs::is_regular_file(manifest, ec)) {
    pr.add(mp, "", "not a regular file (expected the tongue database manifest)");
    return {};
  }
  std::ifstream f(manifest, std::ios::binary);
  if (!f) {
    pr.add(mp, "", "cannot open file for reading");
    return {};
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    pr.add(mp, "", "cannot read file");
    return {};
  }
  ok = true;
  return ss.str();
}


// The directory-level part shared by load and check: resolves every entry
// inside the directory (symlinks included), then reads the images (into
// db.rgba when `keep_pixels`). Problems go to pr.
void check_files(const fs::path& dir, const std::string& mp, Parsed& parsed, Problems& pr, bool keep_pixels) {
  TongueDb& db = parsed.db;
  std::error_code ec;
  fs::path dir_canon = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (ec) {
    pr.add(mp, "", "cannot resolve the database directory: " + one_line(ec.message()));
    return;
  }
  // Paths: resolved inside the directory and listed once after resolution.
  std::vector<fs::path> paths(parsed.entries.size());
  std::vector<char> readable(parsed.entries.size(), 0);
  std::map<std::string, std::string> seen;  // canonical path -> field
  for (size_t e = 0; e < parsed.entries.size(); ++e) {
    const Entry& en = parsed.entries[e];
    if (!en.path_ok) continue;  // already reported
    const fs::path rel = fs::path(en.file).lexically_normal();
    fs::path canon = fs::weakly_canonical(dir_canon / rel, ec);
    if (ec) {
      pr.add(mp, en.field, "cannot resolve " + quote_str(en.file) + ": " + one_line(ec.message()));
      continue;
    }
    if (!path_inside(dir_canon, canon)) {
      pr.add(mp, en.field, "expected a file inside the database directory, but " + quote_str(en.file) +
                               " resolves to " + quote_str(canon.string()) + " (a symbolic link leads outside)");
      continue;
    }
    auto [it, fresh] = seen.emplace(canon.string(), en.field);
    if (!fresh) {
      pr.add(mp, en.field, "expected each image file once, but " + quote_str(en.file) + " is the same file as " +
                               it->second + " (through a symbolic link)");
      continue;
    }
    paths[e] = dir / rel;
    readable[e] = 1;
  }

  const bool size_known = db.width > 0 && db.height > 0;
  const size_t bytes = size_known ? db.image_bytes() : 0;
  auto wrong_size = [&](size_t e, const ImageSize& s) {
    return where(mp, parsed.entries[e].field,
                 "image " + paths[e].string() + " is " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                     ", expected " + std::to_string(db.width) + "x" + std::to_string(db.height) +
                     " (the manifest's width x height)");
  };
  auto unloadable = [&](size_t e, const InputError& ex) {
    return where(mp, parsed.entries[e].field, "cannot load image (" + one_line(ex.what()) + ")");
  };
  if (keep_pixels && !pr.collecting()) {
    // Every header first (a PNG's or JPEG's whole structure: the walk of
    // read_image_size), so a damaged image is refused before the pixels of
    // all of them are allocated.
    const auto head = parallel_errors(parsed.entries.size(), true, [&](size_t e) -> std::string {
      if (!readable[e]) return {};
      try {
        const ImageSize s = read_image_size(paths[e]);
        if (size_known && (s.width != db.width || s.height != db.height)) return wrong_size(e, s);
      } catch (const InputError& ex) {
        return unloadable(e, ex);
      }
      return {};
    });
    for (const std::string& h : head)
      if (!h.empty()) pr.add_line(h);  // throws: not collecting
  }
  if (keep_pixels) {
    const size_t n = size_t(db.image_count());
    try {
      db.rgba.assign(n * bytes, 0);
    } catch (const std::bad_alloc&) {
      pr.add(mp, "combinations", "not enough memory for " + std::to_string(n) + " images of " +
                                     std::to_string(db.width) + "x" + std::to_string(db.height));
      return;
    }
  }
  auto errs = parallel_errors(parsed.entries.size(), !pr.collecting(), [&](size_t e) -> std::string {
    if (!readable[e]) return {};
    const Entry& en = parsed.entries[e];
    Rgba8Image img;
    std::string wrong;  // a wrong size, seen in the header: refused before decoding
    try {
      img = read_image(paths[e], [&](const ImageSize& s) {
        if (size_known && (s.width != db.width || s.height != db.height)) wrong = wrong_size(e, s);
        return wrong.empty();
      });
    } catch (const InputError& ex) {
      return unloadable(e, ex);
    }
    if (!wrong.empty()) return wrong;
    bool tongue = false;
    for (size_t i = 3; i < img.px.size(); i += 4)
      if (img.px[i] >= kTongueAlphaMin) {
        tongue = true;
        break;
      }
    if (!tongue)
      return where(mp, en.field,
                   "image " + paths[e].string() +
                       " has no tongue pixels (expected some pixels with alpha > 127: the tongue is separated by "
                       "alpha)");
    if (keep_pixels && size_known && en.image >= 0)
      std::copy(img.px.begin(), img.px.end(), db.rgba.begin() + std::ptrdiff_t(size_t(en.image) * bytes));
    return {};
  });
  for (size_t e = 0; e < errs.size(); ++e) {
    if (errs[e].empty()) continue;
    // Errors from outside read_image (bad_alloc, ...) come without a location.
    if (errs[e].rfind(mp, 0) != 0) errs[e] = where(mp, parsed.entries[e].field, errs[e]);
    pr.add_line(errs[e]);
  }
}

}  // namespace

const char* tongue_part_name(TonguePart p) {
  return p == TonguePart::kIn ? "in" : p == TonguePart::kPeak ? "peak" : "out";
}

TongueImageStats tongue_image_stats(const uint8_t* rgba, int width, int height) {
  TongueImageStats s;
  double sum = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const uint8_t* p = rgba + (size_t(y) * size_t(width) + size_t(x)) * 4;
      if (p[3] < kTongueAlphaMin) continue;
      const double l = luma601(p);
      sum += l;
      if (s.pixels == 0 || l > s.max_luma) {
        s.max_luma = l;
        s.bx = x;
        s.by = y;
      }
      ++s.pixels;
    }
  if (s.pixels) s.mean_luma = sum / s.pixels;
  return s;
}

int TongueDb::image_count() const {
  int n = 0;
  for (const Set& s : sets) n += s.count();
  return n;
}

const TongueDb::Set* TongueDb::find(int combination) const {
  for (const Set& s : sets)
    if (s.combination == combination) return &s;
  return nullptr;
}
const TongueDb::Set* TongueDb::find(const std::string& name) const {
  for (const Set& s : sets)
    if (s.name == name) return &s;
  return nullptr;
}

double TongueDb::part_mean_luma(const Set& s, TonguePart p) const {
  const int n = int(s.part(p).size());
  if (n == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += image_mean_luma(s.part_first(p) + i);
  return sum / n;
}

double TongueDb::set_mean_luma(const Set& s) const {
  if (s.count() == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < s.count(); ++i) sum += image_mean_luma(s.first_image + i);
  return sum / s.count();
}

double TongueDb::darkest_set_mean() const {
  double v = std::numeric_limits<double>::infinity();
  const int n = image_count();
  for (int i = 0; i < n; ++i) {
    TongueImageStats st = stats(i);
    if (st.pixels) v = std::min(v, st.mean_luma);
  }
  return n ? v : 0.0;
}
double TongueDb::brightest_set_mean() const {
  double v = -std::numeric_limits<double>::infinity();
  const int n = image_count();
  for (int i = 0; i < n; ++i) {
    TongueImageStats st = stats(i);
    if (st.pixels) v = std::max(v, st.mean_luma);
  }
  return n ? v : 0.0;
}

void TongueDb::assign_first_images() {
  int k = 0;
  for (Set& s : sets) {
    s.first_image = k;
    k += s.count();
  }
}

std::string tongue_default_file(int combination, TonguePart part, int k) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "c%03d/%s-%02d.png", combination, tongue_part_name(part), k);
  return buf;
}

TongueDb parse_tongue_manifest(const std::string& json_text, const fs::path& manifest_path, Problems& p) {
  Parsed r = parse_manifest(json_text, manifest_path.string(), p);
  r.db.dir = manifest_path.parent_path();
  return std::move(r.db);
}

TongueDb load_tongue_db(const fs::path& dir) {
  Problems pr(Problems::Mode::kThrowFirst);
  const fs::path manifest = dir / "manifest.json";
  const std::string mp = manifest.string();
  bool ok = false;
  const std::string text = read_manifest_text(dir, manifest, pr, ok);
  Parsed parsed = parse_manifest(text, mp, pr);
  parsed.db.dir = dir;
  check_files(dir, mp, parsed, pr, true);
  return std::move(parsed.db);
}

void check_tongue_db(const fs::path& dir, Problems& pr) {
  const fs::path manifest = dir / "manifest.json";
  const std::string mp = manifest.string();
  bool ok = false;
  const std::string text = read_manifest_text(dir, manifest, pr, ok);
  if (!ok) return;
  Parsed parsed = parse_manifest(text, mp, pr);
  if (!parsed.readable) return;
  check_files(dir, mp, parsed, pr, false);
}

void write_tongue_db(const fs::path& dir, const TongueDb& db) {
  const fs::path manifest = dir / "manifest.json";
  const std::string mp = manifest.string();
  if (db.width < kTongueMinSide || db.height < kTongueMinSide || db.width > kTongueMaxSide ||
      db.height > kTongueMaxSide)
    throw InputError(where(mp, "width", "cannot write a database of " + std::to_string(db.width) + "x" +
                                            std::to_string(db.height) + " images (expected sides " +
                                            std::to_string(kTongueMinSide) + ".." +
                                            std::to_string(kTongueMaxSide) + ")"));
  const auto& all = phon::all_combinations();
  std::vector<char> seen_combo(all.size(), 0);
  std::map<std::string, std::string> seen_file;
  struct Job {
    fs::path path;
    int image;
  };
  std::vector<Job> jobs;
  int next_image = 0;
  for (size_t k = 0; k < db.sets.size(); ++k) {
    const TongueDb::Set& s = db.sets[k];
    const std::string sf = set_field(k);
    if (s.combination < 0 || s.combination >= int(all.size()) || all[size_t(s.combination)].name != s.name)
      throw InputError(where(mp, sf + ".name", "cannot write set " + quote_str(s.name) + " of combination " +
                                                   std::to_string(s.combination) +
                                                   ": expected a Table 4 name matching its index"));
    if (seen_combo[size_t(s.combination)])
      throw InputError(where(mp, sf + ".name", "cannot write " + quote_str(s.name) + " twice"));
    seen_combo[size_t(s.combination)] = 1;
    if (s.first_image != next_image)
      throw InputError(where(mp, sf, "first_image is " + std::to_string(s.first_image) + ", expected " +
                                         std::to_string(next_image) + " (images in set order)"));
    for (TonguePart part : kParts) {
      const auto& files = s.part(part);
      if (files.empty()) throw InputError(where(mp, part_field(k, part), "cannot write an empty part"));
      for (size_t j = 0; j < files.size(); ++j) {
        const std::string ef = entry_field(k, part, j);
        std::string bad = lexical_path_problem(files[j]);
        if (!bad.empty()) throw InputError(where(mp, ef, bad));
        const fs::path rel = fs::path(files[j]).lexically_normal();
        auto [it, fresh] = seen_file.emplace(rel.string(), ef);
        if (!fresh)
          throw InputError(where(mp, ef, "cannot write " + quote_str(files[j]) + " twice (also " + it->second + ")"));
        jobs.push_back({dir / rel, next_image++});
      }
    }
  }
  if (db.rgba.size() != size_t(next_image) * db.image_bytes())
    throw InputError(where(mp, "combinations", "in-memory database holds " + std::to_string(db.rgba.size()) +
                                                   " bytes, expected " +
                                                   std::to_string(size_t(next_image) * db.image_bytes())));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError(where(dir.string(), "", "cannot create the database directory: " + one_line(ec.message())));
  for (const Job& j : jobs) {
    const fs::path parent = j.path.parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec)) {
      fs::create_directories(parent, ec);
      if (ec) throw InputError(where(parent.string(), "", "cannot create directory: " + one_line(ec.message())));
    }
  }
  const size_t bytes = db.image_bytes();
  auto errs = parallel_errors(jobs.size(), true, [&](size_t k) -> std::string {
    Rgba8Image img(db.width, db.height);
    const uint8_t* src = db.image(jobs[k].image);
    std::copy(src, src + bytes, img.px.begin());
    write_image_atomic(jobs[k].path, img);
    return {};
  });
  for (const std::string& e : errs)
    if (!e.empty()) throw InputError(e);

  // The manifest goes last, so an interrupted write never leaves a manifest
  // that points at missing images. One line per set keeps it readable.
  std::string text;
  try {
    std::ostringstream o;
    o << "{\n  \"format\": \"" << kTongueDbFormat << "\",\n  \"version\": 1,\n  \"width\": " << db.width
      << ",\n  \"height\": " << db.height << ",\n  \"luma\": \"rec601\",\n  \"combinations\": [";
    for (size_t k = 0; k < db.sets.size(); ++k) {
      const TongueDb::Set& s = db.sets[k];
      nlohmann::ordered_json j;
      j["name"] = s.name;
      for (TonguePart part : kParts) j[tongue_part_name(part)] = s.part(part);
      o << (k ? ",\n    " : "\n    ") << j.dump();
    }
    o << (db.sets.empty() ? "]\n}\n" : "\n  ]\n}\n");
    text = o.str();
  } catch (const nlohmann::json::type_error& e) {  // invalid UTF-8 in a file name
    throw InputError(where(mp, "combinations", "cannot encode the manifest: " + one_line(e.what())));
  }
  write_text_atomic(manifest, text);
}

TongueDb load_tongue_db_pack(const std::filesystem::path& path) {
  auto pack = Pack::open(path, PackKind::kTongueDb);
  Problems p(Problems::Mode::kThrowFirst);
  TongueDb t = parse_tongue_manifest(pack->manifest(), std::filesystem::path(path.string() + ": manifest"), p);
  const std::string bad = pack->mismatch(size_t(t.image_count()), t.width, t.height);
  if (!bad.empty()) throw InputError(where(path.string(), "header", bad));
  t.dir = path;
  t.rgba.assign(pack->data(), pack->data() + pack->header().data_bytes);
  return t;
}

TongueDb load_tongue_db_any(const std::filesystem::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return load_tongue_db_pack(path);
  return load_tongue_db(path);
}

std::string tongue_image_file(const TongueDb& db, int image) {
  for (const TongueDb::Set& s : db.sets) {
    if (image < s.first_image || image >= s.first_image + s.count()) continue;
    int k = image - s.first_image;
    for (TonguePart p : {TonguePart::kIn, TonguePart::kPeak, TonguePart::kOut}) {
      const auto& files = s.part(p);
      if (k < int(files.size())) return files[size_t(k)];
      k -= int(files.size());
    }
  }
  return "";
}

}  // namespace im
