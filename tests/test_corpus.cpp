// The malformed-input corpus (issue 15, point 3), generated at test time
// from the synthetic speaker: truncations of every file a command reads,
// damaged image bytes, every top-level field of every JSON format removed or
// given a wrong value, and the hostile cases the issue listed. Each case runs
// the real CLI and must end with exit 1 (2 for arguments), exactly one line
// on stderr naming the file (and the field where there is one), nothing at
// the output path and no staging folder, within 30 s and 64 MB of the same
// command refusing a missing file in the same place.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/image.h"
#include "test_outputs.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }
std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

// One slot of one command: the command line with {F} where the file goes
// and {OUT} where its output goes.
struct Slot {
  std::string name;      // "preview --animation", for messages
  std::string command;   // with {F} and {OUT}
  std::string file;      // the file name the case writes (so its messages can name it)
};

struct Case {
  std::string slot;  // key into the slots
  std::string name;
  std::string bytes;               // written as the slot's file (unless `dir` is set)
  std::function<void(const fs::path&)> dir;  // or: makes the file or folder at this path itself
  std::vector<std::string> must;   // in the one stderr line, besides the file's name
  int code = 1;
};

struct TimedRun {
  int code = -1;
  std::string err;
  long peak_kb = -1;
  double secs = 0;
};

TimedRun run_timed(const std::string& args, const fs::path& d) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cmd = "INNERMOUTH_VALIDATION=1 /usr/bin/time -f 'PEAK %M' -o " + q(d / "time.txt") + " " +
                          INNERMOUTH_CLI + " " + args + " >/dev/null 2>" + q(d / "err.txt") + " </dev/null";
  const int rc = std::system(cmd.c_str());
  TimedRun r;
  r.secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.err = im::test::slurp(d / "err.txt");
  const std::string tm = im::test::slurp(d / "time.txt");
  const size_t at = tm.find("PEAK ");
  if (at != std::string::npos) r.peak_kb = std::stol(tm.substr(at + 5));
  // GNU time notes a signal or an exit status in its own first line.
  if (tm.find("Command terminated by signal") != std::string::npos) r.code = 128;
  return r;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
  return s;
}

// Cuts of a file's bytes at fractions of its length (never the whole file).
std::vector<size_t> cuts(size_t n, int count) {
  std::vector<size_t> v;
  for (int i = 0; i < count; ++i) {
    const size_t c = size_t(double(n) * (i + 0.5) / count);
    if (c < n && (v.empty() || c != v.back())) v.push_back(c);
  }
  return v;
}

// A glTF with one triangle whose accessors and views the cases break.
json triangle_gltf() {
  // 3 positions (36 bytes) then 3 uint16 indices (6 bytes) + 2 padding.
  return json::parse(R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}],
                "extras": {"innermouth_landmarks": {"format": "innermouth-landmarks", "version": 1}}}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
}

}  // namespace

TEST(Corpus, EveryMalformedInputIsRefusedInOneLine) {
  im::test::TempDir t("corpus");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  const std::string teeth = " --teeth " + q(ds / "teeth.png") + " --teeth-landmarks " + q(ds / "teeth-landmarks.json");
  const std::string preview_rest = " --syllables " + q(ds / "syllables.txt") + " --size 64x48 --frames 0 -q --out {OUT}";
  auto preview = [&](const std::string& animation, const std::string& landmarks, const std::string& tongue,
                     const std::string& wall) {
    return "preview --animation " + animation + (landmarks.empty() ? "" : " --landmarks " + landmarks) + teeth +
           " --tongue-db " + tongue + " --wall " + wall + preview_rest;
  };
  const std::string anim = q(ds / "animation.glb"), tdb = q(ds / "tongue-db"), wall = q(ds / "wall.png");
  // The mask and a query for detail: database-sized.
  const auto db0 = im::read_image(ds / "mouth-db" / "000000.png");
  im::Rgba8Image mask(db0.width, db0.height);
  for (int y = db0.height / 3; y < 2 * db0.height / 3; ++y)
    for (int x = db0.width / 4; x < 3 * db0.width / 4; ++x) std::fill_n(mask.at(x, y), 4, uint8_t(255));
  im::write_image_atomic(d / "mask.png", mask);
  const std::string detail_rest = " -q --cpu --out {OUT}";
  // A pack of the mouth database.
  {
    const auto r = im::test::run_cli("db pack " + q(ds / "mouth-db") + " --out " + q(d / "mouth.pack"), d);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const std::map<std::string, Slot> slots = {
      {"glb", {"preview --animation (glb)", preview("{F}", "", tdb, wall), "anim.glb"}},
      {"gltf", {"preview --animation (gltf)", preview("{F}", "", tdb, wall), "anim.gltf"}},
      {"landmarks", {"preview --landmarks", preview(anim, "{F}", tdb, wall), "landmarks.json"}},
      {"wall", {"preview --wall", preview(anim, "", tdb, "{F}"), "wall.png"}},
      {"tongue", {"preview --tongue-db", preview(anim, "", "{F}", wall), "tongue-db"}},
      {"teeth-photo", {"teeth --image", "teeth -q --image {F} --landmarks " + q(ds / "teeth-landmarks.json") + " --out {OUT}", "teeth.png"}},
      {"teeth-jpeg", {"teeth --image (jpeg)", "teeth -q --image {F} --landmarks " + q(ds / "teeth-landmarks.json") + " --out {OUT}", "teeth.jpg"}},
      {"teeth-landmarks", {"teeth --landmarks", "teeth -q --image " + q(ds / "teeth.png") + " --landmarks {F} --out {OUT}", "teeth-landmarks.json"}},
      {"mouth-db", {"detail --mouth-db", "detail --mouth-db {F} --mask " + q(d / "mask.png") + " --input " + q(ds / "mouth-db" / "000000.png") + detail_rest, "mouth-db"}},
      {"pack", {"detail --mouth-db (pack)", "detail --mouth-db {F} --mask " + q(d / "mask.png") + " --input " + q(ds / "mouth-db" / "000000.png") + detail_rest, "mouth.pack"}},
      {"query", {"detail --input", "detail --mouth-db " + q(ds / "mouth-db") + " --mask " + q(d / "mask.png") + " --input {F}" + detail_rest, "query.png"}},
      {"mask", {"detail --mask", "detail --mouth-db " + q(ds / "mouth-db") + " --mask {F} --input " + q(ds / "mouth-db" / "000000.png") + detail_rest, "mask.png"}},
      {"syllables", {"plan --syllables", "plan --syllables {F} --out {OUT}", "syllables.txt"}},
      {"textgrid", {"plan --textgrid", "plan --textgrid {F} --out {OUT}", "speech.TextGrid"}},
      {"protocol", {"eval --protocol", "eval -q --protocol {F} --out {OUT}", "protocol.json"}},
  };

  std::vector<Case> cases;
  auto add = [&](const std::string& slot, const std::string& name, std::string bytes, std::vector<std::string> must = {}) {
    Case c;
    c.slot = slot;
    c.name = name;
    c.bytes = std::move(bytes);
    c.must = std::move(must);
    cases.push_back(std::move(c));
  };
  auto add_dir = [&](const std::string& slot, const std::string& name, std::function<void(const fs::path&)> make,
                     std::vector<std::string> must = {}) {
    Case c;
    c.slot = slot;
    c.name = name;
    c.dir = std::move(make);
    c.must = std::move(must);
    cases.push_back(std::move(c));
  };

  // --- Truncations: every file a command reads, cut part way. ---
  const std::string glb = im::test::slurp(ds / "animation.glb");
  for (size_t c : cuts(glb.size(), 16)) add("glb", "animation.glb cut at " + std::to_string(c), glb.substr(0, c));
  for (size_t c : {size_t(0), size_t(11), size_t(12), size_t(19), size_t(20)})
    add("glb", "animation.glb cut at " + std::to_string(c), glb.substr(0, c));
  const std::string png = im::test::slurp(ds / "teeth.png");
  for (size_t c : cuts(png.size(), 12)) add("teeth-photo", "teeth.png cut at " + std::to_string(c), png.substr(0, c));
  std::string jpeg;
  {
    const auto img = im::read_image(ds / "teeth.png");
    cv::Mat rgba(img.height, img.width, CV_8UC4, const_cast<uint8_t*>(img.px.data())), bgr;
    cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
    std::vector<uint8_t> b;
    cv::imencode(".jpg", bgr, b);
    jpeg.assign(b.begin(), b.end());
  }
  for (size_t c : cuts(jpeg.size(), 12)) add("teeth-jpeg", "teeth.jpg cut at " + std::to_string(c), jpeg.substr(0, c));
  const std::string wallb = im::test::slurp(ds / "wall.png");
  for (size_t c : cuts(wallb.size(), 6)) add("wall", "wall.png cut at " + std::to_string(c), wallb.substr(0, c));
  const std::string q0 = im::test::slurp(ds / "mouth-db" / "000000.png");
  for (size_t c : cuts(q0.size(), 6)) add("query", "query cut at " + std::to_string(c), q0.substr(0, c));
  const std::string maskb = im::test::slurp(d / "mask.png");
  for (size_t c : cuts(maskb.size(), 4)) add("mask", "mask cut at " + std::to_string(c), maskb.substr(0, c));
  const std::string tl = im::test::slurp(ds / "teeth-landmarks.json");
  for (size_t c : cuts(tl.size(), 10)) add("teeth-landmarks", "teeth-landmarks.json cut at " + std::to_string(c), tl.substr(0, c));
  const std::string lm = im::test::slurp(ds / "landmarks.json");
  for (size_t c : cuts(lm.size(), 10)) add("landmarks", "landmarks.json cut at " + std::to_string(c), lm.substr(0, c));
  const std::string packb = im::test::slurp(d / "mouth.pack");
  for (size_t c : cuts(packb.size(), 10)) add("pack", "mouth.pack cut at " + std::to_string(c), packb.substr(0, c));
  const std::string mman = im::test::slurp(ds / "mouth-db" / "manifest.json");
  const std::string tman = im::test::slurp(ds / "tongue-db" / "manifest.json");
  // A database folder: the dataset's images (hard links, else copies: a
  // symbolic link that leads outside is refused) with a given manifest, one
  // file replaced.
  auto link_or_copy = [](const fs::path& from, const fs::path& to) {
    std::error_code ec;
    fs::create_hard_link(from, to, ec);
    if (ec) fs::copy_file(from, to);
  };
  auto db_dir = [&](const fs::path& src, const std::string& manifest, const std::string& broken_file,
                    const std::string& broken) {
    return [=](const fs::path& p) {
      fs::create_directories(p);
      for (const auto& e : fs::recursive_directory_iterator(src)) {
        const fs::path rel = fs::relative(e.path(), src);
        if (e.is_directory()) fs::create_directories(p / rel);
        else if (rel != "manifest.json" && rel != broken_file) link_or_copy(e.path(), p / rel);
      }
      write(p / "manifest.json", manifest);
      if (!broken_file.empty()) write(p / broken_file, broken);
    };
  };
  auto mouth_dir = [&](const std::string& manifest, const std::string& broken_file = "", const std::string& broken = "") {
    return db_dir(ds / "mouth-db", manifest, broken_file, broken);
  };
  auto tongue_dir = [&](const std::string& manifest, const std::string& broken_file = "", const std::string& broken = "") {
    return db_dir(ds / "tongue-db", manifest, broken_file, broken);
  };
  for (size_t c : cuts(mman.size(), 10))
    add_dir("mouth-db", "mouth manifest cut at " + std::to_string(c), mouth_dir(mman.substr(0, c)), {"manifest.json"});
  for (size_t c : cuts(q0.size(), 4))
    add_dir("mouth-db", "mouth image 000003.png cut at " + std::to_string(c), mouth_dir(mman, "000003.png", q0.substr(0, c)),
            {"000003.png"});
  for (size_t c : cuts(tman.size(), 10))
    add_dir("tongue", "tongue manifest cut at " + std::to_string(c), tongue_dir(tman.substr(0, c)), {"manifest.json"});
  {
    const std::string ti = im::test::slurp(ds / "tongue-db" / "c004" / "peak-01.png");
    for (size_t c : cuts(ti.size(), 4))
      add_dir("tongue", "tongue image cut at " + std::to_string(c), tongue_dir(tman, "c004/peak-01.png", ti.substr(0, c)),
              {"peak-01.png"});
  }
  // TextGrid (long form) and the syllable file, cut inside a token.
  const std::string tg =
      "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0 \nxmax = 1 \ntiers? <exists> \nsize = 1 \n"
      "item []: \n    item [1]:\n        class = \"IntervalTier\" \n        name = \"phones\" \n        xmin = 0 \n"
      "        xmax = 1 \n        intervals: size = 3 \n        intervals [1]:\n            xmin = 0 \n"
      "            xmax = 0.3 \n            text = \"M\" \n        intervals [2]:\n            xmin = 0.3 \n"
      "            xmax = 0.7 \n            text = \"AA1\" \n        intervals [3]:\n            xmin = 0.7 \n"
      "            xmax = 1 \n            text = \"\" \n";
  for (size_t c : cuts(tg.size(), 10)) {
    // A cut right after a complete interval may still be a valid prefix; cut in the middle of the next token instead.
    size_t at = c;
    while (at < tg.size() && tg[at] != '=') ++at;
    if (at + 2 < tg.size()) add("textgrid", "TextGrid cut at " + std::to_string(at + 2), tg.substr(0, at + 2));
  }

  // --- Damaged image bytes (the CRC of a PNG chunk, a JPEG's markers). ---
  {
    std::mt19937 rng(151);
    for (int k = 0; k < 6; ++k) {
      std::string b = png;
      const size_t at = 40 + rng() % (b.size() - 60);
      b[at] = char(b[at] ^ 0x5a);
      add("teeth-photo", "teeth.png byte " + std::to_string(at) + " changed", b);
    }
    std::string b = png;
    b.replace(12, 4, "IHDX");
    add("teeth-photo", "teeth.png first chunk renamed", b);
    add("teeth-photo", "teeth.png: an empty file", "");
    add("teeth-photo", "teeth.png: text", "not an image\n");
    add("teeth-jpeg", "teeth.jpg: marker segment length 0", jpeg.substr(0, 4) + std::string("\x00\x00", 2) + jpeg.substr(6));
    add("teeth-jpeg", "teeth.jpg: end marker removed", jpeg.substr(0, jpeg.size() - 2));
    // Chunks whole, CRCs right, the compressed pixels damaged: libpng used
    // to print its own line before ours.
    auto flip = [](size_t from) {
      return [from](std::string d) {
        for (size_t k = from; k < d.size() && k < from + 64; ++k) d[k] = char(d[k] ^ 0xa5);
        return d;
      };
    };
    add("teeth-photo", "teeth.png: IDAT's deflate data damaged, CRC right", im::test::png_with_idat(png, flip(2)));
    add("teeth-photo", "teeth.png: IDAT's deflate stream cut in half, CRC right",
        im::test::png_with_idat(png, [](const std::string& d) { return d.substr(0, d.size() / 2); }));
    add("teeth-photo", "teeth.png: IDAT empty, CRC right", im::test::png_with_idat(png, [](const std::string&) { return std::string(); }));
    add("wall", "wall.png: IDAT's deflate data damaged, CRC right", im::test::png_with_idat(wallb, flip(2)));
    add_dir("mouth-db", "mouth image 000003.png: IDAT's deflate data damaged, CRC right",
            mouth_dir(mman, "000003.png", im::test::png_with_idat(q0, flip(2))), {"000003.png"});
    add("query", "query: IDAT's deflate data damaged, CRC right", im::test::png_with_idat(q0, flip(2)));
    add("mask", "mask: IDAT's deflate stream cut in half, CRC right",
        im::test::png_with_idat(maskb, [](const std::string& d) { return d.substr(0, d.size() / 2); }));
    // fuzz_image's finding: a bare VP8L bitstream that OpenImageIO's WebP
    // plugin took for 7968x15485, allocating its pixels at open.
    add("wall", "wall: 62 bytes of bare VP8L declaring 7968x15485",
        "\x2f" + std::string(60, '\x1f') + "\x26");
    add("wall", "wall: a PNG declaring 16384x4096", im::test::png_declaring(16384, 4096));
    add("wall", "wall: a PNG declaring 0x0", im::test::png_declaring(0, 0));
    add("query", "query of the wrong size", im::test::png_declaring(100, 80), {"size"});
    add("mask", "mask of the wrong size", im::test::png_declaring(100, 80), {"size"});
  }

  // --- JSON: every top-level field removed, or given a wrong value. ---
  const std::vector<std::pair<std::string, json>> wrong = {
      {"null", nullptr}, {"a string", "x"}, {"-1", -1}, {"1e300", 1e300}, {"an object", json::object()}};
  auto mutations = [&](const std::string& text, const std::function<void(const std::string&, const std::string&, const std::string&)>& emit,
                       const std::vector<std::string>& lenient, const std::vector<std::string>& optional = {}) {
    const json j = json::parse(text);
    for (const auto& [key, value] : j.items()) {
      if (std::find(lenient.begin(), lenient.end(), key) != lenient.end()) continue;
      json m = j;
      m.erase(key);
      if (std::find(optional.begin(), optional.end(), key) == optional.end()) emit(key, "no " + key, m.dump(1));
      for (const auto& [wn, wv] : wrong) {
        if (wv.type() == value.type() && wv == value) continue;
        m = j;
        m[key] = wv;
        emit(key, key + " " + wn, m.dump(1));
      }
    }
  };
  // Fields a reader may ignore or that take any value: "measured" and
  // "made_by" are notes for people; "image" names the photo for people.
  mutations(mman, [&](const std::string& key, const std::string& n, const std::string& text) {
    add_dir("mouth-db", "mouth manifest: " + n, mouth_dir(text), {"manifest.json", key});
  }, {});
  mutations(tman, [&](const std::string& key, const std::string& n, const std::string& text) {
    add_dir("tongue", "tongue manifest: " + n, tongue_dir(text), {"manifest.json", key});
  }, {}, {"luma"});  // luma may be left out: rec601, the only one defined
  mutations(tl, [&](const std::string& key, const std::string& n, const std::string& text) {
    add("teeth-landmarks", "teeth landmarks: " + n, text, {key});
  }, {"image", "upper_incisor_tip", "lower_incisor_tip", "split_y"});
  mutations(lm, [&](const std::string& key, const std::string& n, const std::string& text) {
    add("landmarks", "landmarks: " + n, text, {key});
  }, {});
  // The eval protocol: fields removed (its paths are checked later than its form).
  {
    json p = {{"format", "innermouth-eval-protocol"}, {"version", 1}, {"mouth_db", (ds / "mouth-db").string()},
              {"tongue_db", (ds / "tongue-db").string()}, {"wall", (ds / "wall.png").string()}, {"upscale", 3},
              {"people", json::array()}};
    for (const char* key : {"format", "version", "people"}) {
      json m = p;
      m.erase(key);
      add("protocol", std::string("protocol: no ") + key, m.dump(), {key});
    }
    add("protocol", "protocol: not JSON", "{\"format\": ", {});
    add("protocol", "protocol: an array", "[]", {});
  }

  // --- The issue's glTF cases, on a one-triangle asset. ---
  auto gltf_case = [&](const std::string& name, const std::function<void(json&)>& f, std::vector<std::string> must) {
    json g = triangle_gltf();
    f(g);
    add("gltf", "gltf: " + name, g.dump(), std::move(must));
  };
  gltf_case("POSITION byteOffset -12", [](json& g) { g["accessors"][0]["byteOffset"] = -12; }, {"byteOffset"});
  gltf_case("sparse count 2^31", [](json& g) {
    g["accessors"][0]["sparse"] = {{"count", 2147483648LL},
                                   {"indices", {{"bufferView", 1}, {"componentType", 5123}}},
                                   {"values", {{"bufferView", 0}}}};
  }, {"sparse"});
  gltf_case("POSITION count 0", [](json& g) { g["accessors"][0]["count"] = 0; }, {"accessors[0].count"});
  gltf_case("bufferView -5", [](json& g) { g["accessors"][0]["bufferView"] = -5; }, {"bufferView"});
  gltf_case("no bufferView", [](json& g) { g["accessors"][0].erase("bufferView"); }, {"bufferView"});
  gltf_case("bufferView past the buffer", [](json& g) { g["bufferViews"][0]["byteLength"] = 400; }, {"bufferView"});
  gltf_case("buffer uri a directory", [&](json& g) { g["buffers"][0]["uri"] = "."; }, {"directory"});
  gltf_case("no meshes", [](json& g) { g.erase("meshes"); }, {"mesh"});
  gltf_case("count 2^32 - 1", [](json& g) { g["accessors"][0]["count"] = 4294967295LL; }, {"accessors"});
  // The same on the speaker's head, as a .gltf with its buffer beside it:
  // the mesh's own accessors and skin.
  json head_json;
  std::string head_bin;
  {
    auto le32 = [&](size_t at) { return uint32_t(uint8_t(glb[at])) | uint32_t(uint8_t(glb[at + 1])) << 8 |
                                        uint32_t(uint8_t(glb[at + 2])) << 16 | uint32_t(uint8_t(glb[at + 3])) << 24; };
    const uint32_t jlen = le32(12);
    head_json = json::parse(glb.substr(20, jlen));
    const size_t b = 20 + jlen;
    head_bin = glb.substr(b + 8, le32(b));
    head_json["buffers"][0]["uri"] = "anim.bin";
  }
  auto accessor_bytes = [&](const json& g, int ai, size_t& at, size_t& n) {
    const json& a = g["accessors"][size_t(ai)];
    const json& v = g["bufferViews"][a["bufferView"].get<size_t>()];
    at = v.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
    static const std::map<std::string, size_t> comps = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
    const int ct = a["componentType"].get<int>();
    const size_t cs = ct == 5126 || ct == 5125 ? 4 : ct == 5123 || ct == 5122 ? 2 : 1;
    n = a["count"].get<size_t>() * comps.at(a["type"].get<std::string>()) * cs;
  };
  auto head_case = [&](const std::string& name, const std::function<void(json&, std::string&)>& f,
                       std::vector<std::string> must) {
    json g = head_json;
    std::string bin = head_bin;
    f(g, bin);
    add_dir("gltf", "head.gltf: " + name, [g, bin](const fs::path& p) {
      write(p, g.dump());
      write(p.parent_path() / "anim.bin", bin);
    }, std::move(must));
  };
  const json& prim0 = head_json["meshes"][0]["primitives"][0];
  const int pos_acc = prim0["attributes"]["POSITION"].get<int>(), idx_acc = prim0["indices"].get<int>();
  head_case("indices of componentType FLOAT", [&](json& g, std::string&) {
    g["accessors"][size_t(idx_acc)]["componentType"] = 5126;
  }, {"indices"});
  head_case("indices of type VEC3", [&](json& g, std::string&) { g["accessors"][size_t(idx_acc)]["type"] = "VEC3"; },
            {"accessors[" + std::to_string(idx_acc) + "]"});
  head_case("all positions zero", [&](json& g, std::string& bin) {
    size_t at = 0, n = 0;
    accessor_bytes(g, pos_acc, at, n);
    std::fill_n(bin.begin() + long(at), n, '\0');
  }, {"POSITION"});
  head_case("morph weights of 1e30", [&](json& g, std::string&) {
    for (auto& w : g["meshes"][0]["weights"]) w = 1e30;
  }, {"weights"});
  if (head_json.contains("skins")) {
    head_case("singular inverse bind matrices", [&](json& g, std::string& bin) {
      size_t at = 0, n = 0;
      accessor_bytes(g, g["skins"][0]["inverseBindMatrices"].get<int>(), at, n);
      std::fill_n(bin.begin() + long(at), n, '\0');
    }, {"inverseBindMatrices"});
  }
  head_case("animation time 1e30 s", [&](json& g, std::string& bin) {
    size_t at = 0, n = 0;
    const int in = g["animations"][0]["samplers"][0]["input"].get<int>();
    accessor_bytes(g, in, at, n);
    const float big = 1e30f;
    std::memcpy(bin.data() + at + n - 4, &big, 4);
    g["accessors"][size_t(in)]["max"] = {1e30};
  }, {"input"});
  head_case("a buffer shorter than its views", [&](json& g, std::string& bin) {
    bin.resize(bin.size() / 2);
    g["buffers"][0]["byteLength"] = bin.size();
  }, {"bufferViews"});
  add("gltf", "gltf: nested 100,000 deep", "{\"asset\": " + std::string(100000, '[') + std::string(100000, ']') + "}",
      {"nest"});
  add("gltf", "gltf: not JSON", "{\"asset\": ", {});
  // --- Syllables and TextGrids. ---
  add("syllables", "syllable frame 2147483647", "ma: 2147483647\n", {":1"});
  add("syllables", "syllable frame -1", "ma: -1\n", {":1"});
  add("syllables", "syllable frames not increasing", "ma: 10\nte: 5\n", {":2"});
  add("syllables", "unknown phoneme", "qqq: 3\n", {":1"});
  add("syllables", "no colon", "ma 3\n", {":1"});
  add("syllables", "invalid UTF-8", "m\xff: 3\n", {":1"});
  add("textgrid", "TextGrid negative times", replace_all(tg, "xmin = 0.3", "xmin = -0.3"), {});
  add("textgrid", "TextGrid times of 1e30 s", replace_all(tg, "xmax = 1 ", "xmax = 1e30 "), {});
  add("textgrid", "TextGrid intervals overlapping", replace_all(tg, "xmin = 0.7", "xmin = 0.5"), {});
  add("textgrid", "TextGrid size larger than its intervals", replace_all(tg, "intervals: size = 3", "intervals: size = 300000000"), {});
  // --- Packs: header fields. ---
  auto pack_case = [&](const std::string& name, size_t at, const std::string& bytes, std::vector<std::string> must) {
    std::string b = packb;
    b.replace(at, bytes.size(), bytes);
    add("pack", "pack: " + name, b, std::move(must));
  };
  pack_case("magic", 0, "XMPACK", {"magic"});
  pack_case("version 2", 8, std::string("\x02\x00\x00\x00", 4), {"version"});
  pack_case("a reserved byte", 200, "\x01", {"header"});
  pack_case("width changed", 16, "\x05", {"header"});
  pack_case("manifest byte", 256 + 5, "#", {"manifest"});
  pack_case("last byte", packb.size() - 7, "\x01", {"checksum"});
  add("pack", "pack: trailing bytes", packb + "x", {"trailing"});
  add("pack", "pack: a header's worth", packb.substr(0, 256), {});

  ASSERT_GE(cases.size(), 300u);
  std::printf("  %zu cases\n", cases.size());

  // Baselines: each slot refusing a missing file.
  std::map<std::string, long> base_kb;
  for (const auto& [key, s] : slots) {
    const fs::path cd = d / ("base-" + key);
    fs::create_directories(cd);
    std::string args = replace_all(replace_all(s.command, "{F}", q(cd / "missing" / s.file)), "{OUT}", q(cd / "out"));
    const TimedRun r = run_timed(args, cd);
    EXPECT_EQ(r.code, 1) << s.name << ": " << r.err;
    base_kb[key] = r.peak_kb;
  }

  int k = 0, worst_kb = 0;
  double worst_s = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Slot& s = slots.at(c.slot);
    const fs::path cd = d / ("case-" + std::to_string(k++));
    fs::create_directories(cd);
    const fs::path f = cd / s.file;
    if (c.dir) c.dir(f);
    else write(f, c.bytes);
    const std::string args = replace_all(replace_all(s.command, "{F}", q(f)), "{OUT}", q(cd / "out"));
    const TimedRun r = run_timed(args, cd);
    EXPECT_EQ(r.code, c.code) << s.name << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << s.name << ": " << r.err;
    EXPECT_NE(r.err.find(s.file), std::string::npos) << s.name << ": " << r.err;
    for (const std::string& m : c.must) EXPECT_NE(r.err.find(m), std::string::npos) << "\"" << m << "\" in: " << r.err;
    EXPECT_FALSE(fs::exists(cd / "out")) << s.name;
    const auto left = im::test::leftovers_in(cd);
    EXPECT_TRUE(left.empty()) << left.front();
    EXPECT_LT(r.secs, 30.0);
    EXPECT_LE(r.peak_kb, base_kb[c.slot] + 64 * 1024) << s.name << " (KB; baseline " << base_kb[c.slot] << ")";
    worst_kb = std::max(worst_kb, int(r.peak_kb - base_kb[c.slot]));
    worst_s = std::max(worst_s, r.secs);
    std::error_code ec;
    fs::remove_all(cd, ec);
  }
  std::printf("  worst: %.1f s, %d KB above the slot's baseline\n", worst_s, worst_kb);
}
