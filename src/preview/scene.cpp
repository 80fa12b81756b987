#include "preview/scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "phonetics/planner.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"
#include "vk/context.h"

namespace im::preview {

namespace {

constexpr float kOrbitDistance = 7.1f;  // eye distances
constexpr float kOrbitFovDeg = 20.0f;

glm::vec3 centroid(const std::vector<glm::vec3>& v) {
  glm::dvec3 c(0);
  for (const glm::vec3& p : v) c += glm::dvec3(p);
  return glm::vec3(c / double(std::max<size_t>(v.size(), 1)));
}

}  // namespace

Mesh make_wall(const model::TeethModel& teeth, bool upper, float overlap) {
  const model::TeethRowModel& row = upper ? teeth.upper : (teeth.lower.present ? teeth.lower : teeth.upper);
  const float A = row.A, b0 = row.b[0], zc = row.centre_z;
  const float rx = 1.2f * A, rz = 1.1f * b0;
  const float ry = std::max(0.3f, 1.5f * std::max(std::fabs(row.Y1), std::fabs(row.Y0)));
  const float sgn = upper ? 1.0f : -1.0f;  // the dome opens up (palate) or down (floor)
  // theta: angle from the front (+Z) about the arch centre; the shell starts
  // where it is 0.6 b0 in front of the centre (behind the canines) and closes
  // at the back pole, so it never covers the front teeth.
  const float theta0 = std::acos(std::min(1.0f, 0.6f * b0 / rz));
  constexpr int kPhi = 32, kRows = 32, kSkirt = 3;
  Mesh m;
  const int cols = kSkirt + kPhi + 1 + kSkirt;
  for (int r = 0; r <= kRows; ++r) {
    const float theta = theta0 + (std::numbers::pi_v<float> - theta0) * float(r) / kRows;
    const float z = zc + rz * std::cos(theta), scale = std::sin(theta);
    for (int c = 0; c < cols; ++c) {
      glm::vec3 p;
      if (c < kSkirt) {  // the skirt on the -X side, hanging from the rim
        const float h = overlap * float(kSkirt - c) / kSkirt;
        p = {-rx * scale, -sgn * h, z};
      } else if (c <= kSkirt + kPhi) {
        const float phi = std::numbers::pi_v<float> * (1.0f - float(c - kSkirt) / kPhi);  // pi (-X) .. 0 (+X)
        p = {rx * std::cos(phi) * scale, sgn * ry * std::sin(phi) * scale, z};
      } else {
        const float h = overlap * float(c - (kSkirt + kPhi)) / kSkirt;
        p = {rx * scale, -sgn * h, z};
      }
      m.positions.push_back(p);
      m.uvs.push_back({float(c) / float(cols - 1), float(r) / kRows});
    }
  }
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c + 1 < cols; ++c) {
      const uint32_t a = uint32_t(r * cols + c), b = a + 1, d = a + uint32_t(cols), e = d + 1;
      m.indices.insert(m.indices.end(), {a, d, b, b, d, e});
    }
  return m;
}

Scene::Scene(const vk::Context& ctx, const Animation& anim, const model::TeethModel& teeth, const TongueDb& db,
             const phon::Plan& plan, const Rgba8Image& wall, const SceneOptions& opt)
    : ctx_(ctx), anim_(anim), teeth_(teeth), db_(db), plan_(plan), opt_(opt), rig_(anim, opt.rig) {
  if (!teeth.upper.present) throw InputError("teeth: the model has no upper row");
  r_ = std::make_unique<raster::Renderer>(ctx, opt.width, opt.height);
  face_ = r_->add_face(anim);
  mouth_ = std::make_unique<MouthObjects>(*r_, teeth, db, wall, opt.wall_brightness);

  const Landmarks& lm = rig_.landmarks(rig_.rest_frame());
  const model::HeadFrame h = model::head_frame(lm);
  const glm::vec3 c = centroid(lm.inner_lip);
  mouth_centre_head_ = glm::transpose(h.R) * (c - h.origin);
  float lo = 1e30f, hi = -1e30f;
  for (const glm::vec3& p : lm.inner_lip) {
    const float x = glm::dot(p - h.origin, h.R[0]);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  mouth_half_width_ = std::max(1e-6f, (hi - lo) / 2);
}

Scene::~Scene() = default;

Camera Scene::camera(int frame, const View& view) const {
  Camera cam;
  const float aspect = float(opt_.width) / float(opt_.height);
  const float D = rig_.scale();
  if (!view.orbit && anim_.has_camera()) {
    cam.view = glm::inverse(anim_.camera_world(frame));
    const float zfar = anim_.camera_zfar() > 0 ? anim_.camera_zfar() : anim_.camera_znear() * 1e5f;
    cam.proj = glm::perspectiveRH_ZO(anim_.camera_yfov(), aspect, anim_.camera_znear(), zfar);
  } else {
    const int rest = rig_.rest_frame();
    const model::HeadFrame h = model::head_frame(rig_.landmarks(rest));
    const glm::vec3 target = h.origin + h.R * mouth_centre_head_;
    const float yaw = glm::radians(view.yaw_deg), pitch = glm::radians(view.pitch_deg);
    const glm::vec3 dir_head(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
    const glm::vec3 eye = target + h.R * dir_head * (kOrbitDistance * D);
    cam.view = glm::lookAtRH(eye, target, h.R[1]);
    cam.proj = glm::perspectiveRH_ZO(glm::radians(kOrbitFovDeg), aspect, 0.5f * D, 50.0f * D);
  }
  cam.proj[1][1] *= -1.0f;  // Vulkan: y down
  return cam;
}

composite::MouthAlign Scene::align(int frame, const Camera& cam) const {
  const model::HeadFrame h = model::head_frame(rig_.landmarks(frame));
  const glm::vec3 c = h.origin + h.R * mouth_centre_head_;
  const float W = float(opt_.width), H = float(opt_.height);
  auto project = [&](const glm::vec3& p) {
    const glm::vec4 q = cam.clip_from_world() * glm::vec4(p, 1.0f);
    return glm::vec2((q.x / q.w + 1) * 0.5f * W, (q.y / q.w + 1) * 0.5f * H);
  };
  const glm::vec2 centre_px = project(c);
  const glm::vec4 cv = cam.view * glm::vec4(c, 1.0f);
  const float depth = std::max(1e-9f, -cv.z);
  const float f_px = std::fabs(cam.proj[1][1]) * 0.5f * H;
  const float half_px = mouth_half_width_ * f_px / depth;
  const glm::vec2 up = project(c + h.R[1] * (0.5f * rig_.scale())) - centre_px;
  return composite::align_mouth(centre_px, half_px, std::atan2(up.x, -up.y), opt_.mouth_frame, opt_.db_width,
                                opt_.db_height);
}

glm::vec3 Scene::alveolar_in_lower(int frame) const {
  return preview::alveolar_in_lower(teeth_, rig_.upper_world(frame), rig_.lower_world(frame));
}

glm::vec3 alveolar_in_lower(const model::TeethModel& teeth, const glm::mat4& upper, const glm::mat4& lower) {
  // Behind the upper incisors, at the height of their gums' lower third.
  const model::TeethRowModel& up = teeth.upper;
  const float z = up.centre_z + up.b[model::kTeethLayers - 1] - 0.06f;
  const glm::vec3 p_up(0.0f, 0.35f * std::max(0.05f, up.Y1), z);
  const glm::vec4 w = upper * glm::vec4(p_up, 1.0f);
  return glm::vec3(glm::inverse(lower) * w);
}

MouthObjects::MouthObjects(raster::Renderer& r, const model::TeethModel& teeth, const TongueDb& db,
                           const Rgba8Image& wall, float wall_brightness)
    : teeth_(teeth), db_(db), wall_brightness_(wall_brightness) {
  if (!teeth.upper.present) throw InputError("teeth: the model has no upper row");
  tongue_shape_ = model::tongue_shape(teeth);
  darkest_ = db.darkest_set_mean();
  brightest_ = db.brightest_set_mean();
  upper_tex_ = r.add_texture(teeth.upper.texture);
  if (teeth.lower.present) lower_tex_ = r.add_texture(teeth.lower.texture);
  wall_tex_ = r.add_texture(wall);
  wall_upper_ = make_wall(teeth, true);
  wall_lower_ = make_wall(teeth, false);
}

std::optional<model::TongueParams> MouthObjects::draw(raster::Renderer& r, const glm::mat4& clip,
                                                      const glm::mat4& up, const glm::mat4& lo,
                                                      const TongueFrame& tf) {
  raster::DrawStyle teeth;
  teeth.unlit = true;
  teeth.alpha_cutout = true;
  r.draw(teeth_.upper.mesh, clip * up, kIdUpperTeeth, upper_tex_, teeth);
  if (teeth_.lower.present) r.draw(teeth_.lower.mesh, clip * lo, kIdLowerTeeth, lower_tex_, teeth);

  raster::DrawStyle wall;
  wall.unlit = true;
  wall.colour = glm::vec4(glm::vec3(wall_brightness_), 1.0f);
  r.draw(wall_upper_, clip * up, kIdWall, wall_tex_, wall);
  r.draw(wall_lower_, clip * lo, kIdWall, wall_tex_, wall);

  if (tf.image < 0) return std::nullopt;
  auto it = tongue_tex_.find(tf.image);
  if (it == tongue_tex_.end()) {
    Rgba8Image img(db_.width, db_.height);
    std::copy(db_.image(tf.image), db_.image(tf.image) + db_.image_bytes(), img.px.begin());
    it = tongue_tex_.emplace(tf.image, r.add_texture(img)).first;
  }
  const model::TongueParams posed = model::pose_tongue(tongue_shape_, db_.image(tf.image), db_.width, db_.height,
                                                       darkest_, brightest_, tf.curl,
                                                       alveolar_in_lower(teeth_, up, lo));
  raster::DrawStyle ts;
  ts.unlit = true;
  ts.alpha_cutout = true;
  r.draw_tongue(posed, it->second, clip * lo, kIdTongue, ts);
  return posed;
}

SceneFrame Scene::render(int frame, const View& view) {
  const auto t0 = std::chrono::steady_clock::now();
  frame = std::clamp(frame, 0, std::max(0, anim_.frames() - 1));
  SceneFrame out;
  out.frame = frame;
  out.camera = camera(frame, view);
  const glm::mat4 clip = out.camera.clip_from_world();

  raster::DrawStyle face;
  face.unlit = !opt_.lit_face;
  face.ambient = 0.35f;
  face.dark_back_faces = true;
  // glTF's counter-clockwise outside stays counter-clockwise in Vulkan's
  // framebuffer under this y-flipped projection (checked by the tests: the
  // face at rest shows no dark pixel).
  face.outside_clockwise = false;
  r_->draw_face(face_, anim_, frame, clip, kIdFace, face);

  const glm::mat4 up = rig_.upper_world(frame), lo = rig_.lower_world(frame);
  TongueFrame tf;
  if (frame < int(plan_.frames.size())) tf = im::tongue_frame(plan_, db_, frame);
  if (auto posed = mouth_->draw(*r_, clip, up, lo, tf)) {
    out.tongue = *posed;
    out.tongue_image = tf.image;
    out.curl = tf.curl;
  }
  out.upper_tip = rig_.upper_tip(frame);
  out.lower_tip = rig_.lower_tip(frame);
  out.align = align(frame, out.camera);
  out.cpu_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  out.raster = r_->render(opt_.background);
  out.mask.resize(out.raster.ids.size());
  for (size_t i = 0; i < out.mask.size(); ++i) {
    out.mask[i] = is_inner_mouth(out.raster.ids[i]) ? 255 : 0;
    out.mask_pixels += out.mask[i] != 0;
  }
  return out;
}

}  // namespace im::preview
