// Tests of the 149 phoneme combinations (src/phonetics/combinations.h), the
// synthetic tongue set database (src/synth/tongue_images.h) and its on-disk
// format, loader and checker (src/tonguedb/tongue_db.h).
#include <gtest/gtest.h>

#include "test_support.h"

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <unistd.h>

#include "core/error.h"
#include "core/image.h"
#include "core/problems.h"
#include "phonetics/combinations.h"
#include "synth/speaker.h"
#include "synth/tongue_images.h"
#include "tonguedb/tongue_db.h"

namespace fs = std::filesystem;
using nlohmann::json;
using im::phon::Pattern;
using im::phon::TongueClass;

namespace {

#define THETA "\xce\xb8"

using TempDir = im::test::TempDir;

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}
std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The generated database of seed 7 (built once; ~1 s on 2 threads).
const im::TongueDb& generated() {
  static const im::TongueDb db = im::synth::make_tongue_db(7, im::synth::make_speaker(7), 2);
  return db;
}

// A small complete database: 149 sets of one 16x12 image per part, an
// opaque ellipse of tongue in each.
constexpr int kW = 16, kH = 12;
im::TongueDb make_tiny_db() {
  im::TongueDb db;
  db.width = kW;
  db.height = kH;
  for (const auto& c : im::phon::all_combinations()) {
    im::TongueDb::Set s;
    s.combination = c.index;
    s.name = c.name;
    s.in = {im::tongue_default_file(c.index, im::TonguePart::kIn, 0)};
    s.peak = {im::tongue_default_file(c.index, im::TonguePart::kPeak, 0)};
    s.out = {im::tongue_default_file(c.index, im::TonguePart::kOut, 0)};
    db.sets.push_back(std::move(s));
  }
  db.assign_first_images();
  db.rgba.assign(size_t(db.image_count()) * db.image_bytes(), 0);
  for (int i = 0; i < db.image_count(); ++i) {
    uint8_t* p = db.image(i);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x, p += 4) {
        const double u = (x - 7.5) / 7.0, v = (y - 6.0) / 5.0;
        const bool in = u * u + v * v < 1.0;
        p[0] = uint8_t(120 + (i * 7) % 100);
        p[1] = uint8_t(60 + x * 3);
        p[2] = uint8_t(70 + y * 4);
        p[3] = in ? 255 : 0;
      }
  }
  return db;
}

using im::test::png_declaring;

// Loads and expects an InputError whose one-line message has all `parts`.
void expect_load_error(const fs::path& dir, std::initializer_list<std::string> parts) {
  im::test::expect_input_error([&] { im::load_tongue_db(dir); }, parts, "load_tongue_db(" + dir.string() + ")");
}

std::vector<std::string> check(const fs::path& dir) {
  im::Problems p(im::Problems::Mode::kCollectAll);
  im::check_tongue_db(dir, p);
  return p.lines();
}

// Expects exactly one line of the report to contain all `parts`.
void expect_reported(const std::vector<std::string>& lines, std::initializer_list<std::string> parts) {
  int hits = 0;
  for (const auto& l : lines) {
    bool all = true;
    for (const auto& p : parts) all = all && contains(l, p);
    hits += all ? 1 : 0;
  }
  std::string joined;
  for (const auto& l : lines) joined += "\n  " + l;
  EXPECT_EQ(hits, 1) << "lines with all of the parts (first: '" << *parts.begin() << "'):" << joined;
}

// The tiny database written once; each test gets a hard-linked copy.
const fs::path& tiny_master() {
  static TempDir tmp;
  static const fs::path dir = [] {
    im::write_tongue_db(tmp.path() / "tongue", make_tiny_db());
    return tmp.path() / "tongue";
  }();
  return dir;
}

// A valid tiny database in a temp dir; tests edit its manifest and files
// (through replace(), which never writes into a file shared with the master).
struct TongueDbBad : ::testing::Test {
  TempDir tmp;
  fs::path dir = tmp.path() / "tongue";
  fs::path manifest = dir / "manifest.json";
  void SetUp() override {
    fs::copy(tiny_master(), dir, fs::copy_options::recursive | fs::copy_options::create_hard_links);
  }
  // Writes a file as a new inode.
  static void replace(const fs::path& p, const std::string& text) {
    fs::remove(p);
    write_file(p, text);
  }
  json read() { return json::parse(read_file(manifest)); }
  void edit(const std::function<void(json&)>& f) {
    json j = read();
    f(j);
    replace(manifest, j.dump(1));
  }
  // The manifest index of a combination (the writer keeps all_combinations() order).
  static int at(const std::string& name) { return im::phon::combination_index(name); }
};

}  // namespace

// ---------------------------------------------------------------------------
// The 149 combinations.

TEST(Combination, PatternsAndClasses) {
  int per_class[4] = {0, 0, 0, 0};
  for (int i = 0; i < im::phon::kPatternCount; ++i) {
    const Pattern p = Pattern(i);
    const auto& info = im::phon::pattern_info(p);
    EXPECT_EQ(info.pattern, p);
    EXPECT_EQ(im::phon::parse_pattern(info.name), p) << info.name;
    ++per_class[int(info.cls)];
    EXPECT_EQ(info.name.front(), im::phon::class_letter(info.cls));
    EXPECT_EQ(im::phon::pattern_visible(p), info.cls != TongueClass::D);
  }
  EXPECT_EQ(per_class[0], 5);
  EXPECT_EQ(per_class[1], 4);
  EXPECT_EQ(per_class[2], 4);
  EXPECT_EQ(per_class[3], 1);
  EXPECT_EQ(im::phon::pattern_name(Pattern::kAthe), "A(" THETA "e)");
  EXPECT_EQ(im::phon::pattern_name(Pattern::kBtha), "B(" THETA "a)");
  EXPECT_FALSE(im::phon::parse_pattern("A(the)"));
  EXPECT_FALSE(im::phon::parse_pattern("A(/te/)"));
  EXPECT_TRUE(im::phon::starts_visible(TongueClass::B));
  EXPECT_FALSE(im::phon::starts_visible(TongueClass::C));
  EXPECT_TRUE(im::phon::ends_visible(TongueClass::C));
  EXPECT_FALSE(im::phon::ends_visible(TongueClass::B));
}

TEST(Combination, Count149SplitLikeTable4) {
  const auto& all = im::phon::all_combinations();
  ASSERT_EQ(all.size(), 149u);
  int groups[4] = {0, 0, 0, 0};
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].index, int(i));
    const int g = int(all[i].group);
    ++groups[g];
    EXPECT_GE(int(i), im::phon::kGroupBase[g]);
    EXPECT_LT(int(i), im::phon::kGroupBase[g] + im::phon::kGroupSize[g]);
  }
  EXPECT_EQ(groups[0], 20);   // [C, B|D]
  EXPECT_EQ(groups[1], 100);  // [C, A, B|D]
  EXPECT_EQ(groups[2], 4);    // [D, B]
  EXPECT_EQ(groups[3], 25);   // [D, A, B|D]
}

TEST(Combination, StartInvisibleEndInvisible) {
  for (const auto& c : im::phon::all_combinations()) {
    ASSERT_TRUE(c.patterns.size() == 2 || c.patterns.size() == 3) << c.name;
    const TongueClass first = im::phon::pattern_class(c.patterns.front());
    const TongueClass last = im::phon::pattern_class(c.patterns.back());
    EXPECT_TRUE(first == TongueClass::C || first == TongueClass::D) << c.name;
    EXPECT_TRUE(last == TongueClass::B || last == TongueClass::D) << c.name;
    EXPECT_FALSE(first == TongueClass::D && last == TongueClass::D && c.patterns.size() == 2) << c.name;
    if (c.patterns.size() == 3) {
      EXPECT_EQ(im::phon::pattern_class(c.patterns[1]), TongueClass::A) << c.name;
    }
    EXPECT_TRUE(c.name.front() == 'C' || c.name.front() == 'D') << c.name;
    EXPECT_TRUE(c.name.back() == 'D' || contains(c.name.substr(c.name.rfind('-')), "-B(")) << c.name;
    EXPECT_EQ(c.name, im::phon::join_patterns(c.patterns));
    int visible = 0;
    for (Pattern p : c.patterns) visible += im::phon::pattern_visible(p);
    EXPECT_EQ(c.visible_count(), visible);
  }
}

TEST(Combination, NamesUniqueAndIndexRoundTrip) {
  std::set<std::string> names;
  for (const auto& c : im::phon::all_combinations()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_EQ(im::phon::combination_index(c.name), c.index);
    EXPECT_EQ(im::phon::combination_index(std::span<const Pattern>(c.patterns)), c.index);
    EXPECT_EQ(im::phon::explain_unknown_combination(c.name), "");
  }
  for (const char* bad : {"", "D", "D-D", "C(pe)", "C(pe)-A(xx)-D", "A(te)-D", "C(pe)-C(fe)", "D-A(te)-A(te)-D",
                          "D-A(te)", "d-a(te)-d", "D-A(te)-D ", "D-A(the)-D"})
    EXPECT_EQ(im::phon::combination_index(bad), -1) << bad;
  const Pattern dd[] = {Pattern::kD, Pattern::kD};
  const Pattern aa[] = {Pattern::kD, Pattern::kAte, Pattern::kAte};
  EXPECT_EQ(im::phon::combination_index(std::span<const Pattern>(dd)), -1);
  EXPECT_EQ(im::phon::combination_index(std::span<const Pattern>(aa)), -1);
  EXPECT_TRUE(contains(im::phon::explain_unknown_combination("C(pe)-A(xx)-D"), "\"A(xx)\" is not a pattern"));
  EXPECT_TRUE(contains(im::phon::explain_unknown_combination("A(te)-D"), "first pattern must be C or D"));
  EXPECT_TRUE(contains(im::phon::explain_unknown_combination("D-A(te)-C(pe)"), "last pattern must be B or D"));
  EXPECT_TRUE(contains(im::phon::explain_unknown_combination("D-D"), "D-D"));
}

TEST(Combination, FixedOrder) {
  const auto& all = im::phon::all_combinations();
  EXPECT_EQ(all[0].name, "C(pe)-B(" THETA "a)");
  EXPECT_EQ(all[4].name, "C(pe)-D");
  EXPECT_EQ(all[19].name, "C(he)-D");
  EXPECT_EQ(all[20].name, "C(pe)-A(e)-B(" THETA "a)");
  EXPECT_EQ(all[119].name, "C(he)-A(je)-D");
  EXPECT_EQ(all[120].name, "D-B(" THETA "a)");
  EXPECT_EQ(all[123].name, "D-B(ja)");
  EXPECT_EQ(all[124].name, "D-A(e)-B(" THETA "a)");
  EXPECT_EQ(all[148].name, "D-A(je)-D");
}

TEST(Combination, MethodMdExamplesExist) {
  // method.md's names, the worked example "I take a yellow book and" and
  // "strength" [D, A(/re/), D].
  for (const char* n : {"C(pe)-A(te)-B(ta)", "D-A(je)-D", "D-B(ra)", "C(ke)-D", "D-A(te)-D", "D-A(je)-B(ta)",
                        "D-A(e)-D", "D-A(re)-D", "D-A(" THETA "e)-D", "C(fe)-A(" THETA "e)-B(" THETA "a)"})
    EXPECT_GE(im::phon::combination_index(n), 0) << n;
}

// ---------------------------------------------------------------------------
// The generator.

TEST(TongueImages, StructureAndFrameCounts) {
  const im::TongueDb& db = generated();
  EXPECT_EQ(db.width, im::synth::kTongueWidth);
  EXPECT_EQ(db.height, im::synth::kTongueHeight);
  ASSERT_EQ(db.sets.size(), 149u);
  EXPECT_EQ(db.rgba.size(), size_t(db.image_count()) * db.image_bytes());
  int first = 0;
  for (size_t k = 0; k < db.sets.size(); ++k) {
    const auto& s = db.sets[k];
    const auto& c = im::phon::all_combinations()[k];
    EXPECT_EQ(s.combination, int(k));
    EXPECT_EQ(s.name, c.name);
    EXPECT_EQ(s.first_image, first);
    first += s.count();
    EXPECT_GE(s.in.size(), 3u);
    EXPECT_LE(s.in.size(), 5u);
    EXPECT_GE(s.out.size(), 3u);
    EXPECT_LE(s.out.size(), 5u);
    EXPECT_GE(int(s.peak.size()), 2 * c.visible_count()) << s.name;
    EXPECT_LE(int(s.peak.size()), 4 * c.visible_count()) << s.name;
    EXPECT_EQ(s.in[0], im::tongue_default_file(int(k), im::TonguePart::kIn, 0));
    EXPECT_EQ(s.out.back(), im::tongue_default_file(int(k), im::TonguePart::kOut, int(s.out.size()) - 1));
    EXPECT_EQ(db.find(int(k)), &s);
    EXPECT_EQ(db.find(s.name), &s);
  }
  // Tongue separated: every image has tongue pixels, transparent corners
  // and a soft edge.
  for (int i = 0; i < db.image_count(); ++i) {
    const uint8_t* im = db.image(i);
    const im::TongueImageStats st = db.stats(i);
    ASSERT_GT(st.pixels, 500) << "image " << i;
    ASSERT_EQ(im[3], 0);
    ASSERT_EQ(im[(size_t(db.width) - 1) * 4 + 3], 0);
    int soft = 0;
    for (size_t p = 3; p < db.image_bytes(); p += 4) soft += im[p] > 0 && im[p] < 255;
    ASSERT_GT(soft, 30) << "image " << i;
  }
}

TEST(TongueImages, DeterministicAcrossThreadsOrderAndSeeds) {
  const im::TongueDb& a = generated();  // 2 threads, all sets
  // Every 5th set plus the group ends, on 1 thread and on 2 threads in
  // reverse order: the same bytes as in the full database.
  std::vector<int> pick;
  for (int i = 0; i < 149; i += 5) pick.push_back(i);
  for (int i : {19, 20, 119, 120, 123, 124, 148}) pick.push_back(i);
  int last_done = 0;
  const im::TongueDb b = im::synth::make_tongue_sets(7, im::synth::make_speaker(7), pick, 1, [&](int done, int total) {
    EXPECT_EQ(total, int(pick.size()));
    EXPECT_EQ(done, last_done + 1);
    last_done = done;
  });
  EXPECT_EQ(last_done, int(pick.size()));
  std::vector<int> rev(pick.rbegin(), pick.rend());
  const im::TongueDb c = im::synth::make_tongue_sets(7, im::synth::make_speaker(7), rev, 2);
  ASSERT_EQ(b.sets.size(), pick.size());
  for (size_t k = 0; k < pick.size(); ++k) {
    const auto& full = a.sets[size_t(pick[k])];
    for (const im::TongueDb* d : {&b, &c}) {
      const auto& s = d == &b ? d->sets[k] : d->sets[pick.size() - 1 - k];
      ASSERT_EQ(s.combination, pick[k]);
      EXPECT_EQ(s.in, full.in);
      EXPECT_EQ(s.peak, full.peak);
      EXPECT_EQ(s.out, full.out);
      ASSERT_EQ(s.count(), full.count());
      EXPECT_EQ(std::memcmp(d->image(s.first_image), a.image(full.first_image), a.image_bytes() * size_t(s.count())), 0)
          << s.name;
    }
  }
  // Another seed: other images.
  const im::TongueDb other = im::synth::make_tongue_sets(8, im::synth::make_speaker(7), {pick[3]}, 1);
  const auto& full = a.sets[size_t(pick[3])];
  EXPECT_FALSE(other.sets[0].count() == full.count() &&
               std::memcmp(other.image(0), a.image(full.first_image), a.image_bytes() * size_t(full.count())) == 0);
  EXPECT_THROW(im::synth::make_tongue_sets(7, im::synth::make_speaker(7), {149}, 1), std::out_of_range);
}

namespace {
// Mean tongue-tip height (the brightest pixel's row) over a part.
double part_mean_tip_y(const im::TongueDb& db, const im::TongueDb::Set& s, im::TonguePart p) {
  double sum = 0;
  const int n = int(s.part(p).size());
  for (int i = 0; i < n; ++i) sum += db.stats(s.part_first(p) + i).by;
  return sum / n;
}
const im::TongueDb::Set& set_named(const im::TongueDb& db, const std::string& name) {
  const im::TongueDb::Set* s = db.find(name);
  EXPECT_NE(s, nullptr) << name;
  return *s;
}
}  // namespace

TEST(TongueImages, LuminanceFollowsThePoseRules) {
  const im::TongueDb& db = generated();
  using im::TonguePart;
  // Depth: A(θe) (tip between the teeth) brightest, then A(te), A(e), and
  // A(re) (curled: the underside faces the camera); the invisible ends dark.
  // The peak of D-A(x)-D holds the A pattern's frames only.
  auto peak = [&](const std::string& a) { return db.part_mean_luma(set_named(db, "D-" + a + "-D"), TonguePart::kPeak); };
  EXPECT_GT(peak("A(" THETA "e)"), peak("A(te)") + 8);
  EXPECT_GT(peak("A(te)"), peak("A(e)"));
  EXPECT_GT(peak("A(e)"), peak("A(je)"));
  EXPECT_GT(peak("A(je)"), peak("A(re)"));
  EXPECT_GT(peak("A(re)"), 85);
  // With C before and B after, the brightest peak frame still tells θe from te.
  for (const char* first : {"D", "C(pe)", "C(ke)"})
    for (const char* last : {"D", "B(ta)"}) {
      auto brightest_peak_frame = [&](const std::string& a) {
        const auto& s = set_named(db, std::string(first) + "-" + a + "-" + last);
        double best = 0;
        for (int i = 0; i < int(s.peak.size()); ++i)
          best = std::max(best, db.image_mean_luma(s.part_first(TonguePart::kPeak) + i));
        return best;
      };
      EXPECT_GT(brightest_peak_frame("A(" THETA "e)"), brightest_peak_frame("A(te)") + 8) << first << " " << last;
    }
  const auto& th = set_named(db, "D-A(" THETA "e)-D");
  const auto& te = set_named(db, "D-A(te)-D");
  EXPECT_GT(db.part_mean_luma(th, TonguePart::kPeak), 125);
  EXPECT_GT(db.part_mean_luma(th, TonguePart::kPeak), db.part_mean_luma(te, TonguePart::kPeak) + 8);
  EXPECT_GT(db.part_mean_luma(te, TonguePart::kPeak), 100);
  EXPECT_GT(db.set_mean_luma(th), db.set_mean_luma(te));

  for (const auto& s : db.sets) {
    // The invisible ends are dark; the transits move monotonically.
    const double first = db.image_mean_luma(s.first_image);
    const double last = db.image_mean_luma(s.first_image + s.count() - 1);
    EXPECT_GT(first, 50) << s.name;
    EXPECT_LT(first, 70) << s.name;
    EXPECT_GT(last, 50) << s.name;
    EXPECT_LT(last, 70) << s.name;
    for (size_t i = 1; i < s.in.size(); ++i)
      EXPECT_GT(db.image_mean_luma(s.part_first(TonguePart::kIn) + int(i)),
                db.image_mean_luma(s.part_first(TonguePart::kIn) + int(i) - 1))
          << s.name << " in[" << i << "]";
    for (size_t i = 1; i < s.out.size(); ++i)
      EXPECT_LT(db.image_mean_luma(s.part_first(TonguePart::kOut) + int(i)),
                db.image_mean_luma(s.part_first(TonguePart::kOut) + int(i) - 1))
          << s.name << " out[" << i << "]";
    EXPECT_GT(db.part_mean_luma(s, TonguePart::kPeak), db.part_mean_luma(s, TonguePart::kIn) + 10) << s.name;
    EXPECT_GT(db.part_mean_luma(s, TonguePart::kPeak), db.part_mean_luma(s, TonguePart::kOut) + 10) << s.name;
    // B (1 -> 0) fades: its last peak frame is darker than the first B frame.
    const auto& c = im::phon::all_combinations()[size_t(s.combination)];
    if (im::phon::pattern_class(c.patterns.back()) == TongueClass::B) {
      const int p0 = s.part_first(TonguePart::kPeak), pn = p0 + int(s.peak.size()) - 1;
      EXPECT_LT(db.image_mean_luma(pn), db.image_mean_luma(pn - 1) + 0.01) << s.name;
      EXPECT_LT(db.image_mean_luma(s.part_first(TonguePart::kOut)), db.image_mean_luma(pn)) << s.name;
    }
  }
  // The two ends of the pose rule, like the paper's 54 and 137.
  const double dark = db.darkest_set_mean(), bright = db.brightest_set_mean();
  EXPECT_GT(dark, 50);
  EXPECT_LT(dark, 62);
  EXPECT_GT(bright, 128);
  EXPECT_LT(bright, 140);
  // The brightest frame of the whole database shows the tip between the teeth.
  int best = 0;
  for (int i = 1; i < db.image_count(); ++i)
    if (db.image_mean_luma(i) > db.image_mean_luma(best)) best = i;
  for (const auto& s : db.sets)
    if (best >= s.first_image && best < s.first_image + s.count()) {
      EXPECT_TRUE(contains(s.name, THETA)) << s.name;
    }
}

TEST(TongueImages, BrightestPointIsTheTip) {
  const im::TongueDb& db = generated();
  using im::TonguePart;
  const double y_te = part_mean_tip_y(db, set_named(db, "D-A(te)-D"), TonguePart::kPeak);
  const double y_re = part_mean_tip_y(db, set_named(db, "D-A(re)-D"), TonguePart::kPeak);
  const double y_e = part_mean_tip_y(db, set_named(db, "D-A(e)-D"), TonguePart::kPeak);
  const double y_th = part_mean_tip_y(db, set_named(db, "D-A(" THETA "e)-D"), TonguePart::kPeak);
  const double y_rest = db.stats(set_named(db, "D-A(e)-D").first_image).by;
  // Image rows grow downward: higher tip = smaller y.
  EXPECT_LT(y_te, y_e - 25);
  EXPECT_LT(y_re, y_e - 25);
  EXPECT_LT(y_re, y_te + 4);
  EXPECT_LT(y_th, y_e);
  EXPECT_GT(y_th, y_te);
  EXPECT_GT(y_e, db.height * 0.6);
  EXPECT_GE(y_rest, y_e);
  // The brightest pixel sits on the tongue near the horizontal middle.
  for (int i = 0; i < db.image_count(); i += 7) {
    const auto st = db.stats(i);
    EXPECT_NEAR(st.bx, db.width / 2, 6) << "image " << i;
  }
}

// ---------------------------------------------------------------------------
// On disk.

TEST(TongueDb, WriteLoadCheckRoundTrip) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "tongue";
  const im::TongueDb& db = generated();
  im::write_tongue_db(dir, db);
  EXPECT_TRUE(fs::is_regular_file(dir / "c000" / "in-00.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "c148" / "peak-00.png"));
  const std::string text = read_file(dir / "manifest.json");
  EXPECT_TRUE(contains(text, "\"D-A(" THETA "e)-D\"")) << "names are raw UTF-8";
  const json j = json::parse(text);
  EXPECT_EQ(j["format"], "innermouth-tongue-db");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["width"], 128);
  EXPECT_EQ(j["height"], 96);
  EXPECT_EQ(j["luma"], "rec601");
  ASSERT_EQ(j["combinations"].size(), 149u);
  EXPECT_EQ(j["combinations"][0]["name"], "C(pe)-B(" THETA "a)");
  EXPECT_EQ(j["combinations"][0]["in"][0], "c000/in-00.png");
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_FALSE(contains(e.path().filename().string(), ".tmp")) << e.path();

  const im::TongueDb back = im::load_tongue_db(dir);
  EXPECT_EQ(back.dir, dir);
  EXPECT_EQ(back.width, db.width);
  EXPECT_EQ(back.height, db.height);
  ASSERT_EQ(back.sets.size(), db.sets.size());
  for (size_t k = 0; k < db.sets.size(); ++k) {
    EXPECT_EQ(back.sets[k].combination, db.sets[k].combination);
    EXPECT_EQ(back.sets[k].name, db.sets[k].name);
    EXPECT_EQ(back.sets[k].in, db.sets[k].in);
    EXPECT_EQ(back.sets[k].peak, db.sets[k].peak);
    EXPECT_EQ(back.sets[k].out, db.sets[k].out);
    EXPECT_EQ(back.sets[k].first_image, db.sets[k].first_image);
  }
  EXPECT_TRUE(back.rgba == db.rgba);
  EXPECT_TRUE(check(dir).empty());
}

TEST(TongueDb, ParseManifestAloneAndAnyOrder) {
  TempDir tmp;
  im::write_tongue_db(tmp.path(), make_tiny_db());
  json j = json::parse(read_file(tmp.path() / "manifest.json"));
  // The array's order is free; extra keys are allowed; "luma" is optional.
  std::reverse(j["combinations"].begin(), j["combinations"].end());
  j["comment"] = "more keys may be added";
  j.erase("luma");
  im::Problems p(im::Problems::Mode::kCollectAll);
  const im::TongueDb db = im::parse_tongue_manifest(j.dump(), "/packed/manifest.json", p);
  EXPECT_TRUE(p.empty()) << (p.empty() ? "" : p.lines()[0]);
  ASSERT_EQ(db.sets.size(), 149u);
  EXPECT_TRUE(db.rgba.empty());
  EXPECT_EQ(db.sets[0].name, "D-A(je)-D");
  EXPECT_EQ(db.sets[0].combination, 148);
  EXPECT_EQ(db.sets[1].first_image, 3);
  EXPECT_EQ(db.image_count(), 447);
  // The loader takes it too.
  write_file(tmp.path() / "manifest.json", j.dump());
  const im::TongueDb back = im::load_tongue_db(tmp.path());
  EXPECT_EQ(back.sets[0].name, "D-A(je)-D");
  const im::TongueDb tiny = make_tiny_db();
  EXPECT_EQ(std::memcmp(back.image(0), tiny.image(tiny.find(148)->first_image), tiny.image_bytes()), 0);
}

TEST(TongueDb, StatsOfAnImage) {
  std::vector<uint8_t> px(4 * 3 * 4, 0);  // 4 x 3
  auto put = [&](int x, int y, uint8_t r, uint8_t g, uint8_t b, uint8_t a) {
    uint8_t* p = px.data() + (y * 4 + x) * 4;
    p[0] = r, p[1] = g, p[2] = b, p[3] = a;
  };
  put(1, 0, 100, 100, 100, 128);
  put(2, 1, 200, 0, 0, 255);   // Y = 59.8
  put(3, 2, 0, 200, 0, 200);   // Y = 117.4
  put(0, 2, 255, 255, 255, 127);  // not a tongue pixel
  const im::TongueImageStats s = im::tongue_image_stats(px.data(), 4, 3);
  EXPECT_EQ(s.pixels, 3);
  EXPECT_NEAR(s.mean_luma, (100 + 59.8 + 117.4) / 3, 1e-9);
  EXPECT_EQ(s.bx, 3);
  EXPECT_EQ(s.by, 2);
  EXPECT_NEAR(s.max_luma, 117.4, 1e-9);
  const im::TongueImageStats none = im::tongue_image_stats(std::vector<uint8_t>(48, 0).data(), 4, 3);
  EXPECT_EQ(none.pixels, 0);
  EXPECT_EQ(none.by, -1);
}

TEST(TongueDb, MissingDirectory) {
  TempDir tmp;
  expect_load_error(tmp.path() / "nope", {"nope", "manifest.json", "does not exist"});
  const auto lines = check(tmp.path() / "nope");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(contains(lines[0], "does not exist"));
}

TEST(TongueDb, MissingManifest) {
  TempDir tmp;
  expect_load_error(tmp.path(), {"manifest.json", "no such file"});
  EXPECT_EQ(check(tmp.path()).size(), 1u);
}

TEST_F(TongueDbBad, BadJsonWithPosition) {
  replace(manifest, "{\"format\": \"innermouth-tongue-db\",\n \"version\": }");
  expect_load_error(dir, {"manifest.json", "invalid JSON at byte ", "parse error", "line 2"});
  const auto lines = check(dir);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(contains(lines[0], "invalid JSON at byte"));
}

TEST_F(TongueDbBad, TopLevelNotAnObject) {
  replace(manifest, "[1, 2]");
  expect_load_error(dir, {"manifest.json", "expected a JSON object"});
}

TEST_F(TongueDbBad, WrongFormatVersionLumaAndSize) {
  edit([](json& j) {
    j["format"] = "innermouth-mouth-db";
    j["version"] = 2;
    j["luma"] = "rec709";
    j["width"] = 0;
    j.erase("height");
  });
  expect_load_error(dir, {"manifest.json: format:", "innermouth-tongue-db", "innermouth-mouth-db"});
  const auto lines = check(dir);
  expect_reported(lines, {"manifest.json: format:", "expected \"innermouth-tongue-db\""});
  expect_reported(lines, {": version:", "expected 1, got 2"});
  expect_reported(lines, {": luma:", "rec601", "rec709"});
  expect_reported(lines, {": width:", "got 0"});
  expect_reported(lines, {": height:", "missing"});
  EXPECT_EQ(lines.size(), 5u) << "images are still checked (without the size)";
}

TEST_F(TongueDbBad, WidthNotANumberAndTooLarge) {
  edit([](json& j) {
    j["width"] = "128";
    j["height"] = 100000;
  });
  expect_load_error(dir, {": width:", "expected an integer from 8 to 4096", "\"128\""});
  const auto lines = check(dir);
  expect_reported(lines, {": height:", "got 100000"});
}

TEST_F(TongueDbBad, CombinationsMissingOrNotAnArray) {
  edit([](json& j) { j.erase("combinations"); });
  expect_load_error(dir, {"manifest.json: combinations:", "missing"});
  EXPECT_EQ(check(dir).size(), 1u);
  edit([](json& j) { j["combinations"] = {{"name", "D-A(te)-D"}}; });
  expect_load_error(dir, {"manifest.json: combinations:", "expected an array"});
  EXPECT_EQ(check(dir).size(), 1u);
}

TEST_F(TongueDbBad, UnknownCombinationName) {
  const int k = at("C(pe)-A(e)-D");
  edit([&](json& j) { j["combinations"][k]["name"] = "C(pe)-A(xx)-D"; });
  expect_load_error(dir, {"manifest.json", "combinations[" + std::to_string(k) + "].name", "unknown combination",
                          "\"C(pe)-A(xx)-D\"", "\"A(xx)\" is not a pattern"});
  const auto lines = check(dir);
  expect_reported(lines, {"combinations[" + std::to_string(k) + "].name", "C(pe)-A(xx)-D"});
  expect_reported(lines, {"missing combination \"C(pe)-A(e)-D\""});
  EXPECT_EQ(lines.size(), 2u);
}

TEST_F(TongueDbBad, CombinationTwice) {
  const int k = at("D-B(ta)");
  edit([&](json& j) { j["combinations"].push_back(j["combinations"][k]); });
  const auto lines = check(dir);
  expect_reported(lines, {"combinations[149].name", "\"D-B(ta)\" is listed again",
                          "combinations[" + std::to_string(k) + "]"});
  expect_load_error(dir, {"combinations[149].name", "listed again"});
}

TEST_F(TongueDbBad, MissingCombinationsEachReported) {
  edit([&](json& j) {
    auto& a = j["combinations"];
    a.erase(a.begin() + at("D-A(je)-D"));
    a.erase(a.begin() + at("C(ke)-D"));
  });
  const auto lines = check(dir);
  expect_reported(lines, {"manifest.json: combinations:", "missing combination \"C(ke)-D\"", "149"});
  expect_reported(lines, {"manifest.json: combinations:", "missing combination \"D-A(je)-D\""});
  EXPECT_EQ(lines.size(), 2u);
  expect_load_error(dir, {"missing combination \"C(ke)-D\""});
}

TEST_F(TongueDbBad, PartMissingOrEmpty) {
  const int a = at("D-A(te)-D"), b = at("D-A(e)-D"), c = at("D-B(ra)");
  edit([&](json& j) {
    j["combinations"][a].erase("peak");
    j["combinations"][b]["out"] = json::array();
    j["combinations"][c]["in"] = "c000/in-00.png";
  });
  const auto lines = check(dir);
  expect_reported(lines, {"combinations[" + std::to_string(a) + "].peak", "missing", "peak"});
  expect_reported(lines, {"combinations[" + std::to_string(b) + "].out", "empty", "transit out"});
  expect_reported(lines, {"combinations[" + std::to_string(c) + "].in", "expected a non-empty array"});
  EXPECT_EQ(lines.size(), 3u);
  expect_load_error(dir, {"combinations[" + std::to_string(c) + "].in", "expected a non-empty array"});
}

TEST_F(TongueDbBad, FileEntriesAbsoluteOutsideOrTwice) {
  // A symbolic link inside the directory pointing at a file outside it.
  const fs::path outside = tmp.path() / "outside.png";
  fs::copy_file(dir / "c003" / "in-00.png", outside);
  fs::remove(dir / "c003" / "in-00.png");
  fs::create_symlink(outside, dir / "c003" / "in-00.png");
  edit([&](json& j) {
    j["combinations"][0]["in"][0] = (dir / "c000" / "in-00.png").string();
    j["combinations"][1]["peak"][0] = "../outside.png";
    j["combinations"][2]["out"][0] = "c000/peak-00.png";  // also combinations[0].peak[0]
    j["combinations"][5]["in"][0] = 7;
  });
  expect_load_error(dir, {"combinations[0].in[0]", "relative", "absolute"});
  const auto lines = check(dir);
  expect_reported(lines, {"combinations[0].in[0]", "expected a path relative", "absolute"});
  expect_reported(lines, {"combinations[1].peak[0]", "inside the database directory", "../outside.png"});
  expect_reported(lines, {"combinations[2].out[0]", "once", "combinations[0].peak[0]"});
  expect_reported(lines, {"combinations[3].in[0]", "resolves to", "outside.png", "symbolic link"});
  expect_reported(lines, {"combinations[5].in[0]", "expected a file name string"});
  EXPECT_EQ(lines.size(), 5u);
}

TEST_F(TongueDbBad, SameFileThroughASymlinkInside) {
  fs::remove(dir / "c007" / "out-00.png");
  fs::create_symlink("../c006/out-00.png", dir / "c007" / "out-00.png");
  const auto lines = check(dir);
  expect_reported(lines, {"combinations[7].out[0]", "same file as combinations[6].out[0]"});
  EXPECT_EQ(lines.size(), 1u);
}

TEST_F(TongueDbBad, ImageProblemsAllReported) {
  fs::remove(dir / "c010" / "in-00.png");                                         // missing
  const std::string good = read_file(dir / "c011" / "peak-00.png");
  replace(dir / "c011" / "peak-00.png", good.substr(0, good.size() / 2));     // truncated
  replace(dir / "c012" / "out-00.png", "not a png at all, just text");        // corrupt
  im::write_image_atomic(dir / "c013" / "in-00.png", im::Rgba8Image(kW + 1, kH));  // wrong size
  {
    im::Rgba8Image clear(kW, kH);
    for (size_t i = 0; i < clear.px.size(); i += 4) clear.px[i] = 200, clear.px[i + 3] = 127;
    im::write_image_atomic(dir / "c014" / "peak-00.png", clear);                 // no tongue pixels
  }
  replace(dir / "c015" / "out-00.png", png_declaring(100000, 100000));         // image bomb

  const auto lines = check(dir);
  expect_reported(lines, {"combinations[10].in[0]", "c010", "in-00.png", "no such file"});
  expect_reported(lines, {"combinations[11].peak[0]", "c011", "peak-00.png", "truncated PNG"});
  expect_reported(lines, {"combinations[12].out[0]", "c012", "out-00.png", "cannot decode"});
  expect_reported(lines, {"combinations[13].in[0]", "c013", "is 17x12, expected 16x12"});
  expect_reported(lines, {"combinations[14].peak[0]", "c014", "no tongue pixels", "alpha > 127"});
  expect_reported(lines, {"combinations[15].out[0]", "c015", "100000x100000"});
  EXPECT_EQ(lines.size(), 6u);
  // In image order.
  for (size_t i = 0; i + 1 < lines.size(); ++i) EXPECT_LT(lines[i], lines[i + 1]);
  // The loader stops at the first, naming the image file.
  expect_load_error(dir, {"manifest.json: combinations[10].in[0]", (dir / "c010" / "in-00.png").string(),
                          "no such file"});
}

TEST_F(TongueDbBad, ImageBombAloneIsRefusedNotCrashed) {
  replace(dir / "c100" / "peak-00.png", png_declaring(100000, 100000));
  expect_load_error(dir, {"combinations[100].peak[0]", (dir / "c100" / "peak-00.png").string(), "100000x100000",
                          "at most"});
}

TEST_F(TongueDbBad, SeveralPlantedProblemsAtOnce) {
  const int unknown = at("C(fe)-A(re)-B(ja)"), gone = at("D-A(" THETA "e)-D"), empty = at("C(he)-B(ta)");
  fs::remove(dir / "c050" / "out-00.png");
  im::write_image_atomic(dir / "c060" / "in-00.png", im::Rgba8Image(kW, kH - 1));
  edit([&](json& j) {
    j["version"] = "1";
    auto& a = j["combinations"];
    a[unknown]["name"] = "C(fe)-A(re)-C(pe)";
    a[empty]["peak"] = json::array();
    a[70]["in"][0] = "/etc/passwd";
    a.erase(a.begin() + gone);
  });
  const auto lines = check(dir);
  expect_reported(lines, {": version:", "expected 1, got \"1\""});
  expect_reported(lines, {"combinations[" + std::to_string(unknown) + "].name", "C(fe)-A(re)-C(pe)",
                          "last pattern must be B or D"});
  expect_reported(lines, {"missing combination \"C(fe)-A(re)-B(ja)\""});
  expect_reported(lines, {"missing combination \"D-A(" THETA "e)-D\""});
  expect_reported(lines, {"combinations[" + std::to_string(empty) + "].peak", "empty"});
  expect_reported(lines, {"combinations[70].in[0]", "absolute", "/etc/passwd"});
  expect_reported(lines, {"combinations[50].out[0]", "no such file"});
  expect_reported(lines, {"combinations[60].in[0]", "is 16x11, expected 16x12"});
  EXPECT_EQ(lines.size(), 8u);
  expect_load_error(dir, {"manifest.json: version:", "expected 1"});
}

TEST(TongueDb, WriterRefusesInconsistentDatabases) {
  TempDir tmp;
  im::TongueDb db = make_tiny_db();
  db.sets[3].name = "D-A(te)-D";  // does not match combination 3
  EXPECT_THROW(im::write_tongue_db(tmp.path() / "a", db), im::InputError);
  db = make_tiny_db();
  db.sets[4].in[0] = "../escape.png";
  EXPECT_THROW(im::write_tongue_db(tmp.path() / "b", db), im::InputError);
  db = make_tiny_db();
  db.rgba.pop_back();
  EXPECT_THROW(im::write_tongue_db(tmp.path() / "c", db), im::InputError);
  db = make_tiny_db();
  db.sets[5].peak.clear();
  EXPECT_THROW(im::write_tongue_db(tmp.path() / "d", db), im::InputError);
  EXPECT_FALSE(fs::exists(tmp.path() / "a" / "manifest.json"));
}
