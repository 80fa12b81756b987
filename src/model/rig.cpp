// Teeth motion (see rig.h).
#include "model/rig.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <numbers>
#include <stdexcept>

#include "core/error.h"

namespace im::model {

namespace {

// Rotation about +X by `a` radians (right-handed), as a 3x3 matrix.
glm::dmat3 rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  // Column-major: columns are the images of the basis vectors.
  return glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, c, s), glm::dvec3(0, -s, c));
}

struct DFrame {
  glm::dvec3 o{0};
  glm::dmat3 R{1};
};

DFrame head_frame_d(const Landmarks& lm) {
  const glm::dvec3 el(lm.eye_left), er(lm.eye_right), ans(lm.ans);
  const glm::dvec3 ex = el - er;
  const double lx = glm::length(ex);
  if (!(lx > 0)) throw InputError(where("animation", "eye_left/eye_right", "the eye landmarks coincide"));
  const glm::dvec3 x = ex / lx;
  glm::dvec3 y = (el + er) * 0.5 - ans;
  y -= x * glm::dot(x, y);
  const double ly = glm::length(y);
  if (!(ly > 0)) throw InputError(where("animation", "ans", "ANS lies on the eye axis"));
  y /= ly;
  const glm::dvec3 z = glm::cross(x, y);
  return {ans, glm::dmat3(x, y, z)};
}

// Angle of (chin - ANS) in the head frame's y-z plane, about +x.
double jaw_phi(const DFrame& h, const glm::dvec3& chin) {
  const glm::dvec3 c = glm::transpose(h.R) * (chin - h.o);
  return std::atan2(c.z, c.y);
}

glm::mat4 model_matrix(const glm::dmat3& R, const glm::dvec3& t, double s) {
  glm::mat4 M(1.0f);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) M[c][r] = float(R[c][r] * s);
  M[3] = glm::vec4(glm::vec3(t), 1.0f);
  return M;
}

}  // namespace

HeadFrame head_frame(const Landmarks& lm) {
  const DFrame d = head_frame_d(lm);
  return {glm::vec3(d.o), glm::mat3(d.R)};
}

MouthRig::MouthRig(const Animation& anim, const RigOptions& opt) {
  const int n = anim.frames();
  if (n < 1) throw InputError(where(anim.source(), "animations", "no frames"));
  lm_.reserve(n);
  for (int f = 0; f < n; ++f) lm_.push_back(anim.landmarks(f));
  // Rest: the first frame of the smallest mouth opening.
  float best = 0;
  for (int f = 0; f < n; ++f) {
    const float a = anim.mouth_open_area(f);
    if (f == 0 || a < best) {
      best = a;
      rest_frame_ = f;
    }
  }
  const Landmarks& rl = lm_[rest_frame_];
  if (rl.inner_lip.empty()) throw InputError(where(anim.source(), "inner_lip", "no inner lip vertices"));
  const DFrame rh = head_frame_d(rl);
  const glm::dmat3 RtT = glm::transpose(rh.R);
  const double D = glm::length(glm::dvec3(rl.eye_left) - glm::dvec3(rl.eye_right));
  scale_ = float(D);

  // The tips at rest, in the head frame (metres, origin ANS).
  glm::dvec3 mid(0);
  double zfront = -1e300;
  for (const glm::vec3& p : rl.inner_lip) {
    const glm::dvec3 q = RtT * (glm::dvec3(p) - rh.o);
    mid += q;
    zfront = std::max(zfront, q.z);
  }
  mid /= double(rl.inner_lip.size());
  const glm::dvec3 up(mid.x, mid.y - double(opt.upper_drop) * D, zfront - double(opt.depth_behind_lips) * D);
  const glm::dvec3 lo = up + glm::dvec3(0, double(opt.overbite) * D, -double(opt.overjet) * D);
  const glm::dvec3 chin_rest = RtT * (glm::dvec3(rl.chin) - rh.o);
  const glm::dvec3 o_u = up;              // upper tip - ANS
  const glm::dvec3 o_l = lo - chin_rest;  // lower tip - chin
  ans_dist_ = float(glm::length(o_u));
  chin_dist_ = float(glm::length(o_l));
  const double phi_rest = jaw_phi(rh, glm::dvec3(rl.chin));

  upper_.resize(n);
  lower_.resize(n);
  dphi_.resize(n);
  for (int f = 0; f < n; ++f) {
    const DFrame h = head_frame_d(lm_[f]);
    double d = jaw_phi(h, glm::dvec3(lm_[f].chin)) - phi_rest;
    while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
    while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
    dphi_[f] = float(d);
    const glm::dmat3 Rl = h.R * rot_x(d);
    const glm::dvec3 ut = h.o + h.R * o_u;
    const glm::dvec3 lt = glm::dvec3(lm_[f].chin) + Rl * o_l;
    upper_[f] = model_matrix(h.R, ut, D);
    lower_[f] = model_matrix(Rl, lt, D);
  }
}

static int clamp_frame(int f, int n) { return std::clamp(f, 0, std::max(0, n - 1)); }

glm::vec3 MouthRig::upper_tip(int f) const { return glm::vec3(upper_.at(clamp_frame(f, frames()))[3]); }
glm::vec3 MouthRig::lower_tip(int f) const { return glm::vec3(lower_.at(clamp_frame(f, frames()))[3]); }
glm::mat4 MouthRig::upper_world(int f) const { return upper_.at(clamp_frame(f, frames())); }
glm::mat4 MouthRig::lower_world(int f) const { return lower_.at(clamp_frame(f, frames())); }
float MouthRig::jaw_angle(int f) const { return dphi_.at(clamp_frame(f, frames())); }
const Landmarks& MouthRig::landmarks(int f) const { return lm_.at(clamp_frame(f, frames())); }

}  // namespace im::model
