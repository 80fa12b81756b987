// The syllable file reader (src/phonetics/syllables.h): the paper's "te: 79"
// format, and an error naming line and column for every malformed line.
#include <gtest/gtest.h>

#include "core/error.h"
#include "phonetics/syllables.h"
#include "phonetics/phonemes.h"
#include "synth/sentence.h"
#include "test_support.h"

namespace {

void expect_error(const std::string& text, const std::string& where_, const std::string& part, int frames = 0) {
  try {
    im::parse_syllables(text, "s.txt", frames);
    ADD_FAILURE() << "no error for: " << text;
  } catch (const im::InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("s.txt:" + where_ + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

}  // namespace

TEST(Syllables, PaperFormatCommentsBlankLinesAndUtf8) {
  const auto s = im::parse_syllables("# the paper's example\n\nte: 79\n  θe :85   # dental\r\nnd:90\n", "s.txt");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].text, "te");
  EXPECT_EQ(s[0].frame, 79);
  EXPECT_EQ(s[0].line, 3);
  EXPECT_EQ(s[1].text, "θe");
  EXPECT_EQ(s[1].frame, 85);
  EXPECT_EQ(s[2].text, "nd");  // consonants only is a syllable too
  EXPECT_EQ(s[2].line, 5);
  EXPECT_TRUE(im::parse_syllables("", "s.txt").empty());
  EXPECT_EQ(im::parse_syllables("\xEF\xBB\xBFte: 1", "s.txt").size(), 1u);  // BOM
}

TEST(Syllables, EveryErrorNamesLineAndColumn) {
  expect_error("te: 5\nje 9\n", "2:5", "':'");
  expect_error("te: 5\n: 9\n", "2:1", "empty syllable");
  expect_error("te: 5\nje: x9\n", "2:5", "frame number");
  expect_error("te: 5\nje: 9a\n", "2:6", "frame number");
  expect_error("te: -3\n", "1:5", "negative");
  expect_error("te: 5\nje: 5\n", "2:5", "ascend");
  expect_error("te: 5\nje: 2\n", "2:5", "line 1");
  expect_error("te: 5\nje:\n", "2:4", "missing frame");
  expect_error("t e: 5\n", "1:2", "no spaces");
  expect_error("te: 99999999999\n", "1:5", "past the limit of 999999");
  expect_error("te: 2147483647\n", "1:5", "past the limit of 999999");  // once "the animation has -2147483618 frames"
  expect_error("te: 1000000\n", "1:5", "past the limit of 999999");
  expect_error("te: 5\nje: 120\n", "2:5", "past the animation's end", 120);
  expect_error("te: 5\nθe\xff: 9\n", "2:3", "invalid UTF-8");
  expect_error("te: 5\n\xC0\xAF: 9\n", "2:1", "invalid UTF-8");  // overlong '/'
}

TEST(Syllables, FileRoundTripOfTheDemoSentence) {
  im::test::TempDir t("syl");
  std::vector<im::SyllableLine> v;
  for (const auto& s : im::synth::demo_sentence()) v.push_back({s.text, s.frame, 0});
  im::write_syllables(t.path() / "s.txt", v, "I take a yellow book and");
  const auto back = im::load_syllables(t.path() / "s.txt", im::synth::kFrames);
  ASSERT_EQ(back.size(), v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(back[i].text, v[i].text);
    EXPECT_EQ(back[i].frame, v[i].frame);
  }
  EXPECT_THROW(im::load_syllables(t.path() / "missing.txt"), im::InputError);
}

TEST(Syllables, PhonemesPausesAndPhonemeErrors) {
  const auto s = im::parse_syllable_file("te: 1\nstrɛŋθ: 3\n_: 9\nTH.e: 12\n", "s.txt", 20);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].phonemes.size(), 2u);
  EXPECT_EQ(s[1].phonemes.size(), 6u);
  EXPECT_EQ(im::phon::ascii_spelling(s[1].phonemes), "strength");
  EXPECT_TRUE(s[2].pause);
  EXPECT_TRUE(s[2].phonemes.empty());
  EXPECT_EQ(im::phon::ascii_spelling(s[3].phonemes), "the");
  EXPECT_EQ(s[3].line, 4);
  // Unknown phoneme: the column of the phoneme (characters, not bytes).
  expect_error("te: 5\n  θeq: 9\n", "2:5", "unknown phoneme \"q\" in syllable \"θeq\"");
  expect_error("xe: 5\n", "1:1", "unknown phoneme \"x\"");
  expect_error("te: 5\nte€: 9\n", "2:3", "expected phonemes");
  // A syllable of marks only is empty.
  expect_error("ˈ: 5\n", "1:1", "empty syllable");
  expect_error("te: 5\n..: 9\n", "2:1", "empty syllable");
  // Phoneme errors come before frame errors on the same line.
  expect_error("te: 5\nqe: 2\n", "2:1", "unknown phoneme");
  // The old API checks the same.
  EXPECT_THROW(im::parse_syllables("qe: 1\n", "s.txt"), im::InputError);
}

TEST(Syllables, LinesFromElsewhere) {
  std::vector<im::SyllableLine> v = {{"te", 3, 7}, {"je", 9, 8}};
  const auto s = im::parse_syllable_lines(v, "g.TextGrid", 20);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].line, 8);
  auto err = [&](std::vector<im::SyllableLine> w, int frames, const std::string& start, const std::string& part) {
    try {
      im::parse_syllable_lines(w, "g.TextGrid", frames);
      ADD_FAILURE() << start;
    } catch (const im::InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(start, 0), 0u) << m;
      EXPECT_NE(m.find(part), std::string::npos) << m;
    }
  };
  err({{"te", 3, 7}, {"qe", 9, 8}}, 0, "g.TextGrid:8: syllable \"qe\"", "unknown phoneme \"q\" at character 1");
  err({{"te", 3, 0}, {"je", 2, 0}}, 0, "g.TextGrid: syllable 2:", "must ascend");
  err({{"te", 30, 4}}, 20, "g.TextGrid:4:", "past the animation's end");
  err({{"te", -1, 4}}, 20, "g.TextGrid:4:", "negative");
}
