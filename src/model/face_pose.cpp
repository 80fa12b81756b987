// A filmed face posed from its landmarks (see face_pose.h).
#include "model/face_pose.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <string>

#include "core/error.h"

namespace im::model {

namespace {

// The generic face (face_pose.h), mm, head frame. NaN marks a point that is
// not modelled.
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
struct P3 {
  double x, y, z;
};
// Eyes: outer corner at x = -45, inner at -16.5 (the subject's right eye,
// iBUG 36-41), lids 4 mm above and below at the thirds; mirrored for 42-47.
// Nose: dorsum from the nasion (27) to the tip (30), nostril base 31-35.
// Lips: outer 48-59, inner 60-67 at rest (closed), corners 25 and 21 mm out.
const P3 kFace[68] = {
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 0-3 jaw line
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 4-7
    {0, -70, -10},                                                                    // 8 chin (menton)
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 9-12
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 13-16
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 17-20 brows
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},  // 21-24
    {kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN},                                          // 25-26
    {0, 48, -2},   {0, 36, 4},    {0, 24, 11},   {0, 12, 19},                          // 27-30 nose dorsum
    {-14, 4, 0},   {-7, 1.5, 4},  {0, 0, 0},     {7, 1.5, 4},    {14, 4, 0},          // 31-35 nostril base
    {-45, 45, -28}, {-35.5, 49, -21}, {-26, 49, -16}, {-16.5, 45, -12},               // 36-39
    {-26, 41, -16}, {-35.5, 41, -21},                                                 // 40-41
    {16.5, 45, -12}, {26, 49, -16}, {35.5, 49, -21}, {45, 45, -28},                   // 42-45
    {35.5, 41, -21}, {26, 41, -16},                                                   // 46-47
    {-25, -22, -12}, {-16, -16, -2}, {-6, -13, 3},  {0, -14, 4},  {6, -13, 3},        // 48-52 upper lip
    {16, -16, -2},  {25, -22, -12},                                                   // 53-54
    {16, -28, -3},  {7, -32, 2},    {0, -33, 3},    {-7, -32, 2},  {-16, -28, -3},    // 55-59 lower lip
    {-21, -22, -9}, {-9, -22, 0},   {0, -22, 1},    {9, -22, 0},                      // 60-63 inner upper
    {21, -22, -9},  {9, -22, 0},    {0, -22, 1},    {-9, -22, 0},                     // 64-67 inner lower
};

const glm::dvec3 kHinge(0, 20, -85);  // the temporomandibular joint's axis passes here along x

glm::dvec3 eye_centre(int first) {
  glm::dvec3 c(0);
  for (int i = first; i < first + 6; ++i) c += generic_face_point(i);
  return c / 6.0;
}

cv::Matx33d camera_matrix(const CameraIntrinsics& c) {
  return cv::Matx33d(c.focal_px, 0, c.cx, 0, c.focal_px, c.cy, 0, 0, 1);
}

glm::dmat3 from_cv(const cv::Matx33d& m) {
  glm::dmat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[j][i] = m(i, j);  // glm: [column][row]
  return r;
}

glm::dmat4 rot_x_about(const glm::dvec3& p, double a) {
  const double c = std::cos(a), s = std::sin(a);
  glm::dmat4 R(1.0);
  R[1] = glm::dvec4(0, c, s, 0);
  R[2] = glm::dvec4(0, -s, c, 0);
  glm::dmat4 T(1.0), Ti(1.0);
  T[3] = glm::dvec4(p, 1);
  Ti[3] = glm::dvec4(-p, 1);
  return T * R * Ti;
}

}  // namespace

glm::dvec3 generic_face_point(int i) {
  if (i < 0 || i >= 68 || std::isnan(kFace[i].x))
    throw InputError("generic face: point " + std::to_string(i) + " is not modelled");
  return {kFace[i].x, kFace[i].y, kFace[i].z};
}

double generic_eye_unit_mm() {
  static const double d = glm::length(eye_centre(42) - eye_centre(36));
  return d;
}

const std::vector<int>& pose_points() {
  static const std::vector<int> p = {27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};
  return p;
}

CameraIntrinsics default_camera(int width, int height) {
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.focal_px = double(std::max(width, height));
  c.cx = width * 0.5;
  c.cy = height * 0.5;
  return c;
}

glm::dvec2 FacePose::project(const glm::dvec3& head) const {
  const glm::dvec3 p = to_camera(head);
  return {cam.focal_px * p.x / p.z + cam.cx, cam.focal_px * p.y / p.z + cam.cy};
}

glm::dvec3 FacePose::back_project(glm::dvec2 px, double z_head) const {
  const glm::dvec3 d((px.x - cam.cx) / cam.focal_px, (px.y - cam.cy) / cam.focal_px, 1.0);
  const glm::dmat3 Rt = glm::transpose(R);
  const glm::dvec3 dh = Rt * d, th = Rt * t;
  // head = s dh - th; its z is z_head.
  const double s = std::fabs(dh.z) > 1e-12 ? (z_head + th.z) / dh.z : 0.0;
  return s * dh - th;
}

glm::dvec3 FacePose::angles_deg() const {
  const glm::dvec3 zc = R[2], xc = R[0];  // the head's z and x axes in the camera frame
  const double k = 180.0 / std::numbers::pi;
  return {std::atan2(zc.x, -zc.z) * k, std::atan2(-zc.y, -zc.z) * k, std::atan2(xc.y, xc.x) * k};
}

FacePose estimate_pose(const std::vector<glm::vec2>& lm, const CameraIntrinsics& cam, const FacePose* guess) {
  if (lm.size() != 68) throw InputError("landmarks: expected 68 points, got " + std::to_string(lm.size()));
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (int i : pose_points()) {
    const glm::dvec3 p = generic_face_point(i);
    obj.emplace_back(p.x, p.y, p.z);
    img.emplace_back(lm[i].x, lm[i].y);
  }
  const cv::Matx33d K = camera_matrix(cam);
  cv::Mat rvec, tvec;
  bool ok = false;
  if (guess) {
    cv::Matx33d Rg;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Rg(i, j) = guess->R[j][i];
    cv::Rodrigues(Rg, rvec);
    tvec = (cv::Mat_<double>(3, 1) << guess->t.x, guess->t.y, guess->t.z);
    ok = cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  } else {
    ok = cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP) &&
         cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  }
  if (!ok) throw InputError("landmarks: the head pose could not be fitted (solvePnP failed)");
  cv::Matx33d Rm;
  cv::Rodrigues(rvec, Rm);
  FacePose p;
  p.R = from_cv(Rm);
  p.t = {tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)};
  p.cam = cam;
  if (!(p.t.z > 0)) throw InputError("landmarks: the fitted head lies behind the camera");
  double e2 = 0;
  for (size_t k = 0; k < obj.size(); ++k) {
    const glm::dvec2 q = p.project({obj[k].x, obj[k].y, obj[k].z});
    e2 += (q.x - img[k].x) * (q.x - img[k].x) + (q.y - img[k].y) * (q.y - img[k].y);
  }
  p.rms_px = std::sqrt(e2 / double(obj.size()));
  return p;
}

double jaw_angle(const FacePose& pose, const std::vector<glm::vec2>& lm) {
  const glm::dvec3 chin = pose.back_project(glm::dvec2(lm.at(8)), generic_face_point(8).z);
  const glm::dvec3 v = chin - kHinge;
  return std::atan2(-v.y, v.z);
}

TeethPlacement place_teeth(const teeth::TeethExtraction& photo, float depth_behind_lips) {
  const FacePose pose = estimate_pose(photo.landmarks, default_camera(photo.width, photo.height));
  TeethPlacement p;
  p.depth_behind_lips = depth_behind_lips;
  const double z = generic_face_point(62).z - depth_behind_lips * generic_eye_unit_mm();
  p.upper_tip = pose.back_project(glm::dvec2(photo.upper.tip), z);
  p.lower_tip = photo.lower.found ? pose.back_project(glm::dvec2(photo.lower.tip), z) : p.upper_tip;
  p.photo_jaw = jaw_angle(pose, photo.landmarks);
  return p;
}

TeethPose pose_teeth(const TeethPlacement& place, const FacePose& pose, double jaw) {
  const double E = generic_eye_unit_mm();
  glm::dmat4 cam_from_head(1.0);
  for (int c = 0; c < 3; ++c) cam_from_head[c] = glm::dvec4(pose.R[c], 0);
  cam_from_head[3] = glm::dvec4(pose.t, 1);
  auto row = [&](const glm::dvec3& tip) {
    glm::dmat4 M(1.0);
    M[0][0] = M[1][1] = M[2][2] = E;
    M[3] = glm::dvec4(tip, 1);
    return M;
  };
  TeethPose tp;
  tp.jaw_delta = jaw - place.photo_jaw;
  tp.upper = glm::mat4(cam_from_head * row(place.upper_tip));
  tp.lower = glm::mat4(cam_from_head * rot_x_about(kHinge, tp.jaw_delta) * row(place.lower_tip));
  return tp;
}

glm::mat4 clip_from_camera(const CameraIntrinsics& c, float znear, float zfar) {
  glm::mat4 M(0.0f);
  const float W = float(c.width), H = float(c.height), f = float(c.focal_px);
  M[0][0] = 2 * f / W;
  M[2][0] = 2 * float(c.cx) / W - 1;
  M[1][1] = 2 * f / H;
  M[2][1] = 2 * float(c.cy) / H - 1;
  M[2][2] = zfar / (zfar - znear);
  M[3][2] = -zfar * znear / (zfar - znear);
  M[2][3] = 1;
  return M;
}

}  // namespace im::model
