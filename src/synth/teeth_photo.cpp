// The synthetic teeth photo. The face is laid out in "reference" coordinates
// for a 600x800 image and scaled to the requested size. Every shape has a
// region id (classify); pixels whose corners and centre fall in one region
// take one shading sample, the others (edges) and the eye and mouth boxes are
// supersampled 4x4, so edges are anti-aliased without blurring texture.
#include "synth/teeth_photo.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

#include "synth/rng.h"

namespace im::synth {
namespace {


float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
float smooth(float e0, float e1, float x) {
  const float t = clampf((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}
float sq(float v) { return v * v; }
float gauss(float d, float sigma) { return std::exp(-sq(d / sigma)); }
Rgb mul(Rgb c, float k) { return {c[0] * k, c[1] * k, c[2] * k}; }
Rgb mul(Rgb c, Rgb k) { return {c[0] * k[0], c[1] * k[1], c[2] * k[2]}; }
Rgb add(Rgb c, float k) { return {c[0] + k, c[1] + k, c[2] + k}; }
Rgb mix(Rgb a, Rgb b, float t) {
  return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}

enum Region : int {
  kBackground = 0, kHair, kEar, kNeck, kSkin, kNostril, kSclera, kIris, kPupil, kCatchlight, kLashLine,
  kUpperLip, kLowerLip, kCavity, kUpperGum, kLowerGum,
  kUpperTooth = 32,  // + 6 * (side > 0) + k
  kLowerTooth = 48,
};

struct Tooth {
  float u0, u1, c, hw;    // extent along x, centre, half width
  float tc, crown;        // incisal edge level at the tooth centre, crown height
  float apex, pap_m, pap_d;  // gum line at the centre, papilla tips mesial / distal
  float rm, rd;           // incisal corner radii (fractions of hw)
  int k, side;            // 0 central incisor .. 5 molar; -1 image left, +1 right
  bool upper;
  Rgb shade;              // per-tooth colour factor
};

struct Hit {
  int id = kBackground;
  const Tooth* tooth = nullptr;
  float td = 0, v = 0;  // tooth: signed distal coordinate in [-1, 1], 0 at the gum .. 1 at the edge
};

class Face {
 public:
  Face(uint64_t seed, const Speaker& sp) : sp_(sp), seed_(seed) {
    Rng r(seed_for(seed, 30));
    fx = 300.0f + float(r.uniform(-5, 5));
    eye_y = 282.0f + float(r.uniform(-5, 5));
    eye_hd = 105.0f * float(1.0 + r.uniform(-0.03, 0.03));
    ew = 46.0f * float(1.0 + r.uniform(-0.04, 0.04));
    eh_up = 15.5f * float(1.0 + r.uniform(-0.06, 0.06));
    eh_lo = 10.5f * float(1.0 + r.uniform(-0.06, 0.06));
    iris_r = 18.5f;
    gaze = float(r.uniform(-2, 2));
    jy = eye_y + 40.0f;
    rx = 232.0f * float(1.0 + r.uniform(-0.03, 0.03));
    mx = fx + float(r.uniform(-2, 2));
    my = eye_y + 271.0f + float(r.uniform(-4, 4));
    chin_y = my + 178.0f;
    ry_low = chin_y - jy;
    ry_top = jy + 40.0f;
    nose_tip_y = eye_y + 148.0f;
    subnasale_y = eye_y + 165.0f;
    ala = 49.0f * float(1.0 + r.uniform(-0.04, 0.04));
    gap = float(r.uniform(5.0, 7.5));
    w_o = 113.0f * float(1.0 + r.uniform(-0.03, 0.03));
    w_i = w_o - 12.0f;
    h_iu = 48.0f + float(r.uniform(-1.5, 1.5));
    h_ou = h_iu + 19.0f + float(r.uniform(-2, 2));
    h_il = 50.0f + float(r.uniform(-1.5, 1.5));
    h_ol = h_il + 25.0f + float(r.uniform(-2, 2));
    hair_wave = float(r.uniform(0, 6.28));
    smile_h = float(r.uniform(3.0, 6.0));
    make_teeth(r);
  }

  // ---- shapes ------------------------------------------------------------
  float face_half_width(float Y) const {
    if (Y < jy) {
      const float t = (Y - jy) / ry_top;
      return t <= -1.0f ? -1.0f : rx * std::sqrt(1.0f - t * t);
    }
    const float sn = (Y - jy) / ry_low;
    if (sn >= 1.0f) return -1.0f;
    const float cs = std::sqrt(1.0f - sn * sn);
    return rx * cs * (1.0f - 0.24f * sn * sn * sn * sn);
  }
  bool in_face(float X, float Y) const { return std::fabs(X - fx) < face_half_width(Y); }

  // Eye: a in [-1, 1], -1 inner corner, +1 outer corner.
  float eye_cx(int side) const { return fx + float(side) * eye_hd; }
  float eye_a(float X, int side) const { return (X - eye_cx(side)) / ew * float(side); }
  float eye_base(float a) const { return eye_y - 0.5f - 1.5f * a; }
  float eye_upper(float a) const { return eye_base(a) - eh_up * (1.0f - a * a) * (1.0f - 0.15f * a); }
  float eye_lower(float a) const { return eye_base(a) + eh_lo * (1.0f - a * a) * (1.0f + 0.12f * a); }
  float eye_X(float a, int side) const { return eye_cx(side) + a * ew * float(side); }

  // Brow: b in [0, 1] inner to outer.
  float brow_X(float b, int side) const {
    const float xi = eye_cx(side) - float(side) * ew * 0.92f, xo = eye_cx(side) + float(side) * (ew + 14.0f);
    return xi + b * (xo - xi);
  }
  float brow_b(float X, int side) const {
    const float xi = brow_X(0, side), xo = brow_X(1, side);
    return (X - xi) / (xo - xi);
  }
  float brow_y(float b) const {
    return eye_y - 37.0f - 13.0f * std::sin(std::numbers::pi_v<float> * std::pow(clampf(b, 0, 1), 1.6f)) + 5.0f * b;
  }
  float brow_th(float b) const { return 15.0f * (1.0f - 0.6f * b); }

  // Lips: u = X - mx. The corners are pulled up a little (smile).
  float smile(float u) const { return -smile_h * sq(sq(std::min(1.0f, std::fabs(u) / w_o))); }
  float lip_outer_upper(float u) const {
    const float a = std::fabs(u) / w_o;
    if (a >= 1.0f) return my + smile(u);
    const float bow = 1.0f + 0.08f * gauss(a - 0.19f, 0.1f) - 0.07f * gauss(a, 0.07f);
    return my + smile(u) - h_ou * std::pow(1.0f - std::pow(a, 2.2f), 0.6f) * bow;
  }
  float lip_outer_lower(float u) const {
    const float a = std::fabs(u) / w_o;
    if (a >= 1.0f) return my + smile(u);
    return my + smile(u) + h_ol * std::pow(1.0f - std::pow(a, 2.3f), 0.6f);
  }
  float lip_inner_upper(float u) const {
    const float a = std::fabs(u) / w_i;
    if (a >= 1.0f) return my + smile(u);
    return my + smile(u) - h_iu * std::pow(1.0f - a * a, 0.55f);
  }
  float lip_inner_lower(float u) const {
    const float a = std::fabs(u) / w_i;
    if (a >= 1.0f) return my + smile(u);
    return my + smile(u) + h_il * std::pow(1.0f - a * a, 0.62f);
  }

  float tip_upper(float u) const { return my - gap * 0.5f - 10.0f * sq(u / 100.0f); }
  float tip_lower(float u) const { return my + gap * 0.5f + 7.0f * sq(u / 100.0f); }

  // Incisal edge drop (toward the gum) of a tooth at distal coordinate td.
  static float corner_drop(const Tooth& t, float td) {
    const float r = td < 0 ? t.rm : t.rd, q = std::fabs(td);
    if (q <= 1.0f - r) return 0.0f;
    const float d = std::min(1.0f, (q - (1.0f - r)) / r);
    return 1.3f * r * t.hw * (1.0f - std::sqrt(std::max(0.0f, 1.0f - d * d)));
  }
  static float edge_drop(const Tooth& t, float td) {
    float d = corner_drop(t, td);
    if (t.k == 2) d += 0.28f * t.crown * std::pow(std::fabs(td + 0.05f), 1.35f);
    if (t.k >= 3) d += 0.10f * t.crown * td * td;
    return d;
  }
  static float cervical(const Tooth& t, float td) {
    const float pap = td < 0 ? t.pap_m : t.pap_d;
    return t.apex + (pap - t.apex) * std::pow(std::min(1.0f, std::fabs(td)), 2.4f);
  }

  const Tooth* find_tooth(bool upper, float X) const {
    const std::vector<Tooth>& row = upper ? upper_ : lower_;
    for (const Tooth& t : row)
      if (X >= t.u0 && X < t.u1) return &t;
    return nullptr;
  }

  // ---- classification ------------------------------------------------------
  Hit classify(float X, float Y) const {
    Hit h;
    const bool face = in_face(X, Y);
    if (!face) {
      if (hair_depth(X, Y) > 0.0f) { h.id = kHair; return h; }
      const float ex = (std::fabs(X - fx) - (rx - 6.0f)) / 26.0f, ey = (Y - (eye_y + 48.0f)) / 62.0f;
      if (ex * ex + ey * ey < 1.0f && Y > eye_y - 30.0f) { h.id = kEar; return h; }
      if (Y > jy + 120.0f && std::fabs(X - fx) < 150.0f + 0.6f * std::max(0.0f, Y - 730.0f)) { h.id = kNeck; return h; }
      return h;
    }
    if (hair_at(X, Y)) { h.id = kHair; return h; }
    // Eyes.
    if (std::fabs(Y - eye_y) < 30.0f) {
      const int side = X < fx ? -1 : 1;
      const float a = eye_a(X, side);
      if (std::fabs(a) < 1.0f) {
        const float yu = eye_upper(a), yl = eye_lower(a);
        if (Y > yu && Y < yl) {
          const float cx = eye_cx(side) + gaze, cy = eye_y + 1.5f;
          const float d = std::hypot(X - cx, Y - cy);
          if (std::hypot(X - (cx - 6.0f), Y - (cy - 5.5f)) < 2.9f) h.id = kCatchlight;
          else if (d < 6.5f) h.id = kPupil;
          else if (d < iris_r) h.id = kIris;
          else h.id = kSclera;
          return h;
        }
        const float lt = 0.8f + 3.0f * std::sqrt(1.0f - a * a);
        if (Y <= yu && Y > yu - lt) { h.id = kLashLine; return h; }
      }
    }
    // Nostrils.
    for (int side = -1; side <= 1; side += 2) {
      const float nx = (X - (fx + float(side) * 17.0f)) / 10.5f, ny = (Y - (subnasale_y - 4.0f)) / 4.4f;
      const float rot = nx * 0.96f - ny * 0.28f * float(side), roty = ny * 0.96f + nx * 0.28f * float(side);
      if (rot * rot + roty * roty < 1.0f) { h.id = kNostril; return h; }
    }
    // Mouth.
    const float u = X - mx;
    if (std::fabs(u) < w_o && Y > lip_outer_upper(u) && Y < lip_outer_lower(u)) {
      const float yiu = lip_inner_upper(u), yil = lip_inner_lower(u);
      if (Y <= yiu) { h.id = kUpperLip; return h; }
      if (Y >= yil) { h.id = kLowerLip; return h; }
      if (const Tooth* t = find_tooth(true, X)) {
        const float td = (X - t->c) / t->hw * float(t->side);
        const float yc = cervical(*t, td), ye = t->tc - edge_drop(*t, td);
        if (Y < yc) { h.id = kUpperGum; h.tooth = t; h.td = td; return h; }
        if (Y <= ye) {
          h.id = kUpperTooth + (t->side > 0 ? 6 : 0) + t->k;
          h.tooth = t; h.td = td; h.v = clampf((Y - t->apex) / std::max(1.0f, ye - t->apex), 0, 1);
          return h;
        }
      }
      if (const Tooth* t = find_tooth(false, X)) {
        const float td = (X - t->c) / t->hw * float(t->side);
        const float yc = cervical(*t, td), ye = t->tc + edge_drop(*t, td);
        if (Y > yc) { h.id = kLowerGum; h.tooth = t; h.td = td; return h; }
        if (Y >= ye) {
          h.id = kLowerTooth + (t->side > 0 ? 6 : 0) + t->k;
          h.tooth = t; h.td = td; h.v = clampf((t->apex - Y) / std::max(1.0f, t->apex - ye), 0, 1);
          return h;
        }
      }
      h.id = kCavity;
      return h;
    }
    h.id = kSkin;
    return h;
  }

  // Signed depth into the hair in px (> 0 inside): the hairline on the
  // forehead and the temples; -1e9 outside the head.
  float hair_depth(float X, float Y) const {
    if (Y > jy) return -1e9f;
    const float ex = (X - fx) / (rx + 16.0f), ey = (Y - jy) / (ry_top + 26.0f);
    if (ex * ex + ey * ey >= 1.0f) return -1e9f;
    const float nx = (X - fx) / rx;
    const float hairline = eye_y - 190.0f + 70.0f * nx * nx + 6.0f * std::sin(nx * 5.0f + hair_wave) +
                           3.0f * value_noise(X / 9.0f, 3.5f, seed_ + 411);
    // Temples: the hair comes down the sides and thins out toward the ears.
    const float t = smooth(hairline - 40.0f, eye_y + 5.0f, Y);
    const float side_edge = std::min(rx * (0.86f + 0.14f * t), face_half_width(Y) - 8.0f);
    const float d_top = hairline - Y;
    const float d_side = std::min(std::fabs(X - fx) - side_edge, eye_y + 5.0f - Y);
    return std::max(d_top, d_side);
  }
  bool hair_at(float X, float Y) const { return hair_depth(X, Y) > 5.0f; }
  // Coverage of the thinning hair over the skin at the hairline.
  float hair_fringe(float X, float Y) const {
    const float d = hair_depth(X, Y);
    if (d < -4.0f) return 0.0f;
    const float strands = value_noise(X / 1.6f, Y / 14.0f, seed_ + 413);
    return clampf(smooth(-4.0f, 5.0f, d + 4.0f * (strands - 0.5f)) * (0.6f + 0.5f * strands), 0.0f, 1.0f);
  }

  // ---- shading ---------------------------------------------------------------
  Rgb skin(float X, float Y) const {
    const float nx = (X - fx) / (rx * 1.08f), ny = (Y - (jy - 30.0f)) / (ry_low * 1.1f);
    const float nz = std::sqrt(std::max(0.04f, 1.0f - nx * nx - ny * ny));
    const float lam = std::max(0.0f, (-0.33f * nx - 0.40f * ny + 0.85f * nz) / 1.0f);
    float k = 0.52f + 0.55f * lam;
    // Blotches and pores.
    k *= 1.0f + 0.07f * (fbm(X / 55.0f, Y / 55.0f, seed_ + 101, 3) - 0.5f);
    k *= 1.0f + 0.05f * (fbm(X / 2.2f, Y / 2.2f, seed_ + 102, 2) - 0.5f);
    Rgb c = mul(sp_.skin, k);
    // Rosy cheeks, slightly redder nose tip and lips surroundings.
    float rosy = 0.5f * gauss(std::hypot(std::fabs(X - fx) - 128.0f, Y - (eye_y + 120.0f)), 55.0f) +
                 0.35f * gauss(std::hypot(X - fx, Y - nose_tip_y + 8.0f), 26.0f);
    c = mix(c, mul(c, Rgb{1.04f, 0.86f, 0.88f}), rosy);
    float dark = 0.0f;
    // Eye sockets, lid creases, lower lid.
    for (int side = -1; side <= 1; side += 2) {
      const float ecx = eye_cx(side);
      dark += 0.16f * gauss(std::hypot((X - ecx) / 1.25f, Y - eye_y + 4.0f), 42.0f);
      const float a = eye_a(X, side);
      if (std::fabs(a) < 1.25f) {
        const float aa = clampf(a, -1.0f, 1.0f);
        const float env = gauss(std::max(0.0f, std::fabs(a) - 0.8f), 0.25f);
        dark += 0.16f * env * gauss(Y - (eye_upper(aa) - 11.0f - 4.0f * (1 - aa * aa)), 2.6f);
        dark += 0.10f * env * gauss(Y - (eye_lower(aa) + 2.0f), 1.8f);
        dark += 0.06f * env * gauss(Y - (eye_lower(aa) + 14.0f), 6.0f);
        // Upper lid skin just above the lashes is a little lighter / the lid fold darker.
        dark -= 0.05f * env * gauss(Y - (eye_upper(aa) - 6.0f), 3.0f);
      }
      // Shadow under the brow ridge.
      dark += 0.07f * gauss(X - ecx, 45.0f) * gauss(Y - (eye_y - 26.0f), 8.0f);
    }
    // Nose.
    {
      const float wn = 12.0f + 21.0f * smooth(eye_y + 30.0f, nose_tip_y - 5.0f, Y);
      const float along = smooth(eye_y + 5.0f, eye_y + 40.0f, Y) * (1.0f - smooth(subnasale_y - 5.0f, subnasale_y + 5.0f, Y));
      dark += along * 0.17f * gauss(X - (fx + wn), 7.0f);
      dark += along * 0.06f * gauss(X - (fx - wn), 6.0f);
      dark -= along * 0.07f * gauss(X - (fx - 3.0f), 4.5f);
      // Tip and alae.
      dark -= 0.10f * gauss(std::hypot(X - (fx - 6.0f), Y - (nose_tip_y - 14.0f)), 10.0f);
      dark += 0.10f * gauss(std::hypot(X - fx, Y - (nose_tip_y + 9.0f)), 10.0f) * (1.0f - 0.5f * smooth(fx - 20, fx + 20, X));
      for (int side = -1; side <= 1; side += 2) {
        const float ax = fx + float(side) * (ala - 10.0f), ay = subnasale_y - 12.0f;
        const float dn = std::hypot((X - ax) / 17.0f, (Y - ay) / 15.0f);
        const float outside = (Y < ay + 8.0f) ? 1.0f : 0.4f;
        dark += (side > 0 ? 0.20f : 0.13f) * outside * gauss((dn - 1.0f) * 15.0f, 3.2f) * smooth(-0.2f, 0.6f, (X - ax) * float(side) / 17.0f + 0.3f);
        dark += (side > 0 ? 0.06f : 0.02f) * gauss(dn, 0.8f) * smooth(-0.5f, 0.8f, (X - ax) * float(side) / 17.0f);
        dark -= 0.07f * gauss(std::hypot((X - ax) / 12.0f, (Y - ay + 4.0f) / 8.0f), 0.8f);
      }
      // Shadow below the nose.
      dark += 0.24f * gauss(Y - (subnasale_y + 5.0f), 6.0f) * gauss(X - fx - 4.0f, 40.0f);
    }
    // Philtrum.
    {
      const float top = subnasale_y + 6.0f, bot = lip_outer_upper(0) - 2.0f;
      if (Y > top && Y < bot) {
        const float t = (Y - top) / (bot - top), hw = 9.0f + 8.0f * t;
        dark += 0.05f * gauss(X - mx, hw * 0.6f);
        dark -= 0.04f * (gauss(X - mx + hw, 3.0f) + gauss(X - mx - hw, 3.0f));
      }
    }
    // Nasolabial folds.
    for (int side = -1; side <= 1; side += 2) {
      const float y0 = subnasale_y - 14.0f, y1 = my + 48.0f;
      if (Y > y0 && Y < y1) {
        const float t = (Y - y0) / (y1 - y0);
        const float xf = fx + float(side) * (ala + 8.0f + 58.0f * t + 8.0f * t * t);
        const float env = std::sin(std::numbers::pi_v<float> * t);
        const float d = (X - xf) * float(side);  // > 0 on the cheek side
        dark += env * (0.16f * gauss(d + 2.0f, 4.0f) + 0.07f * gauss(d + 12.0f, 10.0f));
        dark -= env * 0.06f * gauss(d - 12.0f, 9.0f);
      }
    }
    // Around the mouth: corners, the fold under the lower lip, the chin.
    for (int side = -1; side <= 1; side += 2)
      dark += 0.22f * gauss(std::hypot((X - (mx + float(side) * (w_o + 3.0f))) / 1.6f, Y - my), 6.0f);
    dark += 0.18f * gauss(Y - (my + h_ol + 12.0f), 8.0f) * gauss(X - mx, 70.0f);
    dark -= 0.07f * gauss(std::hypot(X - mx + 8.0f, (Y - (chin_y - 48.0f)) * 1.3f), 28.0f);
    // Shadow under the jaw line.
    const float hw = face_half_width(Y);
    if (hw > 0) dark += 0.12f * smooth(hw - 28.0f, hw, std::fabs(X - fx)) * (X > fx ? 1.4f : 0.8f);
    c = mul(c, 1.0f - dark);
    // Brows.
    for (int side = -1; side <= 1; side += 2) {
      const float b = brow_b(X, side);
      if (b < -0.08f || b > 1.08f) continue;
      const float bc = clampf(b, 0, 1), th = brow_th(bc), dy = Y - brow_y(bc);
      float cov = smooth(th * 0.5f + 2.0f, th * 0.5f - 1.5f, std::fabs(dy));
      cov *= smooth(-0.08f, 0.06f, b) * smooth(1.08f, 0.92f, b);
      if (cov <= 0.0f) continue;
      // Hair strokes: rising near the inner end, along the brow further out.
      const float ang = (-1.15f + 0.95f * bc) * float(side);
      const float ca = std::cos(ang), sa = std::sin(ang);
      const float along = (X * ca + Y * sa), across = (-X * sa + Y * ca);
      const float stroke = value_noise(along / 7.0f, across / 1.3f, seed_ + 200 + uint64_t(side + 1));
      const float dens = cov * clampf(0.35f + 0.9f * stroke, 0.0f, 1.0f) * (0.95f - 0.25f * bc);
      c = mix(c, mul(sp_.brow, 0.8f + 0.4f * stroke), dens);
    }
    const float fringe = hair_fringe(X, Y);
    if (fringe > 0.0f) c = mix(c, hair(X, Y), fringe);
    return c;
  }

  Rgb background(float X, float Y) const {
    Rgb c = mix(Rgb{150, 158, 168}, Rgb{104, 110, 122}, clampf(Y / 800.0f, 0, 1));
    c = mul(c, 1.0f + 0.05f * (fbm(X / 140.0f, Y / 140.0f, seed_ + 300, 3) - 0.5f));
    // Soft shadow of the head to the right.
    const float hx = (X - fx - 30.0f) / (rx + 60.0f), hy = (Y - jy) / (ry_low + 40.0f);
    c = mul(c, 1.0f - 0.25f * gauss(std::max(0.0f, std::hypot(hx, hy) - 0.85f), 0.25f));
    return c;
  }

  Rgb hair(float X, float Y) const {
    const float warp = 6.0f * value_noise(X / 40.0f, Y / 40.0f, seed_ + 400);
    const float strand = value_noise((X + warp) / 2.5f, Y / 30.0f, seed_ + 401);
    float k = 0.62f + 0.35f * strand;
    k *= 1.0f + 0.5f * gauss(std::hypot((X - fx + 70.0f) / 2.0f, Y - (eye_y - 255.0f)), 60.0f);
    k *= 1.0f - 0.35f * smooth(0.7f, 1.0f, std::fabs(X - fx) / rx);
    return mul(sp_.brow, k * 0.85f);
  }

  Rgb shade(float X, float Y, const Hit& h) const {
    switch (h.id) {
      case kBackground: return background(X, Y);
      case kHair: return hair(X, Y);
      case kEar: {
        const float ex = (std::fabs(X - fx) - (rx - 6.0f)) / 26.0f, ey = (Y - (eye_y + 48.0f)) / 62.0f;
        const float d = std::sqrt(ex * ex + ey * ey);
        Rgb c = mul(sp_.skin, (0.78f - 0.25f * gauss(d - 0.45f, 0.2f)) * (X > fx ? 0.8f : 1.0f));
        return mix(c, mul(c, Rgb{1.05f, 0.85f, 0.85f}), 0.5f);
      }
      case kNeck: {
        const float top = chin_y - 40.0f;
        float k = 0.62f - 0.25f * gauss(std::max(0.0f, Y - top), 60.0f) - 0.12f * smooth(70.0f, 150.0f, std::fabs(X - fx));
        k *= 1.0f + 0.04f * (fbm(X / 40.0f, Y / 40.0f, seed_ + 500, 3) - 0.5f);
        return mul(sp_.skin, k);
      }
      case kSkin: return skin(X, Y);
      case kNostril: {
        const float nx = (X - (fx + (X < fx ? -17.0f : 17.0f))) / 10.5f, ny = (Y - (subnasale_y - 4.0f)) / 4.4f;
        const float d = std::sqrt(nx * nx + ny * ny);
        return mix(Rgb{62, 30, 30}, mul(sp_.skin, 0.55f), smooth(0.2f, 1.0f, d));
      }
      case kSclera: case kIris: case kPupil: case kCatchlight: return eye(X, Y, h.id);
      case kLashLine: {
        const float n = value_noise(X / 1.6f, Y / 6.0f, seed_ + 600);
        return mix(Rgb{34, 24, 22}, mul(sp_.brow, 0.7f), 0.3f * n);
      }
      case kUpperLip: case kLowerLip: return lips(X, Y, h.id);
      case kCavity: return cavity(X, Y);
      case kUpperGum: case kLowerGum: return gum(X, Y, h);
      default: return tooth(X, Y, h);
    }
  }

  Rgb eye(float X, float Y, int id) const {
    const int side = X < fx ? -1 : 1;
    const float a = eye_a(X, side), yu = eye_upper(clampf(a, -1, 1));
    const float lid_shadow = 1.0f - 0.45f * gauss(std::max(0.0f, Y - yu), 4.5f);
    const float cx = eye_cx(side) + gaze, cy = eye_y + 1.5f;
    Rgb c;
    if (id == kCatchlight) return Rgb{250, 250, 250};
    if (id == kPupil) {
      c = Rgb{14, 11, 11};
    } else if (id == kIris) {
      const float d = std::hypot(X - cx, Y - cy) / iris_r;
      const float ang = std::atan2(Y - cy, X - cx);
      const float fib = value_noise(ang * 9.0f, d * 3.0f, seed_ + 700 + uint64_t(side + 1));
      c = mul(sp_.iris, 0.75f + 0.5f * fib);
      c = mix(c, mul(sp_.iris, 1.35f), 0.35f * gauss(d - 0.45f, 0.12f));
      c = mul(c, 1.0f - 0.55f * smooth(0.78f, 1.0f, d));
    } else {
      // Sclera: darker toward the corners, pink caruncle at the inner corner.
      const float corner = smooth(0.35f, 1.0f, std::fabs(a));
      c = mul(Rgb{232, 226, 220}, 1.0f - 0.35f * corner);
      if (a < -0.75f) c = mix(c, Rgb{196, 120, 116}, smooth(-0.75f, -0.95f, a));
      c = mix(c, Rgb{210, 170, 160}, 0.15f * value_noise(X / 3.0f, Y / 3.0f, seed_ + 710));
    }
    return mul(c, lid_shadow);
  }

  Rgb lips(float X, float Y, int id) const {
    const float u = X - mx;
    const float au = std::fabs(u) / w_o;
    Rgb c = sp_.lip;
    // Vertical wrinkles and fine texture.
    const float wr = value_noise(u / 1.7f, Y / 9.0f, seed_ + 800);
    float k = 1.0f + 0.08f * (wr - 0.5f) + 0.04f * (fbm(X / 3.0f, Y / 3.0f, seed_ + 801, 2) - 0.5f);
    k *= 1.0f - 0.30f * std::pow(au, 4.0f);
    float border = 0.0f;  // distance in px to the outer border
    if (id == kUpperLip) {
      const float yo = lip_outer_upper(u), yi = lip_inner_upper(u);
      const float v = clampf((Y - yo) / std::max(1.0f, yi - yo), 0, 1);
      k *= 0.80f + 0.10f * v;
      k *= 1.0f - 0.35f * smooth(0.72f, 1.0f, v);
      border = Y - yo;
      k += 0.06f * gauss(v - 0.25f, 0.15f) * gauss(std::fabs(u) - 0.2f * w_o, 12.0f);
    } else {
      const float yi = lip_inner_lower(u), yo = lip_outer_lower(u);
      const float v = clampf((Y - yi) / std::max(1.0f, yo - yi), 0, 1);
      k *= 1.02f;
      k *= 1.0f - 0.32f * (1.0f - smooth(0.0f, 0.22f, v));
      k *= 1.0f - 0.28f * smooth(0.65f, 1.0f, v);
      border = yo - Y;
    }
    c = mul(c, k);
    if (id == kLowerLip) {
      const float yi = lip_inner_lower(u), yo = lip_outer_lower(u);
      const float v = (Y - yi) / std::max(1.0f, yo - yi);
      const float shine = gauss(u + 0.18f * w_o, 0.28f * w_o) * gauss(v - 0.42f, 0.14f);
      const float glint = smooth(0.62f, 0.9f, value_noise(X / 2.0f, Y / 4.0f, seed_ + 802));
      c = mix(c, Rgb{250, 236, 236}, clampf(0.40f * shine + 0.25f * shine * glint, 0, 1));
    }
    // Soft vermilion border: blend into the skin over ~2 px.
    const float t = smooth(0.0f, 2.5f, border);
    if (t < 1.0f) c = mix(mix(skin(X, Y), c, 0.5f), c, t);
    return c;
  }

  // Darkening of the mouth contents from the lips' shadows and the depth toward the corners.
  float mouth_light(float X, float Y) const {
    const float u = X - mx;
    float k = 1.0f - 0.45f * std::pow(clampf(std::fabs(u) / w_i, 0, 1), 1.8f);
    k *= 1.0f - 0.30f * gauss(std::max(0.0f, Y - lip_inner_upper(u)), 4.0f);
    k *= 1.0f - 0.25f * gauss(std::max(0.0f, lip_inner_lower(u) - Y), 3.5f);
    return k;
  }

  // Shadowed parts of the mouth take the warm tint of the light bounced inside it.
  static Rgb ambient(Rgb c, float k) {
    const float t = clampf((1.0f - k) * 1.4f, 0.0f, 1.0f);
    return mix(mul(c, k), mul(c, Rgb{k * 1.12f, k * 0.90f, k * 0.86f}), t);
  }

  Rgb cavity(float X, float Y) const {
    const float n = fbm(X / 6.0f, Y / 6.0f, seed_ + 900, 2);
    Rgb c = mul(sp_.mouth_dark, 0.85f + 0.3f * n);
    // A faint glow of the tongue deep in the lower half.
    const float u = X - mx;
    const float tongue = 0.12f * smooth(my, my + 30.0f, Y) * gauss(u, 60.0f);
    return mix(c, mul(sp_.tongue, 0.35f), tongue);
  }

  Rgb gum(float X, float Y, const Hit& h) const {
    const Tooth& t = *h.tooth;
    const float yc = cervical(t, h.td);
    const float dist = std::fabs(Y - yc);  // px from the tooth margin
    float k = 0.92f + 0.14f * (fbm(X / 2.5f, Y / 2.5f, seed_ + 1000, 2) - 0.5f);
    k *= 1.0f - 0.30f * gauss(dist, 1.4f);               // sulcus shadow at the margin
    k *= 1.0f + 0.08f * gauss(dist - 4.0f, 2.5f) * gauss(h.td, 0.6f);  // marginal gingiva bulge
    if (!t.upper) k *= 0.92f;
    return ambient(mul(sp_.gum, k), mouth_light(X, Y));
  }

  Rgb tooth(float X, float Y, const Hit& h) const {
    const Tooth& t = *h.tooth;
    const float td = h.td, v = h.v;
    Rgb c = mul(sp_.teeth, t.shade);
    // Cervical third yellower, incisal edge translucent grey-blue.
    c = mix(c, mul(c, Rgb{0.95f, 0.88f, 0.76f}), 0.55f * std::pow(1.0f - v, 2.5f));
    if (t.k <= 2) c = mix(c, Rgb{150, 156, 168}, 0.30f * smooth(0.86f, 1.0f, v));
    float k = 0.80f + 0.20f * std::sqrt(std::max(0.0f, 1.0f - td * td));  // rounded labial face
    k *= 1.0f + 0.03f * (fbm(X / 2.0f, Y / 2.0f, seed_ + 1100, 2) - 0.5f);
    k *= 1.0f + 0.025f * (value_noise(X / 9.0f, Y / 1.3f, seed_ + 1101) - 0.5f);  // perikymata
    if (!t.upper) k *= 0.93f;
    c = ambient(mul(c, k), mouth_light(X, Y));
    c = mix(c, sp_.mouth_dark, 0.6f * gauss((1.0f - std::fabs(td)) * t.hw, 1.2f));  // interproximal shadow
    // Specular streak on the labial face (light from the upper left).
    const float spec = (t.k <= 2 ? 1.0f : 0.5f) * gauss(td * float(t.side) + 0.28f, 0.18f) * gauss(v - 0.38f, 0.28f);
    return add(c, 30.0f * spec * mouth_light(X, Y));
  }

  // ---- teeth layout ------------------------------------------------------------
  void make_teeth(Rng& r) {
    const float m_u = mx + float(r.uniform(-1.5, 1.5));
    const float m_l = m_u + float(r.uniform(-1.5, 1.5));
    const float wu[6] = {28.0f, 21.5f, 17.5f, 13.5f, 10.5f, 8.5f};
    const float cu[6] = {32.0f, 27.0f, 30.0f, 24.0f, 20.0f, 16.0f};
    const float wl[6] = {19.5f, 20.5f, 19.0f, 15.0f, 12.0f, 9.5f};
    const float cl[6] = {31.0f, 30.0f, 31.0f, 25.0f, 20.0f, 16.0f};
    const float shade_k[6] = {1.0f, 0.97f, 0.92f, 0.86f, 0.78f, 0.68f};
    const float central_dy = float(r.uniform(-0.3, 0.3));
    for (int row = 0; row < 2; ++row) {
      const bool upper = row == 0;
      const float m = upper ? m_u : m_l;
      std::vector<Tooth>& out = upper ? upper_ : lower_;
      for (int side = -1; side <= 1; side += 2) {
        float e = 0.0f;
        for (int k = 0; k < 6; ++k) {
          Tooth t{};
          const float w = (upper ? wu[k] : wl[k]) * float(1.0 + r.uniform(-0.05, 0.05));
          const float a = m + float(side) * e, b = m + float(side) * (e + w);
          t.u0 = std::min(a, b);
          t.u1 = std::max(a, b);
          t.c = 0.5f * (a + b);
          t.hw = 0.5f * w;
          t.k = k;
          t.side = side;
          t.upper = upper;
          t.crown = (upper ? cu[k] : cl[k]) * float(1.0 + r.uniform(-0.04, 0.04));
          const float uc = t.c - mx;
          float dy = k == 0 ? central_dy * float(side) : (k == 1 ? -1.6f : (k == 2 ? 0.8f : 0.0f)) + float(r.uniform(-0.6, 0.6));
          if (upper) {
            t.tc = tip_upper(uc) + dy;
            t.apex = t.tc - t.crown;
          } else {
            t.tc = tip_lower(uc) - (k == 0 ? dy : 0.5f * dy);
            t.apex = t.tc + t.crown;
          }
          const float rm[6] = {0.16f, 0.28f, 0.35f, 0.45f, 0.45f, 0.45f}, rd[6] = {0.38f, 0.50f, 0.35f, 0.45f, 0.45f, 0.45f};
          t.rm = upper ? rm[k] : rm[k] * 0.6f;
          t.rd = upper ? rd[k] : rd[k] * 0.6f;
          const float sh = float(1.0 + r.uniform(-0.04, 0.04)), yel = float(r.uniform(-0.03, 0.03));
          t.shade = Rgb{shade_k[k] * sh, shade_k[k] * sh * (1.0f - 0.4f * yel), shade_k[k] * sh * (1.0f - yel - (k == 2 ? 0.05f : 0.0f))};
          out.push_back(t);
          e += w;
        }
      }
      // Papillae: shared tips at the contacts (sorted by x: left side is stored outward first).
      std::sort(out.begin(), out.end(), [](const Tooth& p, const Tooth& q) { return p.u0 < q.u0; });
      const float pf = 0.38f;
      for (size_t i = 0; i < out.size(); ++i) {
        Tooth& t = out[i];
        auto pap_with = [&](const Tooth* o) {
          if (!o) return t.apex + (upper ? 1.0f : -1.0f) * 0.3f * t.crown;
          return 0.5f * (t.apex + o->apex) + (upper ? 1.0f : -1.0f) * pf * 0.5f * (t.crown + o->crown);
        };
        const Tooth* left = i > 0 ? &out[i - 1] : nullptr;
        const Tooth* right = i + 1 < out.size() ? &out[i + 1] : nullptr;
        // Mesial neighbour is toward the midline.
        const Tooth* mes = t.side > 0 ? left : right;
        const Tooth* dis = t.side > 0 ? right : left;
        t.pap_m = pap_with(mes);
        t.pap_d = pap_with(dis);
      }
      if (upper) {
        upper_mid = m;
        upper_tip_y = 0.5f * (find_tooth(true, m - 1.0f)->tc + find_tooth(true, m + 1.0f)->tc);
      } else {
        lower_mid = m;
        lower_tip_y = 0.5f * (find_tooth(false, m - 1.0f)->tc + find_tooth(false, m + 1.0f)->tc);
      }
    }
  }

  // ---- landmarks ---------------------------------------------------------------
  std::vector<std::array<float, 2>> landmarks() const {
    std::vector<std::array<float, 2>> p;
    // Jaw 0-16: equal angles on the outline, from just above the widest line
    // on the image's left, around the chin (8), to the right.
    for (int i = 0; i <= 16; ++i) {
      const float ang = -0.1f + (std::numbers::pi_v<float> + 0.2f) * float(i) / 16.0f;
      const float sn = std::sin(ang);
      const float Y = i == 8 ? chin_y : (sn < 0 ? jy + ry_top * sn : jy + ry_low * sn);
      const float hw = std::max(0.0f, face_half_width(Y));
      p.push_back({i < 8 ? fx - hw : (i > 8 ? fx + hw : fx), Y});
    }
    // Brows 17-26.
    for (int side = -1; side <= 1; side += 2)
      for (int i = 0; i < 5; ++i) {
        const float b = side < 0 ? 1.0f - 0.25f * float(i) : 0.25f * float(i);
        p.push_back({brow_X(b, side), brow_y(b) - 0.25f * brow_th(b)});
      }
    // Nose 27-35.
    const float top = eye_y - 4.0f;
    for (int i = 0; i < 4; ++i) p.push_back({fx, top + (nose_tip_y - top) * float(i) / 3.0f});
    const float nb[5][2] = {{-33, -6}, {-17, -2}, {0, 0}, {17, -2}, {33, -6}};
    for (auto& q : nb) p.push_back({fx + q[0] * ala / 49.0f, subnasale_y + q[1]});
    // Eyes 36-47.
    const float al[6] = {1.0f, 1.0f / 3, -1.0f / 3, -1.0f, -1.0f / 3, 1.0f / 3};
    const bool up_l[6] = {false, true, true, false, false, false};
    for (int j = 0; j < 6; ++j) {
      const float a = al[j];
      const float y = std::fabs(a) == 1.0f ? eye_base(a) : (up_l[j] ? eye_upper(a) : eye_lower(a));
      p.push_back({eye_X(a, -1), y});
    }
    const float ar[6] = {-1.0f, -1.0f / 3, 1.0f / 3, 1.0f, 1.0f / 3, -1.0f / 3};
    const bool up_r[6] = {false, true, true, false, false, false};
    for (int j = 0; j < 6; ++j) {
      const float a = ar[j];
      const float y = std::fabs(a) == 1.0f ? eye_base(a) : (up_r[j] ? eye_upper(a) : eye_lower(a));
      p.push_back({eye_X(a, 1), y});
    }
    // Outer lip 48-59.
    const float ou[5] = {-0.62f, -0.19f, 0.0f, 0.19f, 0.62f};
    p.push_back({mx - w_o, my + smile(w_o)});
    for (float a : ou) p.push_back({mx + a * w_o, lip_outer_upper(a * w_o)});
    p.push_back({mx + w_o, my + smile(w_o)});
    const float ol[5] = {0.62f, 0.3f, 0.0f, -0.3f, -0.62f};
    for (float a : ol) p.push_back({mx + a * w_o, lip_outer_lower(a * w_o)});
    // Inner lip 60-67.
    p.push_back({mx - w_i, my + smile(w_i)});
    for (float a : {-0.5f, 0.0f, 0.5f}) p.push_back({mx + a * w_i, lip_inner_upper(a * w_i)});
    p.push_back({mx + w_i, my + smile(w_i)});
    for (float a : {0.5f, 0.0f, -0.5f}) p.push_back({mx + a * w_i, lip_inner_lower(a * w_i)});
    return p;
  }

  // Boxes (reference coordinates) that are always supersampled.
  bool detail_box(float X, float Y) const {
    if (std::fabs(X - mx) < w_o + 4.0f && Y > my - h_ou - 4.0f && Y < my + h_ol + 4.0f) return true;
    if (std::fabs(Y - eye_y) < 24.0f && std::fabs(std::fabs(X - fx) - eye_hd) < ew + 4.0f) return true;
    return false;
  }

  const Speaker& sp_;
  uint64_t seed_;
  float fx, eye_y, eye_hd, ew, eh_up, eh_lo, iris_r, gaze, jy, rx, mx, my, chin_y, ry_low, ry_top;
  float nose_tip_y, subnasale_y, ala, gap, w_o, w_i, h_ou, h_iu, h_il, h_ol, hair_wave, smile_h;
  float upper_mid = 0, lower_mid = 0, upper_tip_y = 0, lower_tip_y = 0;
  std::vector<Tooth> upper_, lower_;
};

float round2(float v) { return float(std::round(double(v) * 100.0) / 100.0); }

}  // namespace

TeethPhoto make_teeth_photo(uint64_t seed, const Speaker& sp, int width, int height) {
  if (width < 120 || height < 160 || width > 8192 || height > 8192)
    throw std::invalid_argument("make_teeth_photo: size must be between 120x160 and 8192x8192");
  const Face f(seed, sp);
  const float s = std::min(float(width) / 600.0f, float(height) / 800.0f);
  const float ox = 0.5f * (float(width) - 600.0f * s), oy = 0.5f * (float(height) - 800.0f * s);
  const float inv = 1.0f / s;
  auto ref_x = [&](float px) { return (px - ox) * inv; };
  auto ref_y = [&](float py) { return (py - oy) * inv; };

  TeethPhoto out;
  out.image = Rgba8Image(width, height);
  const uint64_t grain_seed = seed_for(seed, 31);
  for (int py = 0; py < height; ++py) {
    for (int px = 0; px < width; ++px) {
      const float cx = float(px) + 0.5f, cy = float(py) + 0.5f;
      const float X = ref_x(cx), Y = ref_y(cy);
      Rgb c;
      bool ss = f.detail_box(X, Y);
      Hit hc;
      if (!ss) {
        hc = f.classify(X, Y);
        for (int j = 0; j < 4 && !ss; ++j) {
          const Hit hk = f.classify(ref_x(float(px + (j & 1))), ref_y(float(py + (j >> 1))));
          ss = hk.id != hc.id;
        }
      }
      if (!ss) {
        c = f.shade(X, Y, hc);
      } else {
        c = {0, 0, 0};
        for (int sy = 0; sy < 4; ++sy)
          for (int sx = 0; sx < 4; ++sx) {
            const float qx = ref_x(float(px) + (float(sx) + 0.5f) * 0.25f), qy = ref_y(float(py) + (float(sy) + 0.5f) * 0.25f);
            const Rgb q = f.shade(qx, qy, f.classify(qx, qy));
            c[0] += q[0]; c[1] += q[1]; c[2] += q[2];
          }
        c = mul(c, 1.0f / 16.0f);
      }
      // Sensor grain: luminance plus a little chroma.
      const float gl = (hash01(px, py, grain_seed) + hash01(px, py, grain_seed + 1) - 1.0f) * 4.0f;
      uint8_t* o = out.image.at(px, py);
      for (int ch = 0; ch < 3; ++ch) {
        const float gc = (hash01(px, py, grain_seed + 2 + uint64_t(ch)) - 0.5f) * 2.0f;
        o[ch] = uint8_t(clampf(std::round(c[size_t(ch)] + gl + gc), 0.0f, 255.0f));
      }
      o[3] = 255;
    }
  }
  for (const auto& q : f.landmarks()) out.points.push_back({round2(ox + q[0] * s), round2(oy + q[1] * s)});
  out.upper_tip = {round2(ox + f.upper_mid * s), round2(oy + f.upper_tip_y * s)};
  out.lower_tip = {round2(ox + f.lower_mid * s), round2(oy + f.lower_tip_y * s)};
  out.split_y = round2(0.5f * (out.upper_tip[1] + out.lower_tip[1]));
  return out;
}

std::string teeth_landmarks_json(const TeethPhoto& photo, const std::string& image_file) {
  // Written by hand for a readable file (one point a line, two decimals);
  // nlohmann only quotes the file name.
  auto num = [](float v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", double(v));
    std::string t(b);
    while (!t.empty() && t.back() == '0') t.pop_back();
    if (!t.empty() && t.back() == '.') t.pop_back();
    return t == "-0" ? std::string("0") : t;
  };
  auto pair = [&](const std::array<float, 2>& p) {
    std::string r = "[";
    r += num(p[0]);
    r += ", ";
    r += num(p[1]);
    r += "]";
    return r;
  };
  std::string j = "{\n";
  j += "  \"format\": \"innermouth-teeth-landmarks\",\n";
  j += "  \"version\": 1,\n";
  j += "  \"image\": " + nlohmann::json(image_file).dump() + ",\n";
  j += "  \"width\": " + std::to_string(photo.image.width) + ",\n";
  j += "  \"height\": " + std::to_string(photo.image.height) + ",\n";
  j += "  \"scheme\": \"ibug68\",\n";
  j += "  \"points\": [\n";
  for (size_t i = 0; i < photo.points.size(); ++i)
    j += "    " + pair(photo.points[i]) + (i + 1 < photo.points.size() ? ",\n" : "\n");
  j += "  ],\n";
  j += "  \"upper_incisor_tip\": " + pair(photo.upper_tip) + ",\n";
  j += "  \"lower_incisor_tip\": " + pair(photo.lower_tip) + ",\n";
  j += "  \"split_y\": " + num(photo.split_y) + "\n";
  j += "}\n";
  return j;
}

}  // namespace im::synth
