// `innermouth plan` through the real binary: the paper's sentence, the
// combination list, a LibriVox transcript round trip text -> timings file ->
// schedule, and the error paths.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "phonetics/syllables.h"
#include "phonetics/combinations.h"
#include "synth/sentence.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace im {
namespace {

class PlanCli : public ::testing::Test {
 protected:
  test::TempDir dir{"plan"};
  test::CliResult run(const std::string& args) { return test::run_cli(args, dir.path()); }
  fs::path tmp(const std::string& f) { return dir.path() / f; }
};

// The schedule's invariants as the JSON shows them.
void check_schedule(const json& j, int frames) {
  ASSERT_EQ(int(j.at("frames").size()), frames);
  int prev_last = -1;
  for (const auto& c : j.at("combinations")) {
    const std::string name = c.at("name");
    EXPECT_GE(phon::combination_index(name), 0) << name;
    EXPECT_TRUE(name[0] == 'C' || name[0] == 'D') << name;
    const char e = name.back() == ')' ? name[name.rfind('(') - 1] : name.back();
    EXPECT_TRUE(e == 'B' || e == 'D') << name;
    EXPECT_GT(int(c.at("first_frame")), prev_last) << name << ": combinations overlap or go back";
    EXPECT_LE(int(c.at("first_frame")), int(c.at("last_frame")));
    prev_last = c.at("last_frame");
  }
  for (int f = 0; f < frames; ++f) {
    const json& e = j["frames"][size_t(f)];
    EXPECT_EQ(int(e.at("frame")), f);
    EXPECT_EQ(e.at("combination").is_null(), e.at("part") == "none") << f;
  }
}

TEST_F(PlanCli, ListsThe149Combinations) {
  auto r = run("plan --list-combinations");
  ASSERT_EQ(r.code, 0) << r.err;
  std::set<std::string> names;
  std::istringstream in(r.out);
  for (std::string l; std::getline(in, l);) names.insert(l);
  EXPECT_EQ(names.size(), 149u);
  for (const char* n : {"D-A(te)-D", "D-A(je)-B(ta)", "D-A(e)-D", "C(pe)-A(θe)-B(ra)", "C(ke)-D", "D-B(ja)"})
    EXPECT_TRUE(names.count(n)) << n;
}

TEST_F(PlanCli, ThePapersSentenceGivesItsThreeCombinations) {
  std::vector<SyllableLine> v;
  for (const auto& s : synth::demo_sentence()) v.push_back({s.text, s.frame, 0});
  write_syllables(tmp("s.txt"), v);
  auto r = run("plan --syllables " + tmp("s.txt").string() + " --frames " + std::to_string(synth::kFrames) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j.at("combinations").size(), 3u);
  EXPECT_EQ(j["combinations"][0]["name"], "D-A(te)-D");
  EXPECT_EQ(j["combinations"][1]["name"], "D-A(je)-B(ta)");
  EXPECT_EQ(j["combinations"][2]["name"], "D-A(e)-D");
  check_schedule(j, synth::kFrames);
  // The tongue shows (peak) exactly on the visible syllables' frames: te, je, e.
  EXPECT_EQ(j["frames"][size_t(synth::demo_sentence()[1].frame)]["part"], "peak");
  EXPECT_TRUE(j["frames"][0]["combination"].is_null());
  // Without --json: a readable table that names the same combinations.
  r = run("plan --syllables " + tmp("s.txt").string() + " --frames 120");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("D-A(je)-B(ta)"), std::string::npos) << r.out;
}

TEST_F(PlanCli, LibriVoxTranscriptRoundTrip) {
  std::ifstream f("/usr/share/pocketsphinx/test/data/librivox/transcription");
  std::string line;
  ASSERT_TRUE(f && std::getline(f, line)) << "pocketsphinx-testdata is not installed (tools/setup.sh installs it)";
  const size_t a = line.find("<s>") + 3, b = line.find("</s>");
  ASSERT_LT(a, b);
  const std::string text = line.substr(a, b - a);  // "and mister john dashwood had then leisure ..."
  auto r = run("plan --text \"" + text + "\" --json --write-syllables " + tmp("libri.txt").string() + " --out " +
               tmp("from-text.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json from_text = json::parse(test::slurp(tmp("from-text.json")));
  const int frames = from_text.at("frame_count");
  check_schedule(from_text, frames);
  EXPECT_GE(from_text.at("syllables").size(), 25u);
  EXPECT_GE(from_text.at("combinations").size(), 3u);  // "then", "leisure", "to" ... show the tongue
  // The written timings are a valid syllable file and plan to the same schedule.
  const auto syl = load_syllables(tmp("libri.txt"));
  EXPECT_EQ(syl.size(), from_text.at("syllables").size());
  r = run("plan --syllables " + tmp("libri.txt").string() + " --frames " + std::to_string(frames) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json from_file = json::parse(r.out);
  EXPECT_EQ(from_file.at("combinations"), from_text.at("combinations"));
  EXPECT_EQ(from_file.at("frames"), from_text.at("frames"));
}

TEST_F(PlanCli, ARealRecordingAlignedWithPocketsphinx) {
  const std::string wav =
      "/usr/share/pocketsphinx/test/data/librivox/sense_and_sensibility_01_austen_64kb-0880.wav";
  ASSERT_TRUE(fs::exists(wav)) << "pocketsphinx-testdata is not installed (tools/setup.sh installs it)";
  auto r = run("plan --audio " + wav + " --text \"he was not an ill disposed young man\" --frames 90 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  check_schedule(j, 90);
  ASSERT_EQ(j.at("syllables").size(), 9u);  // he was not an ill dis posed young man
  // The recording is 3.0 s: every syllable starts inside it.
  for (const auto& s : j["syllables"]) EXPECT_LT(int(s.at("frame")), 90);
  r = run("plan --audio " + wav);  // --audio needs the words said
  EXPECT_EQ(r.code, 2) << r.err;
  r = run("plan --audio " + tmp("nothing.wav").string() + " --text \"hello\"");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("nothing.wav"), std::string::npos) << r.err;
}

TEST_F(PlanCli, ErrorsNameTheLineAndColumnAndExitCodesMeanSomething) {
  std::ofstream(tmp("bad.txt")) << "te: 5\nqe: 9\n";
  auto r = run("plan --syllables " + tmp("bad.txt").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(tmp("bad.txt").string() + ":2:1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("q"), std::string::npos) << r.err;
  std::ofstream(tmp("late.txt")) << "te: 5\nje: 200\n";
  r = run("plan --syllables " + tmp("late.txt").string() + " --frames 120");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(":2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("past the animation's end"), std::string::npos) << r.err;
  r = run("plan");  // no timings source
  EXPECT_EQ(r.code, 2) << r.err;
  r = run("plan --syllables a.txt --text hello");  // two sources
  EXPECT_EQ(r.code, 2) << r.err;
  r = run("plan --text \"...\"");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("--text"), std::string::npos) << r.err;
  r = run("plan --syllables " + tmp("missing.txt").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("missing.txt"), std::string::npos) << r.err;
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace im
