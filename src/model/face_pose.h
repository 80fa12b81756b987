// A filmed face posed from its 68 landmarks (issue 13, `innermouth restore`):
// the head's rotation and position from OpenCV's solvePnP against a generic
// 3D face, the jaw's opening, and the two teeth rows placed and moved on them
// as the animation rig does (model/rig.h), with the teeth photo as the rest.
//
// Head frame (millimetres): origin the subnasale (iBUG point 33, a point of
// the skull's soft tissue that speech does not move); x toward the subject's
// left (image right in a frontal photo), y up, z toward the viewer: the
// animation rig's axes. Camera frame: OpenCV's (x right, y down, z forward,
// millimetres); a head point p is at R p + t.
//
// The generic face (generic_face_point): written for this project from
// rounded average adult anthropometry (Farkas' norms, 1994): pupils 63 mm
// apart (one eye unit), eye corners 33 mm (inner) and 90 mm (outer) apart,
// nasion 48 mm and pupils 45 mm above the subnasale, nose tip 19 mm in front
// of it, mouth 50 mm wide with its slit 22 mm below it, chin (menton) 70 mm
// below it. It is an approximation of no one. Only the rigid points are used
// for the pose: the nose (27-35) and the four eye corners (36, 39, 42, 45);
// brows, lids, lips and jaw move with expression and speech.
//
// Camera assumption (when the caller knows no better): a pinhole with square
// pixels, focal length max(width, height) pixels (a 53 degree horizontal
// field of view for 4:3), principal point at the image centre, no
// distortion.
//
// Jaw: the chin (point 8) is carried back into the head frame on the plane
// z = generic chin depth; the jaw angle is the angle of (chin - hinge) about
// the head's x axis, the hinge (temporomandibular joint) at (0, 20, -85) mm.
// The lower row turns about the hinge by the change of that angle from the
// teeth photo's.
#pragma once
#include <array>
#include <glm/glm.hpp>
#include <vector>

#include "model/teeth_model.h"
#include "teeth/teeth.h"

namespace im::model {

// The generic face's point `i` in the head frame, millimetres: defined for
// the chin (8), the nose (27-35), the eyes (36-47) and the lips (48-67);
// InputError for the others (jaw line, brows), which nothing here uses.
glm::dvec3 generic_face_point(int i);
// Its eye distance (centres of 36-41 and 42-47): one eye unit, in mm.
double generic_eye_unit_mm();
// The points the pose is fitted to.
const std::vector<int>& pose_points();

struct CameraIntrinsics {
  double focal_px = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};
CameraIntrinsics default_camera(int width, int height);

struct FacePose {
  glm::dmat3 R{1};  // head -> camera
  glm::dvec3 t{0};  // mm
  CameraIntrinsics cam;
  double rms_px = 0;  // reprojection error over pose_points()
  glm::dvec3 to_camera(const glm::dvec3& head) const { return R * head + t; }
  glm::dvec2 project(const glm::dvec3& head) const;
  // The head-frame point on the plane z = `z_head` (mm) whose image is `px`.
  glm::dvec3 back_project(glm::dvec2 px, double z_head) const;
  // Yaw, pitch, roll in degrees (for reports), 0 for a face looking into
  // the camera: yaw > 0 when the face points toward image right, pitch > 0
  // when it points up the image, roll > 0 when its x axis turns clockwise.
  glm::dvec3 angles_deg() const;
};

// The pose of a face from its 68 landmarks (pixel centres at +0.5): EPnP,
// refined by Levenberg-Marquardt (SOLVEPNP_ITERATIVE), or that alone from
// `guess` (a previous frame's pose, for video). The generic face is not
// scaled: a larger face comes out nearer, which changes no pixel but the
// perspective. Throws InputError when the fit fails or puts the face behind
// the camera.
FacePose estimate_pose(const std::vector<glm::vec2>& lm, const CameraIntrinsics& cam, const FacePose* guess = nullptr);

// The jaw angle of a posed face (radians, about the head's x; larger = more open).
double jaw_angle(const FacePose& pose, const std::vector<glm::vec2>& lm);

// Where the teeth rows sit on a head, from the teeth photo (its landmarks
// posed like any frame): each row's incisor tip carried into the head frame
// on the plane `depth_behind_lips` eye units behind the generic inner lips,
// and the photo's jaw angle.
struct TeethPlacement {
  glm::dvec3 upper_tip{0}, lower_tip{0};  // head frame, mm
  double photo_jaw = 0;
  float depth_behind_lips = 0.10f;        // eye units
};
TeethPlacement place_teeth(const teeth::TeethExtraction& photo, float depth_behind_lips = 0.10f);

// The rows' model matrices in the camera frame (row space, eye units ->
// camera mm), for a frame's pose and jaw angle.
struct TeethPose {
  glm::mat4 upper{1}, lower{1};
  double jaw_delta = 0;  // radians, this frame's jaw angle minus the photo's
};
TeethPose pose_teeth(const TeethPlacement& place, const FacePose& pose, double jaw);

// The Vulkan clip matrix (y down, z in [0, 1]) of the camera for points in
// the camera frame.
glm::mat4 clip_from_camera(const CameraIntrinsics& cam, float znear, float zfar);

}  // namespace im::model
