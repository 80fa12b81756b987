// Shared pieces of core (issue 10): the one format/version check of every
// manifest reader, and frame ranges in OpenImageIO's sequence syntax.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/frame_range.h"
#include "core/manifest_util.h"
#include "core/problems.h"

using nlohmann::json;

namespace {

std::vector<std::string> check(const json& m, std::initializer_list<int> versions, int* version = nullptr) {
  im::Problems p(im::Problems::Mode::kCollectAll);
  const int v = im::check_format_version(m, "m.json", "innermouth-x", versions, p, "extras.");
  if (version) *version = v;
  return p.lines();
}

}  // namespace

TEST(FormatVersion, TheSameWordsForEveryFault) {
  int v = -1;
  EXPECT_TRUE(check({{"format", "innermouth-x"}, {"version", 2}}, {1, 2}, &v).empty());
  EXPECT_EQ(v, 2);
  EXPECT_TRUE(check({{"format", "innermouth-x"}, {"version", 1u}}, {1}, &v).empty());  // unsigned in JSON
  EXPECT_EQ(v, 1);

  auto lines = check(json::object(), {1, 2}, &v);
  EXPECT_EQ(v, 0);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "m.json: extras.format: missing; expected \"innermouth-x\"");
  EXPECT_EQ(lines[1], "m.json: extras.version: missing; expected 1 or 2");

  lines = check({{"format", "innermouth-y"}, {"version", "1"}}, {1}, &v);
  EXPECT_EQ(v, 0);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "m.json: extras.format: expected \"innermouth-x\", got \"innermouth-y\"");
  EXPECT_EQ(lines[1], "m.json: extras.version: expected 1, got \"1\"");

  lines = check({{"format", "innermouth-x"}, {"version", 3}}, {1, 2, 4}, &v);
  EXPECT_EQ(v, 0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "m.json: extras.version: expected 1, 2 or 4, got 3");

  // A right version under another format is still refused (0).
  lines = check({{"format", 7}, {"version", 1}}, {1}, &v);
  EXPECT_EQ(v, 0);
  ASSERT_EQ(lines.size(), 1u);

  // kThrowFirst: the first problem throws, one line naming the file and the field.
  im::Problems first;
  try {
    im::check_format_version(json{{"version", 1}}, "m.json", "innermouth-x", {1}, first);
    FAIL() << "no throw";
  } catch (const im::InputError& e) {
    EXPECT_STREQ(e.what(), "m.json: format: missing; expected \"innermouth-x\"");
  }
}

TEST(FrameRange, OpenImageIOSequenceSyntax) {
  using V = std::vector<int>;
  EXPECT_EQ(im::parse_frame_range("", 4), (V{0, 1, 2, 3}));
  EXPECT_EQ(im::parse_frame_range("7", 120), (V{7}));
  EXPECT_EQ(im::parse_frame_range("10-13", 120), (V{10, 11, 12, 13}));
  EXPECT_EQ(im::parse_frame_range("1-20x5", 120), (V{1, 6, 11, 16}));
  EXPECT_EQ(im::parse_frame_range("3,7,20-22", 120), (V{3, 7, 20, 21, 22}));
  EXPECT_EQ(im::parse_frame_range("116-", 120), (V{116, 117, 118, 119}));
  EXPECT_EQ(im::parse_frame_range("0-119", 120).size(), 120u);
}

TEST(FrameRange, RefusesWhatIsNotAnAscendingRangeInsideTheAnimation) {
  for (const char* bad : {"5-2", "3,3", "7,3", "abc", "1-", "-3", "1--2", "1,,2", "x", "2.5", " 3"}) {
    SCOPED_TRACE(bad);
    if (std::string(bad) == "1-") {  // "A-" is to the end: fine
      EXPECT_EQ(im::parse_frame_range(bad, 3), (std::vector<int>{1, 2}));
      continue;
    }
    try {
      im::parse_frame_range(bad, 120);
      ADD_FAILURE() << "accepted";
    } catch (const im::UsageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--frames: ", 0), 0u) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
  try {
    im::parse_frame_range("0-120", 120);
    ADD_FAILURE() << "accepted";
  } catch (const im::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("last frame 119"), std::string::npos) << e.what();
  }
}
