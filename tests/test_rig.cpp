// Teeth motion (model/rig.h) on the synthetic talking head: the ANS and chin
// distances stay constant, the rest frame is the closed mouth, the lower row
// follows the jaw open, the tips sit behind the lips, and the model matrices
// map row space onto the tips.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "formats/animation.h"
#include "model/rig.h"
#include "synth/head_gltf.h"
#include "synth/sentence.h"
#include "synth/speaker.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

constexpr uint64_t kSeed = 23;

struct Shared {
  im::test::TempDir dir{"rig"};  // removed at exit
  im::Animation anim;
  im::model::MouthRig rig;
};

Shared& shared() {
  static Shared s;
  static const bool made = [] {
    s.anim = im::test::write_and_load_head(
        s.dir.path(), im::synth::make_head(kSeed, im::synth::make_speaker(kSeed), im::synth::demo_sentence(),
                                           im::synth::kFrames, im::synth::kFps));
    s.rig = im::model::MouthRig(s.anim);
    return true;
  }();
  (void)made;
  return s;
}

glm::vec3 to_head(const im::model::HeadFrame& h, glm::vec3 p) { return glm::transpose(h.R) * (p - h.origin); }

int max_open_frame(const im::Animation& a) {
  int best = 0;
  float area = -1;
  for (int f = 0; f < a.frames(); ++f)
    if (a.mouth_open_area(f) > area) area = a.mouth_open_area(f), best = f;
  return best;
}

}  // namespace

TEST(Rig, HeadFrameOrthonormal) {
  const Shared& s = shared();
  for (int f : {0, 37, s.anim.frames() - 1}) {
    const im::Landmarks lm = s.anim.landmarks(f);
    const im::model::HeadFrame h = im::model::head_frame(lm);
    EXPECT_EQ(h.origin, lm.ans);
    const glm::mat3 I = glm::transpose(h.R) * h.R;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(I[c][r], c == r ? 1.0f : 0.0f, 1e-5f) << f;
    EXPECT_NEAR(glm::determinant(h.R), 1.0f, 1e-5f);
    const glm::vec3 x = glm::normalize(lm.eye_left - lm.eye_right);
    EXPECT_NEAR(glm::dot(h.R[0], x), 1.0f, 1e-6f);
    // y points from ANS up toward the eyes, z toward the viewer (the face's front).
    EXPECT_GT(glm::dot(h.R[1], (lm.eye_left + lm.eye_right) * 0.5f - lm.ans), 0.0f);
    EXPECT_GT(to_head(h, lm.ans + h.R[2]).z, 0.0f);
  }
}

TEST(Rig, RestFrameIsTheSmallestOpening) {
  const Shared& s = shared();
  int best = 0;
  for (int f = 1; f < s.anim.frames(); ++f)
    if (s.anim.mouth_open_area(f) < s.anim.mouth_open_area(best)) best = f;
  EXPECT_EQ(s.rig.rest_frame(), best);
  EXPECT_EQ(s.rig.frames(), s.anim.frames());
  const im::Landmarks lm = s.anim.landmarks(best);
  EXPECT_NEAR(s.rig.scale(), glm::length(lm.eye_left - lm.eye_right), 1e-7f);
  EXPECT_EQ(s.rig.jaw_angle(best), 0.0f);
  // The mouth really opens somewhere, and the jaw turns then.
  const int fo = max_open_frame(s.anim);
  EXPECT_GT(s.anim.mouth_open_area(fo), s.anim.mouth_open_area(best));
  EXPECT_GT(std::abs(s.rig.jaw_angle(fo)), 0.02f);
}

TEST(Rig, AnsAndChinDistancesConstantEveryFrame) {
  const Shared& s = shared();
  ASSERT_GT(s.rig.ans_distance(), 0.0f);
  ASSERT_GT(s.rig.chin_distance(), 0.0f);
  double worst_u = 0, worst_l = 0;
  for (int f = 0; f < s.anim.frames(); ++f) {
    const im::Landmarks lm = s.anim.landmarks(f);
    const double du = glm::length(glm::dvec3(lm.ans) - glm::dvec3(s.rig.upper_tip(f)));
    const double dl = glm::length(glm::dvec3(lm.chin) - glm::dvec3(s.rig.lower_tip(f)));
    worst_u = std::max(worst_u, std::abs(du / s.rig.ans_distance() - 1));
    worst_l = std::max(worst_l, std::abs(dl / s.rig.chin_distance() - 1));
    // The rig's landmarks are the animation's.
    EXPECT_EQ(s.rig.landmarks(f).chin, lm.chin);
  }
  std::printf("[ info ] |ANS-upper| %.5f m, |chin-lower| %.5f m, worst relative deviations %.2e / %.2e\n",
              s.rig.ans_distance(), s.rig.chin_distance(), worst_u, worst_l);
  EXPECT_LT(worst_u, 1e-4);
  EXPECT_LT(worst_l, 1e-4);
}

TEST(Rig, TipsBehindTheLipsAtRestAndLowerOpensWithTheMouth) {
  const Shared& s = shared();
  const im::model::RigOptions opt;
  const int r = s.rig.rest_frame();
  const im::Landmarks lm = s.anim.landmarks(r);
  const im::model::HeadFrame h = im::model::head_frame(lm);
  float zfront = -1e9f, ymid = 0, xmid = 0;
  for (const glm::vec3& p : lm.inner_lip) {
    const glm::vec3 q = to_head(h, p);
    zfront = std::max(zfront, q.z);
    ymid += q.y / float(lm.inner_lip.size());
    xmid += q.x / float(lm.inner_lip.size());
  }
  const float D = s.rig.scale();
  const glm::vec3 u = to_head(h, s.rig.upper_tip(r)), l = to_head(h, s.rig.lower_tip(r));
  EXPECT_LT(u.z, zfront);
  EXPECT_LT(l.z, zfront);
  EXPECT_NEAR(u.z, zfront - opt.depth_behind_lips * D, 1e-6f);
  EXPECT_NEAR(u.y, ymid - opt.upper_drop * D, 1e-6f);
  EXPECT_NEAR(u.x, xmid, 1e-6f);
  // Overbite and overjet at rest: the lower tip above and behind the upper.
  EXPECT_NEAR(l.y - u.y, opt.overbite * D, 1e-6f);
  EXPECT_NEAR(u.z - l.z, opt.overjet * D, 1e-6f);
  EXPECT_NEAR(l.x, u.x, 1e-6f);

  // At the widest opening the lower tip is far below the upper one.
  const int fo = max_open_frame(s.anim);
  const float gap_rest = glm::length(s.rig.lower_tip(r) - s.rig.upper_tip(r));
  const float gap_open = glm::length(s.rig.lower_tip(fo) - s.rig.upper_tip(fo));
  std::printf("[ info ] rest frame %d, widest frame %d: tip gap %.2f -> %.2f mm, jaw %.2f deg\n", r, fo, gap_rest * 1e3,
              gap_open * 1e3, s.rig.jaw_angle(fo) * 180 / std::numbers::pi);
  EXPECT_GT(gap_open, gap_rest + 0.05f * D);
  const im::model::HeadFrame ho = im::model::head_frame(s.anim.landmarks(fo));
  EXPECT_LT(to_head(ho, s.rig.lower_tip(fo)).y, to_head(ho, s.rig.upper_tip(fo)).y - 0.03f * D);
  // The upper tip is fixed in the skull.
  const glm::vec3 uo = to_head(ho, s.rig.upper_tip(fo));
  EXPECT_NEAR(glm::length(uo - u), 0.0f, 1e-6f);
}

TEST(Rig, WorldMatricesMapRowSpaceOntoTheTips) {
  const Shared& s = shared();
  const float D = s.rig.scale();
  for (int f = 0; f < s.anim.frames(); f += 7) {
    const glm::mat4 U = s.rig.upper_world(f), L = s.rig.lower_world(f);
    const glm::vec3 uo(U * glm::vec4(0, 0, 0, 1)), lo(L * glm::vec4(0, 0, 0, 1));
    EXPECT_NEAR(glm::length(uo - s.rig.upper_tip(f)), 0.0f, 1e-7f) << f;
    EXPECT_NEAR(glm::length(lo - s.rig.lower_tip(f)), 0.0f, 1e-7f) << f;
    const im::model::HeadFrame h = im::model::head_frame(s.anim.landmarks(f));
    for (int c = 0; c < 3; ++c) {
      // Upper: the head frame's axes scaled by D (one eye unit).
      EXPECT_NEAR(glm::length(glm::vec3(U[c])), D, 1e-6f);
      EXPECT_NEAR(glm::length(glm::vec3(L[c])), D, 1e-6f);
      EXPECT_NEAR(glm::length(glm::vec3(U[c]) / D - h.R[c]), 0.0f, 1e-5f) << f << " axis " << c;
    }
    // Lower: the head frame turned about its x axis by the jaw angle.
    const float a = s.rig.jaw_angle(f);
    const glm::vec3 ly = glm::vec3(L[1]) / D;
    EXPECT_NEAR(glm::dot(glm::vec3(L[0]) / D, h.R[0]), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::dot(ly, h.R[1]), std::cos(a), 1e-5f);
    EXPECT_NEAR(glm::dot(ly, h.R[2]), std::sin(a), 1e-5f);
    // One eye unit along row-space X is the eye distance in the world.
    EXPECT_NEAR(glm::length(glm::vec3(U * glm::vec4(1, 0, 0, 1)) - uo), D, 1e-6f);
  }
  // An out-of-range frame is clamped.
  EXPECT_EQ(s.rig.upper_tip(-3), s.rig.upper_tip(0));
  EXPECT_EQ(s.rig.upper_tip(100000), s.rig.upper_tip(s.anim.frames() - 1));
}

TEST(Rig, LowerRowTurnsWithTheJaw) {
  // The synthetic head's jaw is node 2 (face, head, jaw): a point carried
  // rigidly by it is M_jaw(f) M_jaw(rest)^-1 p. The rule reads the jaw angle
  // from (chin - ANS) in the head frame rather than about the jaw's pivot, so
  // the lower row follows the jaw closely, not exactly.
  const Shared& s = shared();
  const im::Animation& a = s.anim;
  const int r = s.rig.rest_frame();
  const glm::mat4 back = glm::inverse(a.node_world(2, r));
  const glm::mat4 L0 = s.rig.lower_world(r);
  const float D = s.rig.scale();
  float worst_tip = 0, worst_edge = 0, worst_angle = 0;
  for (int f = 0; f < a.frames(); ++f) {
    const glm::mat4 J = a.node_world(2, f) * back;
    // The jaw's own opening, relative to the skull (head node 1), about x.
    const glm::mat3 Jh = glm::mat3(glm::inverse(a.node_world(1, f))) * glm::mat3(a.node_world(2, f)) *
                         glm::mat3(glm::inverse(a.node_world(2, r))) * glm::mat3(a.node_world(1, r));
    worst_angle = std::max(worst_angle, std::abs(std::atan2(Jh[1][2], Jh[1][1]) - s.rig.jaw_angle(f)));
    const glm::mat4 L = s.rig.lower_world(f);
    // The tip and a point at the row's side (0.3 eye units left, 0.3 back).
    const glm::vec4 tip(0, 0, 0, 1), side(0.3f, 0, -0.3f, 1);
    worst_tip = std::max(worst_tip, glm::length(glm::vec3(L * tip) - glm::vec3(J * (L0 * tip))) / D);
    worst_edge = std::max(worst_edge, glm::length(glm::vec3(L * side) - glm::vec3(J * (L0 * side))) / D);
  }
  std::printf("[ info ] lower row vs the rigid jaw: tip %.4f, side %.4f eye units, angle %.3f deg at worst\n", worst_tip,
              worst_edge, worst_angle * 180 / std::numbers::pi);
  EXPECT_LT(worst_tip, 0.02f);
  EXPECT_LT(worst_edge, 0.02f);
}
