// Teeth motion (paper 5.1.3, method.md "Teeth", Motion): the upper teeth
// move with the skull and the lower teeth with the chin so that
// |ANS - upper incisor tip| and |chin - lower incisor tip| stay constant
// through the animation, read from the animation's ANS and chin vertices.
//
// Head frame of a frame f (world, metres): origin ANS(f); x = unit(eye_left
// - eye_right); y = unit of (eye midpoint - ANS) made orthogonal to x; z =
// x cross y (toward the viewer). The skull is rigid in it.
//
// Rest frame: the animation frame with the smallest mouth_open_area (the
// first such), where the teeth are closed. There:
//   scale D = |eye_left - eye_right| (metres per eye unit);
//   the upper tip sits on the mouth's centre line, `upper_drop` eye units
//   below the midpoint of the inner-lip loop, `depth_behind_lips` eye units
//   behind the frontmost inner-lip vertex (head-frame z);
//   the lower tip sits `overbite` above and `overjet` behind the upper tip
//   (the rows overlap vertically, the lower incisors behind the upper).
// Offsets o_u = upper tip - ANS and o_l = lower tip - chin are fixed in the
// head frame at rest. Per frame:
//   upper tip(f) = ANS(f) + R_head(f) o_u                    (skull)
//   lower tip(f) = chin(f) + R_head(f) R_x(dphi(f)) o_l      (chin)
// where dphi(f) is the change, from rest, of the angle of (chin - ANS) in the
// head frame's y-z plane (the jaw's opening rotation about the head's x
// axis). Both distances are constant by construction (tested within 1e-4
// relative); the rows' model matrices are
//   upper_world(f) = [R_head | upper tip] * scale(D)
//   lower_world(f) = [R_head R_x(dphi) | lower tip] * scale(D)
// (row space, eye units -> world metres).
#pragma once
#include <glm/glm.hpp>
#include <vector>

#include "formats/animation.h"
#include "model/teeth_model.h"

namespace im::model {

struct RigOptions {
  float upper_drop = 0.045f;        // eye units below the inner-lip midpoint (about 3 mm of incisor shows when the lips part)
  float depth_behind_lips = 0.10f;  // eye units behind the frontmost inner-lip vertex
  float overbite = 0.03f;           // lower tip this far ABOVE the upper tip (rows overlap), eye units
  float overjet = 0.04f;            // lower tip behind the upper tip, eye units
};

struct HeadFrame {
  glm::vec3 origin{0};  // ANS
  glm::mat3 R{1};       // columns x, y, z
};
HeadFrame head_frame(const Landmarks& lm);

class MouthRig {
 public:
  MouthRig() = default;
  MouthRig(const Animation& anim, const RigOptions& opt = {});

  int rest_frame() const { return rest_frame_; }
  float scale() const { return scale_; }  // D, metres per eye unit
  float ans_distance() const { return ans_dist_; }
  float chin_distance() const { return chin_dist_; }
  int frames() const { return int(upper_.size()); }

  glm::vec3 upper_tip(int f) const;
  glm::vec3 lower_tip(int f) const;
  glm::mat4 upper_world(int f) const;  // row space -> world
  glm::mat4 lower_world(int f) const;
  float jaw_angle(int f) const;        // dphi(f), radians
  const Landmarks& landmarks(int f) const;

 private:
  int rest_frame_ = 0;
  float scale_ = 1, ans_dist_ = 0, chin_dist_ = 0;
  std::vector<glm::mat4> upper_, lower_;
  std::vector<float> dphi_;
  std::vector<Landmarks> lm_;
};

}  // namespace im::model
