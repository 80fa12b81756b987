// The syllable file reader (src/formats/syllables.h): the paper's "te: 79"
// format, and an error naming line and column for every malformed line.
#include <gtest/gtest.h>

#include "core/error.h"
#include "formats/syllables.h"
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
  expect_error("te: 99999999999\n", "1:5", "too large");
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
