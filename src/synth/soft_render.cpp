#include "synth/soft_render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace im::synth {
namespace {


struct Camera {
  glm::vec3 pos, right, up, fwd;  // fwd: viewing direction
  float focal = 1;                // pixels
  float cx = 0, cy = 0;
};

// Frames the face from frame 0: the centre a little above the middle of
// chin and eyes, so forehead, hair and chin fit; the view spans about three
// eye-to-chin heights.
Camera frame_camera(const Animation& a, int frame, int w, int h, const RenderOptions& o) {
  const Landmarks l = a.landmarks(o.follow ? frame : 0);
  const glm::vec3 eyes = (l.eye_left + l.eye_right) * 0.5f;
  const float face_h = std::max(1e-4f, glm::length(eyes - l.chin));
  glm::vec3 centre = l.chin + (eyes - l.chin) * 0.8f;
  if (o.on_mouth && !l.inner_lip.empty()) {
    centre = glm::vec3(0);
    for (const glm::vec3& p : l.inner_lip) centre += p / float(l.inner_lip.size());
  }
  const float dist = 0.9f * face_h / 0.11f;
  const float half = 1.45f * face_h / std::max(0.05f, o.zoom);
  const float yaw = o.orbit_yaw_deg * std::numbers::pi_v<float> / 180,
              pitch = o.orbit_pitch_deg * std::numbers::pi_v<float> / 180;
  const glm::vec3 back(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  Camera c;
  c.pos = centre + back * dist;
  c.fwd = -back;
  c.right = glm::normalize(glm::cross(c.fwd, glm::vec3(0, 1, 0)));
  c.up = glm::cross(c.right, c.fwd);
  c.focal = (0.5f * float(std::min(w, h))) / half * dist;
  c.cx = 0.5f * w;
  c.cy = 0.5f * h;
  return c;
}

glm::vec3 sample_bilinear(const Rgba8Image& t, glm::vec2 uv) {
  const float x = std::clamp(uv.x, 0.0f, 1.0f) * t.width - 0.5f, y = std::clamp(uv.y, 0.0f, 1.0f) * t.height - 0.5f;
  const int x0 = std::clamp(int(std::floor(x)), 0, t.width - 1), y0 = std::clamp(int(std::floor(y)), 0, t.height - 1);
  const int x1 = std::min(x0 + 1, t.width - 1), y1 = std::min(y0 + 1, t.height - 1);
  const float fx = std::clamp(x - float(x0), 0.0f, 1.0f), fy = std::clamp(y - float(y0), 0.0f, 1.0f);
  glm::vec3 out;
  for (int c = 0; c < 3; ++c) {
    const float a = t.at(x0, y0)[c], b = t.at(x1, y0)[c], d = t.at(x0, y1)[c], e = t.at(x1, y1)[c];
    out[c] = (a + (b - a) * fx) * (1 - fy) + (d + (e - d) * fx) * fy;
  }
  return out;
}

}  // namespace

Rgba8Image render_frame(const Animation& a, int frame, int w, int h) { return render_frame(a, frame, w, h, {}); }

Rgba8Image render_frame(const Animation& a, int frame, int w, int h, const RenderOptions& opt) {
  if (w <= 0 || h <= 0 || w > 8192 || h > 8192) throw std::invalid_argument("render_frame: size out of range");
  const int ss = std::clamp(opt.supersample, 1, 4);
  const int W = w * ss, H = h * ss;
  const Camera cam = frame_camera(a, frame, W, H, opt);
  const std::vector<glm::vec3> P = a.positions(frame);
  const std::vector<uint32_t>& T = a.triangles();
  const std::vector<glm::vec2>& UV = a.uvs();
  const Rgba8Image& tex = a.texture();
  const glm::vec3 tint = glm::vec3(a.base_color_factor()) * 255.0f;

  // Smooth normals of this frame's surface.
  std::vector<glm::vec3> N(P.size(), glm::vec3(0));
  for (size_t t = 0; t + 2 < T.size(); t += 3) {
    const glm::vec3 n = glm::cross(P[T[t + 1]] - P[T[t]], P[T[t + 2]] - P[T[t]]);
    for (int k = 0; k < 3; ++k) N[T[t + k]] += n;
  }
  // Key light from the viewer's upper left, a fill from the right, ambient.
  const glm::vec3 key = glm::normalize(glm::vec3(-0.45f, 0.55f, 0.75f)), fill = glm::normalize(glm::vec3(0.7f, 0.0f, 0.6f));
  std::vector<float> shade(P.size()), inner(P.size());
  std::vector<glm::vec3> S(P.size());  // screen x, y, view depth
  for (size_t i = 0; i < P.size(); ++i) {
    const float len = glm::length(N[i]);
    const glm::vec3 n = len > 0 ? N[i] / len : glm::vec3(0, 0, 1);
    shade[i] = 0.36f + 0.62f * std::max(0.0f, glm::dot(n, key)) + 0.16f * std::max(0.0f, glm::dot(n, fill));
    // Inside the mouth: brighter where the cavity wall faces the viewer.
    inner[i] = 0.45f + 0.55f * std::max(0.0f, -glm::dot(n, -cam.fwd));
    const glm::vec3 d = P[i] - cam.pos;
    const float z = glm::dot(d, cam.fwd);
    S[i] = glm::vec3(cam.cx + cam.focal * glm::dot(d, cam.right) / z, cam.cy - cam.focal * glm::dot(d, cam.up) / z, z);
  }

  std::vector<float> zbuf(size_t(W) * H, std::numeric_limits<float>::infinity());
  std::vector<glm::vec3> col(size_t(W) * H, glm::vec3(118.0f));
  const glm::vec3 cavity(74, 22, 28);
  for (size_t t = 0; t + 2 < T.size(); t += 3) {
    const uint32_t i0 = T[t], i1 = T[t + 1], i2 = T[t + 2];
    const glm::vec3 s0 = S[i0], s1 = S[i1], s2 = S[i2];
    if (s0.z <= 1e-4f || s1.z <= 1e-4f || s2.z <= 1e-4f) continue;  // behind the camera
    // Signed area with y up: positive = counter-clockwise = front face.
    const float area = (s1.x - s0.x) * (s0.y - s2.y) - (s2.x - s0.x) * (s0.y - s1.y);
    if (std::abs(area) < 1e-12f) continue;
    const bool front = area > 0;
    const int x0 = std::max(0, int(std::floor(std::min({s0.x, s1.x, s2.x})))),
              x1 = std::min(W - 1, int(std::ceil(std::max({s0.x, s1.x, s2.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({s0.y, s1.y, s2.y})))),
              y1 = std::min(H - 1, int(std::ceil(std::max({s0.y, s1.y, s2.y}))));
    if (x0 > x1 || y0 > y1) continue;
    const float iz0 = 1 / s0.z, iz1 = 1 / s1.z, iz2 = 1 / s2.z;
    const float inv = 1 / ((s1.x - s0.x) * (s2.y - s0.y) - (s2.x - s0.x) * (s1.y - s0.y));
    for (int y = y0; y <= y1; ++y) {
      const float py = y + 0.5f;
      for (int x = x0; x <= x1; ++x) {
        const float px = x + 0.5f;
        // Barycentrics in screen space (either winding).
        const float b1 = ((px - s0.x) * (s2.y - s0.y) - (s2.x - s0.x) * (py - s0.y)) * inv;
        const float b2 = ((s1.x - s0.x) * (py - s0.y) - (px - s0.x) * (s1.y - s0.y)) * inv;
        const float b0 = 1 - b1 - b2;
        if (b0 < 0 || b1 < 0 || b2 < 0) continue;
        // Perspective-correct weights.
        const float w0 = b0 * iz0, w1 = b1 * iz1, w2 = b2 * iz2, ws = w0 + w1 + w2;
        const float z = 1 / ws;
        const size_t pi = size_t(y) * W + x;
        if (z >= zbuf[pi]) continue;
        zbuf[pi] = z;
        const float c0 = w0 / ws, c1 = w1 / ws, c2 = w2 / ws;
        if (front) {
          glm::vec3 base = tint;
          if (!tex.empty()) base = sample_bilinear(tex, UV[i0] * c0 + UV[i1] * c1 + UV[i2] * c2) * glm::vec3(a.base_color_factor());
          col[pi] = base * (shade[i0] * c0 + shade[i1] * c1 + shade[i2] * c2);
        } else {
          col[pi] = cavity * (inner[i0] * c0 + inner[i1] * c1 + inner[i2] * c2);
        }
      }
    }
  }

  Rgba8Image out(w, h);
  const float norm = 1.0f / float(ss * ss);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      glm::vec3 s(0);
      for (int dy = 0; dy < ss; ++dy)
        for (int dx = 0; dx < ss; ++dx) s += col[size_t(y * ss + dy) * W + (x * ss + dx)];
      s *= norm;
      uint8_t* p = out.at(x, y);
      for (int c = 0; c < 3; ++c) p[c] = uint8_t(std::clamp(s[c] + 0.5f, 0.0f, 255.0f));
      p[3] = 255;
    }
  return out;
}

}  // namespace im::synth
