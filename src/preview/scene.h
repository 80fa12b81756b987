// The inner-mouth scene of one animation (issue 5 items 4-5): the glTF face
// (morphed and skinned on the GPU) in front of the quasi-3D teeth, the
// tongue and the inner-mouth wall, rasterised offscreen on Vulkan. Each
// frame yields colour, depth, object ids, the inner-mouth mask (where teeth,
// tongue or wall show between the lips) and the similarity transform that
// crops and aligns the mouth to the mouth database's frame (and back).
//
// Objects and their ids (Frame::ids): 1 face, 2 upper teeth, 3 lower teeth,
// 4 tongue, 5 wall; 0 nothing. Mask: ids 2-5.
//
// Camera: the glTF's camera when the file has one and no view is asked for
// (its yfov, znear and zfar, or znear x 1e5 when it has none; the aspect
// ratio is the output's);
// otherwise an orbit camera aimed at the rest-frame mouth centre: at yaw =
// pitch = 0 it looks at the face along -Z of the head's rest frame from 7.1
// eye distances (vertical field of view 20 degrees: 2.5 eye distances fill
// the image height); yaw (degrees, positive moves the camera toward the
// subject's left, +X) and pitch (positive moves it up, looking down) orbit it
// about the mouth centre. The camera does not follow the head.
//
// Mouth alignment (composite/mouth_align.h): per frame, the mouth centre is
// the rest-frame inner-lip midpoint carried rigidly by the head; its
// projection maps to the mouth database's frame centre (SceneOptions::
// mouth_frame, from the database's manifest); the scale makes the rest mouth
// half-width (3D, half the distance between the inner-lip loop's extreme
// vertices along the head's x axis) the frame's half width at the centre's
// depth; the rotation undoes the head's roll in the image (the projected
// head y axis becomes vertical).
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "composite/mouth_align.h"
#include "core/image.h"
#include "formats/animation.h"
#include "model/rig.h"
#include "model/teeth_model.h"
#include "model/tongue_model.h"
#include "mouthdb/mouth_db.h"
#include "raster/raster.h"
#include "tonguedb/schedule.h"

namespace im {
struct TongueDb;
namespace phon {
struct Plan;
}
namespace vk {
class Context;
}
}  // namespace im

namespace im::preview {

enum ObjectId : uint32_t { kIdNone = 0, kIdFace = 1, kIdUpperTeeth = 2, kIdLowerTeeth = 3, kIdTongue = 4, kIdWall = 5 };
inline bool is_inner_mouth(uint32_t id) { return id >= kIdUpperTeeth && id <= kIdWall; }

struct View {
  bool orbit = false;  // false: the glTF camera when there is one, else the orbit camera at 0, 0
  float yaw_deg = 0, pitch_deg = 0;
};

struct Camera {
  glm::mat4 view{1}, proj{1};  // proj: Vulkan clip (y down, z in [0, 1])
  glm::mat4 clip_from_world() const { return proj * view; }
};

struct SceneOptions {
  int width = 1280, height = 720;
  model::RigOptions rig;
  glm::vec4 background{0.5f, 0.5f, 0.5f, 1.0f};
  float wall_brightness = 0.55f;  // the wall texture is darkened by this (the cavity is in shade)
  bool lit_face = true;            // headlight on the face (its texture has no shading)
  // The mouth database's image size and frame the mouth is aligned to.
  int db_width = 241, db_height = 201;
  MouthFrame mouth_frame;
};

struct SceneFrame {
  int frame = 0;
  raster::Frame raster;            // colour, ids, depth, gpu_ms
  std::vector<uint8_t> mask;       // width * height, 255 where is_inner_mouth(id)
  int mask_pixels = 0;
  composite::MouthAlign align;
  Camera camera;
  int tongue_image = -1;           // index in the tongue database, -1: none shown
  bool curl = false;
  model::TongueParams tongue{};
  glm::vec3 upper_tip{0}, lower_tip{0};  // world
  double cpu_ms = 0;               // host time of the frame's setup (poses, uploads), excluding the GPU wait
};

// The two halves of the inner-mouth wall, in their row's space (eye
// units): the upper (palate, cheeks, back; moves with the skull) and the
// lower (floor, cheeks, back; moves with the jaw). Each is half of an
// ellipsoid shell about the teeth arch's centre (X 1.2 A, Z 1.1 b0, height
// max(0.3, 1.5 x the row's texture height)), cut off 0.6 b0 in front of the
// centre so that it never covers the front teeth, with a skirt of `overlap`
// eye units toward the other half so that no gap shows while the jaw opens.
// uv in [0, 1].
Mesh make_wall(const model::TeethModel& teeth, bool upper, float overlap = 0.25f);

// Behind the upper incisors (the tongue tip's contact point) in the lower
// row's space, for the rows' model matrices `upper` and `lower`.
glm::vec3 alveolar_in_lower(const model::TeethModel& teeth, const glm::mat4& upper, const glm::mat4& lower);

// The inner mouth's objects in one renderer: the two teeth rows, the two
// wall halves and the tongue (its textures added on first use), drawn for
// the rows' model matrices. Shared by the animation's Scene and the filmed
// face of `restore` (pipeline/restore_job.h). Keeps references to `teeth`
// and `db`.
class MouthObjects {
 public:
  MouthObjects(raster::Renderer& r, const model::TeethModel& teeth, const TongueDb& db, const Rgba8Image& wall,
               float wall_brightness);
  // Draws the rows and the wall under `clip` (clip from world) with the
  // rows' model matrices (row space -> world), and the tongue when
  // tf.image >= 0: its posed parameters, else nullopt.
  std::optional<model::TongueParams> draw(raster::Renderer& r, const glm::mat4& clip, const glm::mat4& upper,
                                          const glm::mat4& lower, const TongueFrame& tf);
  const model::TongueShape& tongue_shape() const { return tongue_shape_; }
  double darkest_mean() const { return darkest_; }
  double brightest_mean() const { return brightest_; }

 private:
  const model::TeethModel& teeth_;
  const TongueDb& db_;
  float wall_brightness_;
  model::TongueShape tongue_shape_;
  double darkest_ = 0, brightest_ = 0;
  int upper_tex_ = -1, lower_tex_ = -1, wall_tex_ = -1;
  Mesh wall_upper_, wall_lower_;
  std::map<int, int> tongue_tex_;  // database image -> renderer texture
};

class Scene {
 public:
  // Keeps references to everything given; they must outlive the scene.
  Scene(const vk::Context& ctx, const Animation& anim, const model::TeethModel& teeth, const TongueDb& tongue_db,
        const phon::Plan& plan, const Rgba8Image& wall, const SceneOptions& opt = {});
  ~Scene();

  SceneFrame render(int frame, const View& view);
  Camera camera(int frame, const View& view) const;
  composite::MouthAlign align(int frame, const Camera& cam) const;

  const model::MouthRig& rig() const { return rig_; }
  const model::TongueShape& tongue_shape() const { return mouth_->tongue_shape(); }
  double darkest_mean() const { return mouth_->darkest_mean(); }
  double brightest_mean() const { return mouth_->brightest_mean(); }
  // The alveolar point (behind the upper incisors) in the lower row space at a frame.
  glm::vec3 alveolar_in_lower(int frame) const;

 private:
  const vk::Context& ctx_;
  const Animation& anim_;
  const model::TeethModel& teeth_;
  const TongueDb& db_;
  const phon::Plan& plan_;
  SceneOptions opt_;
  model::MouthRig rig_;
  std::unique_ptr<raster::Renderer> r_;
  int face_ = -1;
  std::unique_ptr<MouthObjects> mouth_;
  glm::vec3 mouth_centre_head_{0};  // rest inner-lip midpoint in the rest head frame
  float mouth_half_width_ = 0;      // metres
};

}  // namespace im::preview
