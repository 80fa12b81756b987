// The crop into the mouth database's frame (src/composite/mouth_align.h):
// the similarity follows the database's own frame (manifest version 2), not
// a constant.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "composite/mouth_align.h"

namespace {

glm::vec2 apply(const glm::mat3& m, glm::vec2 p) {
  const glm::vec3 q = m * glm::vec3(p, 1.0f);
  return {q.x, q.y};
}

}  // namespace

TEST(MouthAlign, PutsTheMouthWhereTheDatabaseHasIt) {
  const glm::vec2 centre(613.25f, 402.5f);
  const float half_px = 81.0f, roll = 0.2f;
  for (const im::MouthFrame& fr : {im::MouthFrame{}, im::MouthFrame{100.0f, 71.5f, 45.0f, "elsewhere"}}) {
    SCOPED_TRACE(fr.centre_x);
    const im::composite::MouthAlign a = im::composite::align_mouth(centre, half_px, roll, fr, 241, 201);
    EXPECT_EQ(a.db_width, 241);
    EXPECT_EQ(a.db_height, 201);
    const glm::vec2 c = apply(a.to_db, centre);
    EXPECT_NEAR(c.x, fr.centre_x, 1e-3);
    EXPECT_NEAR(c.y, fr.centre_y, 1e-3);
    EXPECT_NEAR(a.scale, fr.half_width / half_px, 1e-6);
    // The head's up axis, rolled by `roll` in the image, becomes the image's up.
    const glm::vec2 up(std::sin(roll), -std::cos(roll));
    const glm::vec2 u = apply(a.to_db, centre + 10.0f * up) - c;
    EXPECT_NEAR(u.x, 0.0f, 1e-3);
    EXPECT_NEAR(u.y, -10.0f * a.scale, 1e-3);
    // The rest half width spans the database's half width.
    const glm::vec2 side(std::cos(roll), std::sin(roll));
    EXPECT_NEAR(glm::length(apply(a.to_db, centre + half_px * side) - c), fr.half_width, 1e-3);
    const glm::vec2 back = apply(a.to_frame, c);
    EXPECT_NEAR(back.x, centre.x, 1e-3);
    EXPECT_NEAR(back.y, centre.y, 1e-3);
  }
}

TEST(MouthAlign, CropFollowsTheFrame) {
  // A frame-sized image with one bright pixel at the mouth centre: the crop
  // puts it at the database frame's centre, wherever that is.
  im::Rgba8Image frame(320, 240);
  for (size_t i = 0; i < frame.px.size(); i += 4) frame.px[i + 3] = 255;
  const int cx = 150, cy = 110;
  frame.at(cx, cy)[0] = 255;
  const glm::vec2 centre(cx + 0.5f, cy + 0.5f);
  const im::MouthFrame fr{60.5f, 40.5f, 50.0f, ""};
  const auto a = im::composite::align_mouth(centre, 50.0f, 0.0f, fr, 121, 81);  // scale 1
  const im::Rgba8Image crop = im::composite::crop_to_db(frame, a);
  ASSERT_EQ(crop.width, 121);
  ASSERT_EQ(crop.height, 81);
  EXPECT_EQ(crop.at(60, 40)[0], 255);
  EXPECT_EQ(crop.at(61, 40)[0], 0);
  EXPECT_EQ(crop.at(60, 41)[0], 0);
}
