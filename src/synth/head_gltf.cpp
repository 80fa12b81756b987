#include "core/parallel.h"
#include "synth/head_gltf.h"

#include "formats/glb_builder.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <thread>

#include "synth/rng.h"

namespace im::synth {
namespace {

using glm::dvec2;
using glm::dvec3;
using nlohmann::json;

constexpr int kN = 160;      // vertices around each ring; a multiple of 4 so corners and midline are vertices
constexpr int kRings = 110;  // ring 0 is the inner lip contour
constexpr int kTex = 1024;   // skin texture side

double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
double smoothstep(double e0, double e1, double x) {
  const double t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}
double gauss(double d, double s) { return std::exp(-0.5 * d * d / (s * s)); }
double gauss2(double dx, double sx, double dy, double sy) {
  return std::exp(-0.5 * (dx * dx / (sx * sx) + dy * dy / (sy * sy)));
}
// Polynomial smooth maximum: the union of two star-shaped solids without a crease.
double smax(double a, double b, double k) {
  const double h = clamp01(0.5 + 0.5 * (a - b) / k);
  return b + (a - b) * h + k * h * (1 - h);
}
double lerp(double a, double b, double t) { return a + (b - a) * t; }

// Exit distance of the ray c + t d (c inside) from an axis-aligned ellipsoid.
double ray_ellipsoid(const dvec3& c, const dvec3& d, const dvec3& centre, const dvec3& axes) {
  const dvec3 o = (c - centre) / axes, v = d / axes;
  const double A = glm::dot(v, v), B = 2 * glm::dot(o, v), C = glm::dot(o, o) - 1;
  return (-B + std::sqrt(std::max(0.0, B * B - 4 * A * C))) / (2 * A);
}

// The face's shape: a star-shaped solid around the projection centre C
// (cranium and jaw ellipsoids and a neck cylinder, smoothly united), with
// radial bumps for the features. A surface point is named by its position q
// in the mouth-centred azimuthal plane: |q| / R is the polar angle from the
// mouth axis a, atan2(q.y, q.x) the azimuth around it (ex = +X, ey "up").
// The same q is the texture coordinate, so the texture is seam-free.
struct Face {
  dvec3 C{0, 0.03, -0.085};
  dvec3 a, ex{1, 0, 0}, ey;
  double R = 0.09;  // q-plane metres per radian (about |mouth - C|, so q is nearly metric at the lips)
  double Q = std::numbers::pi * 0.09;
  double w = 0.025;  // inner lip half-width: the corners are at q = (+-w, 0)
  // Feature sizes (jittered per seed).
  double eye_x = 0.0315, eye_y = 0.075;
  double nose_tip_y = 0.034, nose_scale = 1.0, lip_scale = 1.0, chin_scale = 1.0;
  double brow_y = 0.094;

  Face() {
    a = glm::normalize(dvec3(0, 0, 0) - C);  // the mouth seam is at the origin
    ey = glm::normalize(dvec3(0, 1, 0) - a.y * a);
    ex = glm::cross(ey, a);
  }

  dvec3 dir(const dvec2& q) const {
    const double r = glm::length(q);
    if (r < 1e-15) return a;
    const double phi = r / R;
    return std::cos(phi) * a + (std::sin(phi) / r) * (q.x * ex + q.y * ey);
  }

  double base_radius(const dvec3& d) const {
    const double cranium = ray_ellipsoid(C, d, {0, 0.07, -0.095}, {0.076, 0.122, 0.105});
    // The vault: a broad dome over the cranium, so the top of the head is not an egg.
    const double vault = ray_ellipsoid(C, d, {0, 0.1, -0.105}, {0.08, 0.088, 0.092});
    const double jaw = ray_ellipsoid(C, d, {0, 0.0, -0.05}, {0.054, 0.056, 0.06});
    // Neck: vertical cylinder (x = 0, z = -0.095, r = 0.048) from y = -0.16 up into the head.
    const double zn = -0.095, rn = 0.048, yb = -0.16, yt = 0.05;
    double t_side = 1e9;
    const double A = d.x * d.x + d.z * d.z;
    if (A > 1e-14) {
      const double ox = C.x, oz = C.z - zn;
      const double B = 2 * (ox * d.x + oz * d.z), Cc = ox * ox + oz * oz - rn * rn;
      t_side = (-B + std::sqrt(std::max(0.0, B * B - 4 * A * Cc))) / (2 * A);
    }
    double t_cap = 1e9;
    if (d.y < -1e-12) t_cap = (yb - C.y) / d.y;
    else if (d.y > 1e-12) t_cap = (yt - C.y) / d.y;
    const double neck = std::min(t_side, t_cap);
    return smax(smax(smax(cranium, vault, 0.02), jaw, 0.016), neck, 0.02);
  }

  // Lip heights in the q plane (vermilion border above/below the seam).
  double lip_env(double qx) const {
    const double u = qx / (w + 0.002);
    return std::exp(-std::pow(std::abs(u) / 0.9, 6.0));
  }

  // Radial displacement of the features at base point p0 (direction d, plane point q).
  double features(const dvec3& p0, const dvec3& d, const dvec2& q) const {
    const double X = p0.x, Y = p0.y, Z = p0.z;
    const double front = smoothstep(0.2, 0.6, d.z);
    double dr = 0;
    for (int s = -1; s <= 1; s += 2) {
      const double xs = X - s * eye_x, ys = Y - eye_y;
      dr -= 0.0115 * gauss2(xs, 0.0135, ys + 0.001, 0.0095) * front;  // socket
      dr += 0.0085 * gauss2(xs, 0.0085, ys, 0.0072) * front;          // eyeball under the lids
      dr += 0.0055 * gauss2(X - s * 0.046, 0.016, Y - 0.042, 0.012) * front;  // cheekbone
      dr += 0.0075 * nose_scale * gauss2(X - s * 0.0135, 0.0048, Y - (nose_tip_y - 0.01), 0.0045) * front;  // alae
      // Ear: a flat lump on the side of the cranium.
      dr += 0.009 * gauss2(Y - 0.045, 0.017, Z + 0.1, 0.0065) * smoothstep(0.6, 0.85, s * d.x);
    }
    // Brow ridge and forehead.
    dr += 0.0045 * gauss(Y - brow_y, 0.0065) * gauss(X, 0.04) * front;
    // Nose: ridge from the nasion down to the tip, a round tip, the columella.
    {
      const double top = eye_y + 0.006, tip = nose_tip_y;
      const double t = clamp01((top - Y) / (top - tip));
      const double h = lerp(0.005, 0.016, t) * smoothstep(tip - 0.013, tip - 0.002, Y) *
                       smoothstep(top + 0.012, top - 0.002, Y);
      const double sx = lerp(0.0045, 0.008, t);
      dr += nose_scale * h * gauss(X, sx) * front;
      dr += nose_scale * 0.0115 * gauss2(X, 0.0068, Y - tip, 0.006) * front;
      dr += nose_scale * 0.0045 * gauss2(X, 0.0036, Y - (tip - 0.011), 0.004) * front;
    }
    // Muzzle: the dental arch pushes the lips forward of the cheeks.
    dr += 0.004 * gauss2(X, 0.021, Y + 0.004, 0.02) * front;
    // Chin and the groove above it.
    dr += chin_scale * 0.009 * gauss2(X, 0.0145, Y + 0.039, 0.0105) * front;
    dr -= 0.0022 * gauss2(X, 0.015, Y + 0.0215, 0.0042) * front;
    // Lips in the q plane: upper and lower bulges (one smooth function across
    // the seam, so the coincident seam vertices get the same displacement),
    // the roll into the mouth at the seam, the vermilion border, the corners.
    {
      // The bulges end at the corners: continued beyond them, the groove
      // between upper and lower bulge would draw a crease across the cheek.
      const double env = lip_env(q.x) * smoothstep(1.1, 0.96, std::abs(q.x) / w);
      const double hu = 0.0068 * lip_scale * std::sqrt(env), hl = 0.0082 * lip_scale * std::sqrt(env);
      const double cu = q.y - 0.5 * hu, cl = q.y + 0.5 * hl;
      const double su = 0.5 * hu + 0.0015, sl = 0.5 * hl + 0.0015;
      dr += 0.003 * lip_scale * env * std::exp(-(cu * cu) / (su * su));
      dr += 0.0036 * lip_scale * env * std::exp(-(cl * cl) / (sl * sl));
      dr -= 0.0028 * smoothstep(1.02, 0.8, std::abs(q.x) / w) * std::exp(-(q.y * q.y) / (0.0014 * 0.0014));
      dr += 0.0006 * env * gauss(q.y - hu, 0.0007);
      dr -= 0.0009 * gauss(q.x, 0.0028) * smoothstep(hu, hu + 0.003, q.y) * smoothstep(0.024, 0.016, q.y);
      dr -= 0.0018 * gauss2(std::abs(q.x) - w - 0.0015, 0.0025, q.y, 0.0028);
    }
    return dr;
  }

  struct Sample {
    dvec3 p0, p, d;
  };
  Sample sample(const dvec2& q) const {
    Sample s;
    s.d = dir(q);
    const double r0 = base_radius(s.d);
    s.p0 = C + r0 * s.d;
    s.p = C + (r0 + features(s.p0, s.d, q)) * s.d;
    return s;
  }
};

// Ring k's minor half-axis b (metres in the q plane): 1 mm steps at the lips,
// growing to about 4 mm at the back of the head.
double ring_b(const Face& f, int k) {
  const double t = double(k) / (kRings - 1);
  const double bmax = 0.985 * f.Q;
  const double c1 = 0.001 * (kRings - 1);
  return c1 * t + (bmax - c1) * t * t;
}
// Ring k's major half-axis: offset by the mouth half-width near the lips (so
// the rings wrap the slit evenly), circular far from it.
double ring_a(const Face& f, double b) { return b + f.w * (1 - smoothstep(0, 0.12, b)); }

// cos and sin of 2 pi j / kN, exactly mirror-symmetric (j and kN - j give
// equal cos, opposite sin; j and kN/2 - j opposite cos), with exact zeros on
// the axes, so the closed lips coincide bit for bit.
void ring_angle(int j, double& c, double& s) {
  j = ((j % kN) + kN) % kN;
  int m = j <= kN / 2 ? j : kN - j;  // 0..kN/2, same cos
  const double sgn_s = j <= kN / 2 ? 1.0 : -1.0;
  double sgn_c = 1.0;
  if (m > kN / 4) { m = kN / 2 - m; sgn_c = -1.0; }  // 0..kN/4
  const double ang = 2 * std::numbers::pi * m / kN;
  c = (m == kN / 4) ? 0.0 : sgn_c * std::cos(ang);
  s = (m == 0) ? 0.0 : sgn_s * std::sin(ang);
  if (m == kN / 4) s = sgn_s * 1.0;
}

int vid(int ring, int j) { return ring * kN + ((j % kN) + kN) % kN; }
int mirror_j(int j) { return ((kN / 2 - j) % kN + kN) % kN; }

struct Mesh {
  std::vector<glm::vec3> pos, nrm;
  std::vector<glm::vec2> uv;
  std::vector<std::array<uint8_t, 4>> joints;
  std::vector<glm::vec4> weights;
  std::vector<uint32_t> idx;
  std::vector<std::vector<glm::vec3>> targets;  // kHeadTargetNames order
  // Per-vertex generation data.
  std::vector<dvec2> q;
  std::vector<double> ring_bv, cs, sn;
};

// Morph displacement fields, functions of the vertex's place around the mouth
// (b: distance from the slit, c/s: cos/sin of its ring angle: +s upper lip,
// -s lower lip, c = +-1 the corners). Every field gives the coincident upper
// and lower seam vertices the same displacement unless it is meant to part
// them ("open", a little "round"; "lip_tuck" lifts the lower lip behind the upper).
void morph_fields(double b, double c, double s, const dvec2& q, std::array<dvec3, 5>& out) {
  auto fall = [&](double L) { return std::exp(-(b / L) * (b / L)); };
  // Beyond the corners the rings are continuous across s = 0, so every field
  // is a smooth (C1) function of s there: polynomials in s, or smoothsteps
  // that start flat; a kink would crease the skin along the corner line.
  const double up = smoothstep(0, 0.6, s), lo = smoothstep(0, 0.6, -s);
  // open: lips part in a lens (largest at the centre, pinned at the corners);
  // the lower lip travels a little further than the upper.
  out[0] = dvec3(0, (0.00315 * s - 0.00035 * s * s) * fall(0.0125), -0.0006 * s * s * fall(0.006));
  // wide: corners out and back, lips thinned toward the seam, a hint of smile.
  out[1] = dvec3(0.0065 * c * fall(0.02), -0.22 * q.y * fall(0.012) + 0.0012 * c * c * fall(0.02),
                 -0.0025 * c * c * fall(0.018));
  // round: corners in, lips forward and a little apart (the pucker hole).
  out[2] = dvec3(-0.0095 * c * fall(0.022), 0.15 * q.y * fall(0.012) + 0.0018 * s * fall(0.01),
                 0.0055 * fall(0.016) * (1 - 0.5 * c * c));
  // lip_tuck: lower lip up and back under the upper teeth.
  out[3] = dvec3(0, 0.0035 * lo * fall(0.011), -0.0065 * lo * fall(0.013) + 0.0008 * up * fall(0.01));
  // close: lips pressed (the red rolls in toward the seam and back).
  out[4] = dvec3(0, -0.3 * q.y * fall(0.011), -0.0015 * fall(0.012));
}

// --- The skin texture ---------------------------------------------------------

struct Painter {
  const Face& f;
  const Speaker& sp;
  uint64_t seed;
  dvec2 eye_l, eye_r;  // painted iris centres (the eye landmark vertices' rest x, y)

  static void mixc(double* c, const double* t, double k) {
    for (int i = 0; i < 3; ++i) c[i] += (t[i] - c[i]) * k;
  }
  static void mixc(double* c, const Rgb& t, double k) {
    const double d[3] = {t[0], t[1], t[2]};
    mixc(c, d, k);
  }
  static void mixc(double* c, double r, double g, double b, double k) {
    const double d[3] = {r, g, b};
    mixc(c, d, k);
  }

  void texel(double u, double v, uint8_t* out) const {
    const dvec2 q((u - 0.5) * 2 * f.Q, -(v - 0.5) * 2 * f.Q);
    const double rq = glm::length(q);
    const Face::Sample sm = f.sample(rq < f.Q ? q : q * (f.Q * 0.9999 / rq));
    const double X = sm.p.x, Y = sm.p.y, Z = sm.p.z;
    const float qx = float(q.x), qy = float(q.y);
    double c[3] = {sp.skin[0], sp.skin[1], sp.skin[2]};
    // Mottling and pores.
    const double mott = fbm(qx * 60.0f, qy * 60.0f, seed_for(seed, 31), 4) - 0.5;
    const double pore = value_noise(qx * 1400.0f, qy * 1400.0f, seed_for(seed, 32)) - 0.5;
    const double k = 1.0 + 0.10 * mott + 0.05 * pore;
    for (double& x : c) x *= k;
    // Warmer cheeks, nose tip and ears; cooler, darker under the jaw and on the neck.
    const double blush = gauss2(std::abs(X) - 0.043, 0.016, Y - 0.03, 0.014) + 0.6 * gauss2(X, 0.009, Y - f.nose_tip_y, 0.008);
    c[0] += 9 * blush; c[1] -= 4 * blush; c[2] -= 2 * blush;
    const double neck = smoothstep(-0.045, -0.075, Y) * smoothstep(-0.03, -0.05, Z - 0.0);
    for (double& x : c) x *= 1.0 - 0.10 * neck;
    const double front = smoothstep(0.2, 0.6, sm.d.z);
    // Eye surroundings slightly darker (thin skin).
    for (int s = -1; s <= 1; s += 2) {
      const dvec2 e = s > 0 ? eye_l : eye_r;
      const double g = gauss2(X - e.x, 0.014, Y - e.y + 0.003, 0.01) * front;
      c[0] *= 1 - 0.10 * g; c[1] *= 1 - 0.13 * g; c[2] *= 1 - 0.08 * g;
    }
    // Hair: above a hairline that falls toward the ears and wraps the back.
    {
      const double ax = std::abs(X);
      const double front_line = f.brow_y + 0.048 + 0.01 * (ax / 0.05) * (ax / 0.05) -
                                0.07 * smoothstep(0.04, 0.072, ax);
      const double back = smoothstep(-0.06, -0.125, Z);
      const double line = lerp(front_line, -0.012, back);
      const double ear = gauss2(Y - 0.045, 0.022, Z + 0.1, 0.011) * smoothstep(0.55, 0.8, ax / 0.08);
      const double hair = smoothstep(line - 0.004, line + 0.004, Y) * (1 - smoothstep(0.3, 0.6, ear));
      if (hair > 0) {
        const double strand = value_noise(float(X * 2500.0), float(Y * 300.0 + Z * 300.0), seed_for(seed, 33));
        const double tone = 0.65 + 0.55 * strand + 0.15 * (fbm(qx * 40.0f, qy * 40.0f, seed_for(seed, 34), 3) - 0.5);
        mixc(c, sp.brow[0] * tone * 0.85, sp.brow[1] * tone * 0.85, sp.brow[2] * tone * 0.85, hair);
      }
    }
    // Eyebrows: arcs above the eyes, thick at the head and thin at the tail.
    for (int s = -1; s <= 1; s += 2) {
      const double xl = s * X;  // mirrored so the arc is drawn once
      const double t = (xl - 0.012) / 0.046;
      if (t < -0.15 || t > 1.15) continue;
      const double yarc = f.brow_y + 0.002 + 0.0055 * std::sin(std::numbers::pi * clamp01(t * 1.25) * 0.85) - 0.004 * t;
      const double th = 0.0058 * (1 - 0.55 * clamp01(t));
      const double m = smoothstep(th * 0.5 + 0.0008, th * 0.5 - 0.0008, std::abs(Y - yarc)) *
                       smoothstep(-0.15, 0.05, t) * smoothstep(1.15, 0.9, t) * front;
      if (m > 0) {
        const double hairs = value_noise(float(xl * 900.0), float((Y - yarc) * 6000.0), seed_for(seed, 35 + s));
        const double a = m * (0.55 + 0.45 * hairs);
        mixc(c, sp.brow, std::min(1.0, a * 1.1));
      }
    }
    // Nostrils: dark openings where the nose's underside faces down (the
    // surface normal from neighbouring samples; only near the nose).
    if (std::abs(X) < 0.014 && std::abs(Y - (f.nose_tip_y - 0.011)) < 0.006 && front > 0) {
      const double e = 0.0004;
      const dvec3 px = f.sample(q + dvec2(e, 0)).p, py = f.sample(q + dvec2(0, e)).p;
      const dvec3 n = glm::normalize(glm::cross(px - sm.p, py - sm.p));
      const double under = smoothstep(-0.4, -0.75, n.y);
      for (int s = -1; s <= 1; s += 2) {
        const double nx = (X - s * 0.0062) / 0.0042, ny = (Y - (f.nose_tip_y - 0.0115)) / 0.0026;
        const double m = smoothstep(1.0, 0.35, nx * nx + ny * ny) * under;
        mixc(c, 70, 34, 32, 0.75 * m);
      }
    }
    // Lips: vermilion between the seam and the border (Cupid's bow above).
    {
      const double uu = q.x / (f.w + 0.0025);
      if (std::abs(uu) < 1.05) {
        const double e = std::sqrt(std::max(0.0, 1 - uu * uu));
        const double bow = 1 + 0.10 * (gauss(uu - 0.16, 0.07) + gauss(uu + 0.16, 0.07)) - 0.10 * gauss(uu, 0.05);
        const double hu = 0.0071 * f.lip_scale * std::pow(e, 0.55) * bow, hl = 0.0085 * f.lip_scale * std::pow(e, 0.6);
        double m = 0;
        if (q.y >= 0) m = smoothstep(hu + 0.0007, hu - 0.0007, q.y);
        else m = smoothstep(hl + 0.0009, hl - 0.0009, -q.y);
        m *= smoothstep(1.05, 0.95, std::abs(uu));
        if (m > 0) {
          const double lines = value_noise(qx * 1100.0f, qy * 140.0f, seed_for(seed, 38));
          const double shade = (0.78 + 0.22 * smoothstep(0.0, 0.004, std::abs(q.y))) * (0.93 + 0.12 * lines);
          mixc(c, sp.lip[0] * shade, sp.lip[1] * shade, sp.lip[2] * shade, m);
        }
      }
    }
    // Eyes: almond opening with sclera, iris, pupil, lash line and a catchlight.
    for (int s = -1; s <= 1; s += 2) {
      const dvec2 e = s > 0 ? eye_l : eye_r;
      const double dx = X - e.x, dy = Y - e.y;
      const double t = dx / 0.0145;
      if (std::abs(t) > 1.15 || std::abs(dy) > 0.012 || front <= 0) continue;
      const double tt = clamp01(1 - t * t);
      // Inner corner (toward the nose) a little lower, outer a little higher.
      const double tilt = 0.0009 * t * s;
      const double hu = 0.0057 * std::pow(tt, 0.7) + tilt, hl = -0.0040 * std::pow(tt, 0.8) + tilt;
      const double inside = smoothstep(hl - 0.0004, hl + 0.0004, dy) * smoothstep(hu + 0.0004, hu - 0.0004, dy) *
                            (std::abs(t) < 1 ? 1.0 : 0.0);
      if (inside > 0) {
        double ec[3] = {236, 230, 224};
        const double pink = smoothstep(0.55, 0.95, -t * s);  // caruncle at the inner corner
        mixc(ec, 214, 150, 150, 0.7 * pink);
        // Shadow of the upper lid on the eyeball.
        const double lid_sh = smoothstep(hu - 0.0025, hu, dy);
        for (double& x : ec) x *= 1 - 0.28 * lid_sh;
        const double r = std::sqrt(dx * dx + dy * dy);
        const double ri = 0.0058;
        if (r < ri + 0.0004) {
          const double ang = std::atan2(dy, dx);
          const double streak = value_noise(float(ang * 14.0), float(r * 1800.0), seed_for(seed, 40 + s));
          double ic[3] = {sp.iris[0] * (0.7 + 0.6 * streak), sp.iris[1] * (0.7 + 0.6 * streak),
                          sp.iris[2] * (0.7 + 0.6 * streak)};
          const double limbus = smoothstep(ri - 0.0011, ri, r);
          for (double& x : ic) x *= 1 - 0.55 * limbus;
          const double pup = smoothstep(0.0026, 0.0022, r);
          mixc(ic, 10, 8, 8, pup);
          for (double& x : ic) x *= 1 - 0.28 * lid_sh;
          mixc(ec, ic, smoothstep(ri + 0.0004, ri - 0.0002, r));
        }
        const double hl_dot = gauss2(dx + 0.0017, 0.0006, dy - 0.0017, 0.0006);
        mixc(ec, 250, 250, 250, 0.9 * hl_dot);
        mixc(c, ec, inside);
      }
      // Lash line along the upper lid, a fainter one under the lower lid, the lid crease.
      const double edge_t = smoothstep(1.08, 0.9, std::abs(t));
      const double lash = smoothstep(0.0011, 0.0, std::abs(dy - hu - 0.0003)) * edge_t;
      mixc(c, 38, 28, 26, 0.9 * lash);
      const double lower = smoothstep(0.0007, 0.0, std::abs(dy - hl + 0.0002)) * edge_t;
      mixc(c, 150, 96, 90, 0.5 * lower);
      const double crease = smoothstep(0.0009, 0.0, std::abs(dy - hu - 0.0042 * std::pow(tt, 0.5))) * edge_t;
      for (double& x : c) x *= 1 - 0.12 * crease;
    }
    for (int i = 0; i < 3; ++i) out[i] = uint8_t(std::clamp(c[i] + 0.5, 0.0, 255.0));
    out[3] = 255;
  }

  // RGB rows of the texture; rows split between two threads (each texel is a
  // pure function of its coordinates, so the result does not depend on the split).
  cv::Mat paint() const {
    cv::Mat img(kTex, kTex, CV_8UC3);
    auto rows = [&](int y0, int y1) {
      uint8_t px[4];
      for (int y = y0; y < y1; ++y) {
        uint8_t* row = img.ptr<uint8_t>(y);
        for (int x = 0; x < kTex; ++x) {
          texel((x + 0.5) / kTex, (y + 0.5) / kTex, px);
          row[x * 3 + 0] = px[2]; row[x * 3 + 1] = px[1]; row[x * 3 + 2] = px[0];  // BGR for OpenCV
        }
      }
    };
    run_threads(2, [&](int t) { t == 0 ? rows(kTex / 2, kTex) : rows(0, kTex / 2); });
    return img;
  }
};

// --- The binary buffer and accessors ------------------------------------------

glm::quat head_quat(const HeadPose& h) {
  const glm::dquat qy = glm::angleAxis(glm::radians(h.yaw_deg), dvec3(0, 1, 0));
  const glm::dquat qx = glm::angleAxis(glm::radians(h.pitch_deg), dvec3(1, 0, 0));
  const glm::dquat qz = glm::angleAxis(glm::radians(h.roll_deg), dvec3(0, 0, 1));
  return glm::quat(glm::normalize(qy * qx * qz));
}

// Skeleton: the head joint pivots at the top of the neck, the jaw at the
// temporomandibular joints just in front of the ears.
const dvec3 kHeadPivot{0, -0.04, -0.085};
const dvec3 kJawPivot{0, 0.028, -0.072};

// --- Syllables -> visemes ----------------------------------------------------

struct Segment {
  double t;  // key frame (may be fractional)
  MouthPose pose;
  double dominance, tau;  // weight and time constant (frames) of the dominance function
};

bool is_vowel(char ch) { return ch == 'a' || ch == 'e' || ch == 'i' || ch == 'o' || ch == 'u'; }

MouthPose vowel_pose(char v) {
  MouthPose p;
  switch (v) {
    case 'a': p.jaw_deg = 8.5; p.weights = {0.85, 0.15, 0, 0, 0}; break;
    case 'e': p.jaw_deg = 5.0; p.weights = {0.55, 0.6, 0, 0, 0}; break;
    case 'i': p.jaw_deg = 2.5; p.weights = {0.35, 0.95, 0, 0, 0}; break;
    case 'o': p.jaw_deg = 6.0; p.weights = {0.6, 0, 0.75, 0, 0}; break;
    default: p.jaw_deg = 2.5; p.weights = {0.3, 0, 1.0, 0, 0}; break;  // u
  }
  return p;
}
// Consonant pose with its dominance: lips that must close or touch the teeth
// win over the vowels around them; other consonants take their context.
MouthPose consonant_pose(char c, double& dom, double& tau) {
  MouthPose p;
  if (c == 'p' || c == 'b' || c == 'm') {
    p.jaw_deg = 0.3; p.weights = {0, 0, 0, 0, 1}; dom = 8; tau = 2.0;
  } else if (c == 'f' || c == 'v') {
    p.jaw_deg = 2.0; p.weights = {0, 0, 0, 1, 0}; dom = 4; tau = 2.0;
  } else if (c == 'w') {
    p.jaw_deg = 1.5; p.weights = {0.1, 0, 0.8, 0, 0}; dom = 1.5; tau = 2.5;
  } else {
    p.jaw_deg = 2.5; p.weights = {0.2, 0, 0, 0, 0}; dom = 0.35; tau = 2.5;
  }
  return p;
}

}  // namespace

int sentence_end(const std::vector<TimedSyllable>& syllables) {
  if (syllables.empty()) return kSentenceEnd;
  return syllables.back().frame < kSentenceEnd ? kSentenceEnd : syllables.back().frame + 10;
}

std::vector<MouthPose> mouth_track(uint64_t seed, const std::vector<TimedSyllable>& syllables, int frames, int fps) {
  std::vector<MouthPose> out(std::max(0, frames));
  if (syllables.empty() || frames <= 0) return out;
  const double ts = double(fps) / kFps;  // syllable frames are at kFps; tracks at fps
  const int end = sentence_end(syllables);
  Rng rng(seed_for(seed, 11));
  std::vector<Segment> seg;
  const double f0 = syllables.front().frame;
  seg.push_back({f0 - 4, MouthPose{}, 3, 3});
  seg.push_back({double(end) + 2, MouthPose{}, 3, 3});
  for (size_t i = 0; i < syllables.size(); ++i) {
    const double fs = syllables[i].frame, fe = i + 1 < syllables.size() ? syllables[i + 1].frame : end;
    const double L = std::max(1.0, fe - fs);
    const double amp = 1.0 + 0.08 * (2 * rng.uniform() - 1);  // the speaker's emphasis varies
    std::string onset, nucleus, coda;
    for (char ch : syllables[i].text) {
      ch = char(std::tolower(static_cast<unsigned char>(ch)));
      if (!std::isalpha(static_cast<unsigned char>(ch))) continue;
      if (is_vowel(ch) && coda.empty()) nucleus += ch;
      else if (nucleus.empty()) onset += ch;
      else coda += ch;
    }
    if (nucleus.empty()) {  // a syllable of consonants only ("nd"): spread them over it
      onset += coda;
      coda.clear();
    }
    const double n0 = onset.empty() || nucleus.empty() ? fs : fs + 0.3 * L;
    const double n1 = coda.empty() ? fe : fe - 0.2 * L;
    auto place = [&](const std::string& cs, double a, double b) {
      for (size_t k = 0; k < cs.size(); ++k) {
        double dom, tau;
        MouthPose p = consonant_pose(cs[k], dom, tau);
        seg.push_back({a + (b - a) * (k + 0.5) / cs.size(), p, dom, tau});
      }
    };
    place(onset, fs, nucleus.empty() ? fe : n0);
    for (size_t k = 0; k < nucleus.size(); ++k) {
      MouthPose p = vowel_pose(nucleus[k]);
      p.jaw_deg *= amp;
      for (double& x : p.weights) x = std::min(1.0, x * amp);
      seg.push_back({n0 + (n1 - n0) * (k + 0.5) / nucleus.size(), p, 1.0, 3.0});
    }
    place(coda, n1, fe);
  }
  for (int f = 0; f < frames; ++f) {
    const double t = f / ts;  // in syllable frames
    double den = 0, jaw = 0;
    std::array<double, 5> wsum{};
    for (const Segment& s : seg) {
      const double D = s.dominance * std::exp(-std::abs(t - s.t) / s.tau);
      den += D;
      jaw += D * s.pose.jaw_deg;
      for (int k = 0; k < 5; ++k) wsum[k] += D * s.pose.weights[k];
    }
    // Closed before the first syllable and from the sentence's end on.
    const double env = smoothstep(f0 - 1, f0 + 3, t) * smoothstep(end, end - 4, t);
    MouthPose& p = out[f];
    for (int k = 0; k < 5; ++k) p.weights[k] = env * wsum[k] / den;
    // Sealed lips hold the jaw and the opening shut.
    const double seal = 1 - p.weights[4];
    p.jaw_deg = env * jaw / den * seal;
    p.weights[0] *= seal;
  }
  return out;
}

std::vector<HeadPose> head_track(uint64_t seed, const std::vector<TimedSyllable>& syllables, int frames, int fps) {
  std::vector<HeadPose> out(std::max(0, frames));
  Rng rng(seed_for(seed, 12));
  double ph[7];
  for (double& p : ph) p = 2 * std::numbers::pi * rng.uniform();
  const double ts = double(fps) / kFps;
  const double f0 = syllables.empty() ? 12 : syllables.front().frame;
  const double end = sentence_end(syllables);
  for (int f = 0; f < frames; ++f) {
    const double t = f / ts, sec = double(f) / fps;
    const double up = smoothstep(f0 - 6, f0 + 10, t), down = smoothstep(end - 4, end + 16, t);
    HeadPose& h = out[f];
    h.yaw_deg = kHeadTurnDeg * up - (kHeadTurnDeg - 6.0) * down;
    const double talk = smoothstep(f0 - 2, f0 + 4, t) * smoothstep(end, end - 6, t);
    h.pitch_deg = 1.8 * std::sin(2 * std::numbers::pi * sec / 1.7 + ph[0]) +
                  1.0 * talk * std::sin(2 * std::numbers::pi * sec / 0.55 + ph[1]);
    h.roll_deg = 1.2 * std::sin(2 * std::numbers::pi * sec / 2.9 + ph[2]);
    h.translation = {0.003 * std::sin(2 * std::numbers::pi * sec / 2.3 + ph[3]),
                     0.002 * std::sin(2 * std::numbers::pi * sec / 1.9 + ph[4]),
                     0.003 * std::sin(2 * std::numbers::pi * sec / 3.1 + ph[5])};
  }
  return out;
}

namespace {

constexpr int kVertices = kRings * kN + kN;  // the rings, then one pole copy per fan triangle

// The face of the seed's speaker: eye distance from `sp`, small random
// variations of the nose, lips, chin and nose tip (no checks).
Face face_for(uint64_t seed, const Speaker& sp) {
  Face face;
  Rng r(seed_for(seed, 10));
  face.eye_x = sp.eye_distance_m / 2;
  face.nose_scale = 0.92 + 0.16 * r.uniform();
  face.lip_scale = 0.92 + 0.16 * r.uniform();
  face.chin_scale = 0.85 + 0.3 * r.uniform();
  face.nose_tip_y = 0.032 + 0.004 * r.uniform();
  return face;
}

// Vertices: kRings rings of kN, then kN pole copies (one per fan triangle,
// so each carries its own UV on the texture disc's rim); positions, UVs and
// the per-vertex generation data (no checks).
Mesh head_vertices(const Face& face) {
  Mesh m;
  const int nv = kVertices;
  m.pos.resize(nv); m.uv.resize(nv); m.q.resize(nv); m.ring_bv.resize(nv); m.cs.resize(nv); m.sn.resize(nv);
  for (int k = 0; k < kRings; ++k) {
    const double b = ring_b(face, k), A = ring_a(face, b);
    for (int j = 0; j < kN; ++j) {
      double c, s;
      ring_angle(j, c, s);
      const dvec2 q(A * c, b * s);
      const int i = vid(k, j);
      m.q[i] = q; m.ring_bv[i] = b; m.cs[i] = c; m.sn[i] = s;
      m.pos[i] = glm::vec3(face.sample(q).p);
    }
  }
  const dvec3 pole = face.C + face.base_radius(-face.a) * (-face.a);
  for (int j = 0; j < kN; ++j) {
    const int i = kRings * kN + j;
    double c0, s0, c1, s1;
    ring_angle(j, c0, s0);
    ring_angle(j + 1, c1, s1);
    const double ang = std::atan2(s0 + s1, c0 + c1);
    m.q[i] = dvec2(std::cos(ang), std::sin(ang)) * face.Q * 0.9995;
    m.ring_bv[i] = face.Q; m.cs[i] = 0; m.sn[i] = 0;
    m.pos[i] = glm::vec3(pole);
  }
  for (int i = 0; i < nv; ++i)
    m.uv[i] = glm::vec2(float(0.5 + m.q[i].x / (2 * face.Q)), float(0.5 - m.q[i].y / (2 * face.Q)));
  return m;
}

// Triangles: quads between rings (counter-clockwise seen from outside), a
// fan to the pole; nothing inside ring 0 (no checks).
void add_triangles(Mesh& m) {
  for (int k = 0; k + 1 < kRings; ++k)
    for (int j = 0; j < kN; ++j) {
      const uint32_t a = vid(k, j), b = vid(k + 1, j), c = vid(k + 1, j + 1), d = vid(k, j + 1);
      m.idx.insert(m.idx.end(), {a, b, c, a, c, d});
    }
  for (int j = 0; j < kN; ++j)
    m.idx.insert(m.idx.end(), {uint32_t(vid(kRings - 1, j)), uint32_t(kRings * kN + j), uint32_t(vid(kRings - 1, j + 1))});
}

// Smooth normals (area-weighted; the pole copies share one) (no checks).
void add_normals(Mesh& m) {
  const int nv = kVertices;
  std::vector<dvec3> acc(nv, dvec3(0));
  for (size_t t = 0; t < m.idx.size(); t += 3) {
    const dvec3 p0(m.pos[m.idx[t]]), p1(m.pos[m.idx[t + 1]]), p2(m.pos[m.idx[t + 2]]);
    const dvec3 n = glm::cross(p1 - p0, p2 - p0);
    for (int k = 0; k < 3; ++k) acc[m.idx[t + k]] += n;
  }
  dvec3 pn(0);
  for (int j = 0; j < kN; ++j) pn += acc[kRings * kN + j];
  for (int j = 0; j < kN; ++j) acc[kRings * kN + j] = pn;
  m.nrm.resize(nv);
  for (int i = 0; i < nv; ++i) m.nrm[i] = glm::vec3(glm::normalize(acc[i]));
}

// Skin weights: the jaw carries the lower face below the line from the
// mouth corners to the jaw joints; at the lips the lower lip follows it by
// a smoothstep of -sin of its ring angle, so the corners stay pinned and
// the opening is a lens (no checks).
void add_skin_weights(Mesh& m) {
  const int nv = kVertices;
  m.joints.assign(nv, {0, 1, 0, 0});  // a joint with zero weight is written as 0 (glTF validator)
  m.weights.resize(nv);
  for (int i = 0; i < nv; ++i) {
    const glm::vec3& p = m.pos[i];
    const double line = lerp(0.0, kJawPivot.y - 0.004, smoothstep(-0.005, kJawPivot.z, p.z));
    double wb = smoothstep(0.008, -0.008, p.y - line);
    wb *= smoothstep(-0.115, -0.075, p.z);   // behind the jaw angle: skull and neck
    wb *= smoothstep(-0.115, -0.06, p.y);    // the throat stays with the head
    const double wn = smoothstep(0, 1, -m.sn[i]);  // flat at s = 0: no crease beyond the corners
    double wj = lerp(wn, wb, smoothstep(0.006, 0.03, m.ring_bv[i]));
    if (i >= kRings * kN) wj = 0;
    const float wf = float(clamp01(wj));
    m.weights[i] = glm::vec4(1.0f - wf, wf, 0, 0);
    if (wf == 0.0f) m.joints[i][1] = 0;
  }
}

// Morph targets: the five fields on the ring vertices, zero at the pole (no checks).
void add_morph_targets(Mesh& m) {
  m.targets.assign(5, std::vector<glm::vec3>(kVertices, glm::vec3(0)));
  for (int i = 0; i < kRings * kN; ++i) {
    std::array<dvec3, 5> d;
    morph_fields(m.ring_bv[i], m.cs[i], m.sn[i], m.q[i], d);
    for (int t = 0; t < 5; ++t) m.targets[t][i] = glm::vec3(d[t]);
  }
}

// The inner lip loop: ring 0, the upper lip left to right in X, then the
// lower lip back (no checks).
std::vector<int> inner_lip_loop() {
  const int jl = kN / 2, jr = 0;  // corners: smallest X at j = kN/2 (q.x = -w), largest at j = 0
  std::vector<int> inner;
  for (int j = jl; j >= jr; --j) inner.push_back(vid(0, j));           // upper lip, left to right in X
  for (int j = kN - 1; j > jl; --j) inner.push_back(vid(0, j));        // lower lip back
  return inner;
}

// ANS: on the upper midline, the last vertex below the nose's underside
// (where the surface starts to come forward again toward the nose tip);
// -1 when none (no checks).
int ans_vertex(const Mesh& m, const Face& face) {
  int ans = -1;
  const int jm = kN / 4;
  double zmin = 1e9;
  for (int k = 1; k < kRings; ++k) {
    const glm::vec3& p = m.pos[vid(k, jm)];
    if (p.y > face.nose_tip_y) break;
    if (p.y > 0.008 && p.z < zmin) { zmin = p.z; ans = vid(k, jm); }
  }
  return ans;
}

// Chin: the lowest lower-midline vertex that still faces forward; -1 when
// none (no checks).
int chin_vertex(const Mesh& m) {
  int chin = -1;
  const int jc = 3 * kN / 4;
  double ymin = 1e9;
  for (int k = 1; k < kRings; ++k) {
    const int i = vid(k, jc);
    if (m.pos[i].y > -0.02) continue;
    if (m.nrm[i].z < 0.45) break;
    if (m.pos[i].y < ymin) { ymin = m.pos[i].y; chin = i; }
  }
  return chin;
}

// The left eye: the front ring vertex (+X) nearest the eye centre; -1 when
// none (no checks).
int eye_vertex(const Mesh& m, const Face& face) {
  int eye_l = -1;
  double best = 1e9;
  for (int i = 0; i < kRings * kN; ++i) {
    const glm::vec3& p = m.pos[i];
    if (p.z < -0.04 || p.x < 0) continue;
    const double dd = std::hypot(p.x - face.eye_x, p.y - face.eye_y);
    if (dd < best) { best = dd; eye_l = i; }
  }
  return eye_l;
}

// The landmarks object (and the eye vertices, the right one the left's
// mirror); checks every search found its vertex.
json find_landmarks(const Mesh& m, const Face& face, int& eye_l, int& eye_r) {
  const std::vector<int> inner = inner_lip_loop();
  const int ans = ans_vertex(m, face), chin = chin_vertex(m);
  eye_l = eye_vertex(m, face);
  if (ans < 0 || chin < 0 || eye_l < 0) throw std::logic_error("make_head: landmark search failed");
  eye_r = vid(eye_l / kN, mirror_j(eye_l % kN));
  return {{"format", "innermouth-landmarks"}, {"version", 1}, {"mesh", 0}, {"ans", ans}, {"chin", chin},
          {"eye_left", eye_l}, {"eye_right", eye_r}, {"inner_lip", inner}};
}

// The skin texture as PNG, irises at the eye vertices; checks the encoding.
std::vector<uint8_t> skin_png(const Face& face, const Speaker& sp, uint64_t seed, const Mesh& m, int eye_l, int eye_r) {
  Painter painter{face, sp, seed, dvec2(m.pos[eye_l].x, m.pos[eye_l].y), dvec2(m.pos[eye_r].x, m.pos[eye_r].y)};
  const cv::Mat tex = painter.paint();
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", tex, png, {cv::IMWRITE_PNG_COMPRESSION, 6}))
    throw std::runtime_error("make_head: PNG encoding failed");
  return png;
}

// Accessor indices of the mesh's primitive.
struct MeshAccessors {
  int idx, pos, nrm, uv, jnt, wgt;
  json targets;  // [{"POSITION": accessor}] per morph target
};

// The mesh's accessors in the buffer: indices, positions, normals, UVs,
// joints, weights, the morph targets (no checks).
MeshAccessors add_mesh_accessors(GlbBuilder& g, const Mesh& m) {
  MeshAccessors a;
  a.idx = g.indices(m.idx);
  a.pos = g.vec3s(m.pos, 34962, true);
  a.nrm = g.vec3s(m.nrm, 34962, false);
  std::vector<float> uvf;
  for (const auto& t : m.uv) { uvf.push_back(t.x); uvf.push_back(t.y); }
  a.uv = g.floats(uvf, 2, "VEC2", 34962, false);
  a.jnt = [&] {
    const int vw = g.view(m.joints.data(), m.joints.size() * 4, 34962);
    g.accessors.push_back({{"bufferView", vw}, {"componentType", 5121}, {"count", m.joints.size()}, {"type", "VEC4"}});
    return int(g.accessors.size()) - 1;
  }();
  std::vector<float> wf;
  for (const auto& w : m.weights) { wf.push_back(w.x); wf.push_back(w.y); wf.push_back(w.z); wf.push_back(w.w); }
  a.wgt = g.floats(wf, 4, "VEC4", 34962, false);
  a.targets = json::array();
  for (int t = 0; t < 5; ++t) a.targets.push_back({{"POSITION", g.vec3s(m.targets[t], 34962, true)}});
  return a;
}

// Inverse bind matrices: the joints' rest transforms are pure translations,
// taken from the float node translations so bind pose and matrices agree
// (no checks).
int add_inverse_binds(GlbBuilder& g, const glm::vec3& head_t, const glm::vec3& jaw_global) {
  std::vector<float> ibm(32, 0.0f);
  for (int k = 0; k < 2; ++k) {
    const glm::vec3 tr = k == 0 ? head_t : jaw_global;
    float* M = ibm.data() + 16 * k;  // column-major
    M[0] = M[5] = M[10] = M[15] = 1.0f;
    M[12] = float(-tr.x); M[13] = float(-tr.y); M[14] = float(-tr.z);
  }
  return g.floats(ibm, 16, "MAT4", 0, false);
}

// Accessor indices of the animation's keyframes.
struct TrackAccessors {
  int time, head_rot, head_tr, jaw_rot, morph;
};

// The keyframes of every frame: times, head rotation and translation
// (about the head joint's rest translation), jaw rotation, morph weights
// (no checks).
TrackAccessors add_track_accessors(GlbBuilder& g, const std::vector<HeadPose>& head, const std::vector<MouthPose>& mouth,
                                   int frames, int fps, const glm::vec3& head_t) {
  std::vector<float> times(frames), head_rot, head_tr, jaw_rot, morph;
  for (int f = 0; f < frames; ++f) {
    times[f] = float(double(f) / fps);
    const glm::quat hq = head_quat(head[f]);
    head_rot.insert(head_rot.end(), {hq.x, hq.y, hq.z, hq.w});
    head_tr.insert(head_tr.end(), {head_t.x + float(head[f].translation[0]), head_t.y + float(head[f].translation[1]),
                                   head_t.z + float(head[f].translation[2])});
    const glm::quat jq(glm::angleAxis(mouth[f].jaw_deg * std::numbers::pi / 180, dvec3(1, 0, 0)));
    jaw_rot.insert(jaw_rot.end(), {jq.x, jq.y, jq.z, jq.w});
    for (int t = 0; t < 5; ++t) morph.push_back(float(mouth[f].weights[t]));
  }
  TrackAccessors a;
  a.time = g.floats(times, 1, "SCALAR", 0, true);
  a.head_rot = g.floats(head_rot, 4, "VEC4", 0, false);
  a.head_tr = g.floats(head_tr, 3, "VEC3", 0, false);
  a.jaw_rot = g.floats(jaw_rot, 4, "VEC4", 0, false);
  a.morph = g.floats(morph, 1, "SCALAR", 0, false);
  return a;
}

// The glTF document: scene, nodes (face, head and jaw joints), skin, mesh
// with its landmarks, skin material and texture, the speech animation (no
// checks).
json gltf_document(const MeshAccessors& ma, const TrackAccessors& ta, int a_ibm, int v_png, const json& lm,
                   const glm::vec3& head_t, const glm::vec3& jaw_t) {
  json names = json::array();
  for (const char* n : kHeadTargetNames) names.push_back(n);
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "innermouth synth::make_head"}};
  doc["scene"] = 0;
  doc["scenes"] = json::array({{{"name", "talking_head"}, {"nodes", {0, 1}}}});
  doc["nodes"] = json::array({
      {{"name", "face"}, {"mesh", 0}, {"skin", 0}},
      {{"name", "head"}, {"translation", {head_t.x, head_t.y, head_t.z}}, {"children", {2}}},
      {{"name", "jaw"}, {"translation", {jaw_t.x, jaw_t.y, jaw_t.z}}},
  });
  doc["skins"] = json::array({{{"name", "head_jaw"}, {"joints", {1, 2}}, {"skeleton", 1}, {"inverseBindMatrices", a_ibm}}});
  json prim = {{"attributes", {{"POSITION", ma.pos}, {"NORMAL", ma.nrm}, {"TEXCOORD_0", ma.uv}, {"JOINTS_0", ma.jnt},
                               {"WEIGHTS_0", ma.wgt}}},
               {"indices", ma.idx}, {"material", 0}, {"mode", 4}, {"targets", ma.targets}};
  doc["meshes"] = json::array({{{"name", "head"}, {"primitives", {prim}}, {"weights", {0, 0, 0, 0, 0}},
                                {"extras", {{"targetNames", names}, {"innermouth_landmarks", lm}}}}});
  doc["materials"] = json::array({{{"name", "skin"},
                                   {"pbrMetallicRoughness",
                                    {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}},
                                   {"doubleSided", true}}});
  doc["samplers"] = json::array({{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}}});
  doc["textures"] = json::array({{{"sampler", 0}, {"source", 0}}});
  doc["images"] = json::array({{{"name", "skin"}, {"bufferView", v_png}, {"mimeType", "image/png"}}});
  json samplers = json::array(), channels = json::array();
  auto channel = [&](int out, int node, const char* path) {
    samplers.push_back({{"input", ta.time}, {"output", out}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", int(samplers.size()) - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  channel(ta.head_rot, 1, "rotation");
  channel(ta.head_tr, 1, "translation");
  channel(ta.jaw_rot, 2, "rotation");
  channel(ta.morph, 0, "weights");
  doc["animations"] = json::array({{{"name", "speech"}, {"samplers", samplers}, {"channels", channels}}});
  return doc;
}

}  // namespace

HeadAsset make_head(uint64_t seed, const Speaker& sp, const std::vector<TimedSyllable>& syllables, int frames,
                    int fps) {
  if (frames < 2 || fps <= 0) throw std::invalid_argument("make_head: frames >= 2 and fps > 0 expected");
  const Face face = face_for(seed, sp);
  Mesh m = head_vertices(face);
  add_triangles(m);
  add_normals(m);
  add_skin_weights(m);
  add_morph_targets(m);
  int eye_l = -1, eye_r = -1;
  const json lm = find_landmarks(m, face, eye_l, eye_r);
  const std::vector<uint8_t> png = skin_png(face, sp, seed, m, eye_l, eye_r);

  // Tracks.
  const std::vector<MouthPose> mouth = mouth_track(seed, syllables, frames, fps);
  const std::vector<HeadPose> head = head_track(seed, syllables, frames, fps);

  // Buffers and JSON.
  GlbBuilder g;
  const MeshAccessors ma = add_mesh_accessors(g, m);
  const glm::vec3 head_t(kHeadPivot), jaw_t(kJawPivot - kHeadPivot), jaw_global = head_t + jaw_t;
  const int a_ibm = add_inverse_binds(g, head_t, jaw_global);
  const TrackAccessors ta = add_track_accessors(g, head, mouth, frames, fps, head_t);
  const int v_png = g.view(png.data(), png.size(), 0);
  json doc = gltf_document(ma, ta, a_ibm, v_png, lm, head_t, jaw_t);
  HeadAsset out;
  out.glb = g.finish(doc);
  out.landmarks_json = lm.dump(2) + "\n";
  return out;
}

}  // namespace im::synth
