// Hostile inputs (issue 15, point 3; the nesting class so far): each loader
// of outside JSON refuses nesting deeper than kMaxJsonNesting before any
// parser sees it, with exit 1, one stderr line naming the file, nothing
// written, in bounded time. 100,000 levels used to overflow the stack.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/manifest_util.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

std::string nested(int depth, char open = '[', char close = ']') {
  return std::string(size_t(depth), open) + std::string(size_t(depth), close);
}

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(JsonNesting, CountsBracketsOutsideStrings) {
  EXPECT_EQ(im::json_nesting(""), 0);
  EXPECT_EQ(im::json_nesting("{\"a\": [1, {\"b\": []}]}"), 4);
  EXPECT_EQ(im::json_nesting("{\"a\": \"[[[[{{{{\"}"), 1);          // brackets in a string
  EXPECT_EQ(im::json_nesting("{\"a\\\"[[[\": \"x\\\\\", \"b\": [[]]}"), 3);  // escaped quote, escaped backslash
  EXPECT_EQ(im::json_nesting("]]]][["), 2);                          // unbalanced: left to the parser
  EXPECT_EQ(im::json_nesting(nested(64)), 64);
  EXPECT_TRUE(im::json_nesting_problem(nested(64)).empty());
  EXPECT_FALSE(im::json_nesting_problem(nested(65)).empty());
}

// Every JSON an outside user hands the CLI, nested 100,000 deep where the
// format has a value (or at the top), through the command that reads it.
TEST(Malformed, DeepJsonNestingIsRefusedByEveryLoader) {
  im::test::TempDir t("malformed-nesting");
  const fs::path ds = im::test::render_dataset();
  const std::string deep = nested(100000);
  struct Case {
    std::string name, file, args;  // `file` is written; args run with {F} replaced by it
    std::string text;
  };
  const fs::path d = t.path();
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  // The mouth database: the dataset's manifest with a deep value, images beside it.
  nlohmann::json mm = nlohmann::json::parse(im::test::slurp(ds / "mouth-db" / "manifest.json"));
  std::string mtext = mm.dump();
  mtext = mtext.substr(0, mtext.size() - 1) + ",\"x\":" + deep + "}";
  fs::create_directories(d / "mdb");
  for (const auto& e : fs::directory_iterator(ds / "mouth-db"))
    if (e.path().filename() != "manifest.json") fs::create_symlink(e.path(), d / "mdb" / e.path().filename());
  nlohmann::json tm = nlohmann::json::parse(im::test::slurp(ds / "tongue-db" / "manifest.json"));
  std::string ttext = tm.dump();
  ttext = ttext.substr(0, ttext.size() - 1) + ",\"x\":" + deep + "}";
  const std::vector<Case> cases = {
      {"teeth landmarks", "lm/teeth.json",
       "teeth --image " + q(ds / "teeth.png") + " --landmarks {F} --out " + q(d / "out-teeth"),
       "{\"format\":\"innermouth-teeth-landmarks\",\"version\":1,\"points\":" + deep + "}"},
      {"animation landmarks", "lm/anim.json",
       "preview --animation " + q(ds / "animation.glb") + " --landmarks {F} --teeth " + q(ds / "teeth.png") +
           " --teeth-landmarks " + q(ds / "teeth-landmarks.json") + " --syllables " + q(ds / "syllables.txt") +
           " --tongue-db " + q(ds / "tongue-db") + " --wall " + q(ds / "wall.png") + " --size 64x48 --frames 0 --out " +
           q(d / "out-pv1"),
       "{\"x\":" + deep + "}"},
      {"glTF JSON", "anim.gltf",
       "preview --animation {F} --teeth " + q(ds / "teeth.png") + " --teeth-landmarks " +
           q(ds / "teeth-landmarks.json") + " --syllables " + q(ds / "syllables.txt") + " --tongue-db " +
           q(ds / "tongue-db") + " --wall " + q(ds / "wall.png") + " --size 64x48 --frames 0 --out " + q(d / "out-pv2"),
       "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + deep + "}"},
      {"mouth database manifest", "mdb/manifest.json", "db check " + q(d / "mdb"), mtext},
      {"tongue database manifest", "tdb/manifest.json", "plan --syllables " + q(ds / "syllables.txt") +
                                                            " --tongue-db " + q(d / "tdb") + " --json --out " +
                                                            q(d / "out-plan.json"),
       ttext},
      {"eval protocol", "protocol.json", "eval --protocol {F} --out " + q(d / "out-eval"), "{\"x\":" + deep + "}"},
      {"top-level nesting", "lm/top.json",
       "teeth --image " + q(ds / "teeth.png") + " --landmarks {F} --out " + q(d / "out-teeth2"), nested(100000, '{', '}')},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path f = d / c.file;
    write(f, c.text);
    std::string args = c.args;
    for (size_t at; (at = args.find("{F}")) != std::string::npos;) args.replace(at, 3, q(f));
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = im::test::run_cli(args, d);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    // (`db check` lists its problems on stdout and sums them up on stderr.)
    const std::string said = r.err + r.out;
    EXPECT_NE(said.find(f.string()), std::string::npos) << said;
    EXPECT_NE(said.find("nested deeper than 64"), std::string::npos) << said;
    EXPECT_LT(s, 30.0);
    for (const char* out : {"out-teeth", "out-teeth2", "out-pv1", "out-pv2", "out-plan.json", "out-eval"})
      EXPECT_FALSE(fs::exists(d / out)) << out;
  }
}

// Odd arguments and names (issue 15): an unknown command is named as such;
// a negative seed is refused; two frames whose outputs would share a name
// are refused before any frame is written.
TEST(Malformed, OddArgumentsAndOutputNameClashes) {
  im::test::TempDir t("malformed-args");
  const fs::path d = t.path();
  auto r = im::test::run_cli("frobnicate --out x", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("unknown command \"frobnicate\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("render"), std::string::npos) << r.err;  // the commands are listed
  r = im::test::run_cli("make-dataset --seed -1 --out \"" + (d / "ds").string() + "\"", d);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "ds"));

  const fs::path ds = im::test::render_dataset();
  const fs::path frames = d / "frames";
  fs::create_directories(frames);
  const std::string img = (ds / "mouth-db" / "000000.png").string();
  fs::copy_file(img, frames / "a.png");
  fs::copy_file(img, frames / "b.png");
  write(frames / "a.jpg", im::test::slurp(img));  // another file of stem "a" (its content is not read)
  r = im::test::run_cli("detail -q --input \"" + frames.string() + "\" --mask \"" + img + "\" --mouth-db \"" +
                            (ds / "mouth-db").string() + "\" --out \"" + (d / "out").string() + "\"",
                        d);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("a.jpg"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("a.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "out"));
}

// Frame numbers past the documented limit (issue 15): refused at once, in
// one line, through `plan` (a syllable file and a TextGrid), never a
// negative frame count, std::bad_alloc or gigabytes of plan.
TEST(Malformed, FrameNumbersPastTheLimitAreRefused) {
  im::test::TempDir t("malformed-frames");
  const fs::path d = t.path();
  struct Case {
    std::string name, file, text, option;
  };
  const std::string tg_head = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n";
  auto textgrid = [&](double start, double end) {
    return tg_head + "xmin = 0\nxmax = " + std::to_string(end) +
           "\ntiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n"
           "        name = \"phones\"\n        xmin = 0\n        xmax = " + std::to_string(end) +
           "\n        intervals: size = 2\n        intervals [1]:\n            xmin = 0\n            xmax = " +
           std::to_string(start) + "\n            text = \"\"\n        intervals [2]:\n            xmin = " +
           std::to_string(start) + "\n            xmax = " + std::to_string(end) + "\n            text = \"AA1\"\n";
  };
  const std::vector<Case> cases = {
      {"frame 2147483647", "a.txt", "te: 5\nje: 2147483647\n", "--syllables"},
      {"frame 2147483600", "b.txt", "te: 2147483600\n", "--syllables"},
      {"frame 99999999", "c.txt", "te: 99999999\n", "--syllables"},
      {"TextGrid at 1e6 s", "d.TextGrid", textgrid(1e6, 1e6 + 1), "--textgrid"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write(d / c.file, c.text);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = im::test::run_cli("plan " + c.option + " \"" + (d / c.file).string() + "\" --json --out \"" +
                                         (d / "plan.json").string() + "\"",
                                     d);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find((d / c.file).string()), std::string::npos) << r.err;
    // The frame limit, or the TextGrid's own time limit (1,000,000 s) before it.
    EXPECT_TRUE(r.err.find("999999") != std::string::npos || r.err.find("1000000 s") != std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "plan.json"));
  }
  // The last frame allowed plans.
  write(d / "ok.txt", "te: 999998\n");
  const auto r = im::test::run_cli("plan --syllables \"" + (d / "ok.txt").string() + "\" --frames 1000000 --json --out \"" +
                                       (d / "plan.json").string() + "\"",
                                   d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "plan.json"));
}

// Images whose size is known in advance (issue 15): a file that decodes to
// 8192 x 4096 (about 130 KB of PNG, 128 MB of RGBA) is refused from its
// header as a detail query, a mask or a mouth database image, within 64 MB
// of the same command's peak memory on a small wrong-sized image.
TEST(Malformed, WrongSizedImagesAreRefusedFromTheHeader) {
  im::test::TempDir t("malformed-size");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  const std::string db_img = (ds / "mouth-db" / "000000.png").string();
  im::write_image_atomic(d / "big.png", im::Rgba8Image(8192, 4096));
  im::write_image_atomic(d / "small.png", im::Rgba8Image(100, 80));
  ASSERT_LT(fs::file_size(d / "big.png"), 2u << 20);
  // A copy of the mouth database with its first image replaced.
  auto db_with = [&](const std::string& name, const fs::path& img) {
    const fs::path dir = d / name;
    fs::create_directories(dir);
    for (const auto& e : fs::directory_iterator(ds / "mouth-db"))
      if (e.path().filename() != "000000.png") fs::copy_file(e.path(), dir / e.path().filename());  // no links: db check refuses files outside
    fs::copy_file(img, dir / "000000.png");
    return dir;
  };
  const fs::path db_big = db_with("db-big", d / "big.png"), db_small = db_with("db-small", d / "small.png");
  // Peak resident KB of one command (GNU time), its output and exit code.
  auto peak = [&](const std::string& args, int& code, std::string& err) {
    const std::string cmd = "/usr/bin/time -f 'PEAK %M' -o \"" + (d / "time.txt").string() + "\" " +
                            std::string(INNERMOUTH_CLI) + " " + args + " >\"" + (d / "err.txt").string() +
                            "\" 2>&1 </dev/null";  // db check lists its problems on stdout
    const int rc = std::system(cmd.c_str());
    code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    err = im::test::slurp(d / "err.txt");
    const std::string tm = im::test::slurp(d / "time.txt");
    const size_t at = tm.find("PEAK ");
    return at == std::string::npos ? -1L : std::stol(tm.substr(at + 5));
  };
  auto detail = [&](const std::string& input, const std::string& mask) {
    return "detail -q --input \"" + input + "\" --mask \"" + mask + "\" --mouth-db \"" + (ds / "mouth-db").string() +
           "\" --out \"" + (d / "out.png").string() + "\" --cpu";
  };
  struct Case {
    std::string name, big, small;
  };
  const std::vector<Case> cases = {
      {"detail query", detail((d / "big.png").string(), db_img), detail((d / "small.png").string(), db_img)},
      {"detail mask", detail(db_img, (d / "big.png").string()), detail(db_img, (d / "small.png").string())},
      {"mouth database image", "db check \"" + db_big.string() + "\"", "db check \"" + db_small.string() + "\""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    int code = 0, code0 = 0;
    std::string err, err0;
    const long base = peak(c.small, code0, err0);
    const long big = peak(c.big, code, err);
    std::printf("  %s: peak %ld KB refusing 8192x4096, %ld KB refusing 100x80\n", c.name.c_str(), big, base);
    EXPECT_EQ(code0, 1) << err0;
    EXPECT_EQ(code, 1) << err;
    EXPECT_NE(err.find("8192x4096"), std::string::npos) << err;
    ASSERT_GT(base, 0);
    EXPECT_LE(big, base + 64 * 1024) << "KB";
    EXPECT_FALSE(fs::exists(d / "out.png"));
  }
}

// glTF uris outside the asset's folder (issue 15): buffers and images are
// read only from inside it, after "..", percent-decoding (tinygltf decodes
// %2e%2e to ..) and links; the refusal names the uri, in one line.
TEST(Malformed, GltfUrisOutsideTheAssetsFolderAreRefused) {
  im::test::TempDir t("malformed-uri");
  const fs::path d = t.path();
  const fs::path ds = im::test::render_dataset();
  write(d / "outside.bin", std::string(16, '\0'));
  im::write_image_atomic(d / "outside.png", im::Rgba8Image(4, 4));
  fs::create_directories(d / "asset");
  fs::create_symlink(d / "outside.bin", d / "asset" / "link.bin");
  write(d / "asset" / "inside.bin", std::string(16, '\0'));
  auto gltf = [](const std::string& buffer_uri, const std::string& image_uri) {
    std::string j = "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"" + buffer_uri + "\",\"byteLength\":16}]";
    if (!image_uri.empty()) j += ",\"images\":[{\"uri\":\"" + image_uri + "\"}]";
    return j + "}";
  };
  auto q = [](const fs::path& p) { return "\"" + p.string() + "\""; };
  auto run = [&](const std::string& name, const std::string& text) {
    write(d / "asset" / name, text);
    return im::test::run_cli("preview --animation " + q(d / "asset" / name) + " --teeth " + q(ds / "teeth.png") +
                                 " --teeth-landmarks " + q(ds / "teeth-landmarks.json") + " --syllables " +
                                 q(ds / "syllables.txt") + " --tongue-db " + q(ds / "tongue-db") + " --wall " +
                                 q(ds / "wall.png") + " --size 64x48 --frames 0 --out " + q(d / "out"),
                             d);
  };
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"dotdot.gltf", gltf("../outside.bin", "")},
           {"percent.gltf", gltf("%2e%2e/outside.bin", "")},
           {"link.gltf", gltf("link.bin", "")},
           {"image.gltf", gltf("inside.bin", "../outside.png")}}) {
    SCOPED_TRACE(name);
    const auto r = run(name, text);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("outside the asset's folder"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "out"));
  }
  // An absolute uri is joined to the folder by tinygltf, so it names no
  // file there: refused too, in tinygltf's words.
  auto r = run("absolute.gltf", gltf((d / "outside.bin").string(), ""));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(d / "out"));
  // A buffer inside the folder is read (the file then fails for having no mesh, not for its uri).
  r = run("inside.gltf", gltf("inside.bin", ""));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.find("outside"), std::string::npos) << r.err;
}
