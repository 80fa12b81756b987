#include "core/parallel.h"
#include "synth/mouth_images.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <thread>

#include "core/error.h"
#include "synth/rng.h"

namespace im::synth {
namespace {

constexpr int kW = kMouthImageWidth, kH = kMouthImageHeight;
constexpr int kLabels = 11;
enum Label { kA, kI, kU, kE, kO, kTe, kRe, kJe, kTh, kFa, kVa };

// ---------------------------------------------------------------- small maths

struct C3 {
  float r, g, b;
};
inline C3 operator+(C3 a, C3 b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
inline C3 operator-(C3 a, C3 b) { return {a.r - b.r, a.g - b.g, a.b - b.b}; }
inline C3 operator*(C3 a, float k) { return {a.r * k, a.g * k, a.b * k}; }
inline C3 operator*(C3 a, C3 b) { return {a.r * b.r, a.g * b.g, a.b * b.b}; }
inline C3 mixc(C3 a, C3 b, float t) { return a + (b - a) * t; }
inline float clamp01(float v) { return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v); }
inline float mixf(float a, float b, float t) { return a + (b - a) * t; }
inline float smooth(float e0, float e1, float x) {
  const float t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3.0f - 2.0f * t);
}
// Coverage of a pixel by a half-plane at signed distance d (px, + inside):
// the analytic anti-aliasing every edge here goes through.
inline float cov(float d) { return clamp01(d + 0.5f); }
inline float sq(float v) { return v * v; }
// exp(-t) for t >= 0, cut to zero past t = 8 where it no longer shows.
inline float fall(float t) { return t >= 8.0f ? 0.0f : std::exp(-t); }
// exp(-t*t), zero where it no longer shows (most calls: saves the exp).
inline float gauss(float t) {
  const float t2 = t * t;
  return t2 >= 12.0f ? 0.0f : std::exp(-t2);
}
// Slope factor: a vertical offset from a curve y = F(x) of slope s, times
// this, is (to first order) the distance from the curve.
inline float slope_k(float s) { return 1.0f / std::sqrt(1.0f + s * s); }

void check_args(int n, int subjects) {
  if (n < 1)
    throw UsageError("mouth database: image count must be at least 1 (got " + std::to_string(n) + ")");
  if (subjects < 1 || subjects > kMouthDbMaxSubjects)
    throw UsageError("mouth database: subjects must be between 1 and " + std::to_string(kMouthDbMaxSubjects) +
                     " (got " + std::to_string(subjects) + ")");
}

// value_noise (synth/rng.h) at (x * fx + ox, y * fy + oy) over a box, with
// the lattice hashed once per image instead of four times per pixel: the
// noise was most of the render time. Same hash, same interpolation.
class NoiseGrid {
 public:
  NoiseGrid() = default;
  NoiseGrid(float fx, float fy, float ox, float oy, uint64_t seed, float x0, float x1, float y0, float y1)
      : fx_(fx), fy_(fy), ox_(ox), oy_(oy) {
    ix0_ = int(std::floor(x0 * fx + ox)) - 1;
    iy0_ = int(std::floor(y0 * fy + oy)) - 1;
    nx_ = int(std::floor(x1 * fx + ox)) + 3 - ix0_;
    ny_ = int(std::floor(y1 * fy + oy)) + 3 - iy0_;
    v_.resize(size_t(nx_) * size_t(ny_));
    for (int iy = 0; iy < ny_; ++iy)
      for (int ix = 0; ix < nx_; ++ix) v_[size_t(iy) * size_t(nx_) + size_t(ix)] = hash01(ix0_ + ix, iy0_ + iy, seed);
  }
  float at(float x, float y) const {
    const float X = x * fx_ + ox_, Y = y * fy_ + oy_;
    const float fX = std::floor(X), fY = std::floor(Y);
    // Outside the box (never asked for) clamps to its border.
    const int ix = std::clamp(int(fX) - ix0_, 0, nx_ - 2), iy = std::clamp(int(fY) - iy0_, 0, ny_ - 2);
    float tx = X - fX, ty = Y - fY;
    tx = tx * tx * (3.0f - 2.0f * tx);
    ty = ty * ty * (3.0f - 2.0f * ty);
    const float* r0 = v_.data() + size_t(iy) * size_t(nx_) + size_t(ix);
    const float* r1 = r0 + nx_;
    const float top = r0[0] + (r0[1] - r0[0]) * tx, bottom = r1[0] + (r1[1] - r1[0]) * tx;
    return top + (bottom - top) * ty;
  }

 private:
  float fx_ = 1, fy_ = 1, ox_ = 0, oy_ = 0;
  int ix0_ = 0, iy0_ = 0, nx_ = 2, ny_ = 2;
  std::vector<float> v_ = std::vector<float>(4, 0.5f);
};

// ---------------------------------------------------------------- the plan

// Frames per (subject, label) pair, index s * 11 + l. The n % (K*11) pairs
// that get one frame more are taken in the order c -> (c mod K,
// (c + c / lcm(K,11)) mod 11): a bijection of [0, K*11) onto the pairs whose
// every prefix is balanced over subjects and over labels alike.
std::vector<int> frame_counts(int n, int K) {
  const int combos = K * kLabels, q = n / combos, r = n % combos;
  const int lcm = K / std::gcd(K, kLabels) * kLabels;
  std::vector<int> count(size_t(combos), q);
  for (int c = 0; c < r; ++c) ++count[size_t(c % K) * kLabels + size_t((c + c / lcm) % kLabels)];
  return count;
}

struct Slot {
  int subject, label, frame, frames;
};

Slot locate(int n, int K, int index) {
  const std::vector<int> count = frame_counts(n, K);
  int start = 0;
  for (int c = 0; c < K * kLabels; ++c) {
    if (index < start + count[size_t(c)]) return {c / kLabels, c % kLabels, index - start, count[size_t(c)]};
    start += count[size_t(c)];
  }
  return {0, 0, 0, 1};  // unreachable for 0 <= index < n
}

// ---------------------------------------------------------------- subjects

constexpr int kUpperTeeth = 6;  // per side: central, lateral, canine, 2 premolars, 1st molar
constexpr int kLowerTeeth = 5;

struct Tooth {
  float w;      // width along the arch (px)
  float h;      // crown height (px)
  float lift;   // how much shorter than the central incisor (px)
  float shade;  // brightness factor
  float warm;   // yellowness
  float tilt;   // slope of the incisal edge across the tooth
};

struct Subject {
  C3 skin, lip, gum, teeth, cavity, tongue;
  float W0;        // half mouth width at rest (corner x)
  float TU, TL;    // upper and lower lip thickness at the centre
  float jc;        // corner height (negative: corners up)
  float raise;     // how far the upper lip lifts (gum show)
  float u0;        // upper incisal edge below the lip line at rest
  float overbite;  // vertical overlap of the incisors when closed
  float R, Rl;     // radius of the upper / lower arch (projection of widths)
  float gap;       // width of the dark lines between teeth
  float gap_dark;  // and how dark they are
  float midgap;    // extra gap between the central incisors (diastema)
  float bow;       // x of the peaks of the cupid's bow
  float cx, cy;    // mouth centre in the image
  std::array<Tooth, 2 * kUpperTeeth> up;
  std::array<Tooth, 2 * kLowerTeeth> lo;
  uint64_t tex;    // noise seed of this person's skin, lips and teeth
};

// The skin tones the subjects are spread over, light to deep (sRGB 0..255).
constexpr C3 kTones[] = {{236, 196, 176}, {222, 172, 146}, {200, 148, 116},
                         {172, 120, 88},  {134, 90, 66},   {98, 66, 52}};

Subject make_subject(uint64_t seed, int s, int K) {
  Subject S;
  // Tones are stratified over a seeded permutation of the subjects, so two
  // subjects of one database never get nearly the same skin.
  std::vector<int> perm(static_cast<size_t>(K));
  std::iota(perm.begin(), perm.end(), 0);
  Rng pr(seed_for(seed, 0x70e4, uint64_t(K)));
  for (int i = K - 1; i > 0; --i) std::swap(perm[size_t(i)], perm[size_t(pr.below(i + 1))]);

  Rng r(seed_for(seed, 0x5b1ec7, uint64_t(s)));
  auto u = [&](float a, float b) { return float(r.uniform(a, b)); };
  const float t = (float(perm[size_t(s)]) + u(0.15f, 0.85f)) / float(K);
  const float ft = t * 5.0f;
  const int ti = std::min(4, int(ft));
  S.skin = mixc(kTones[ti], kTones[ti + 1], ft - float(ti));
  S.skin.r *= u(0.97f, 1.04f);
  S.skin.b *= u(0.94f, 1.05f);
  S.lip = S.skin * C3{u(0.80f, 0.88f), 0.50f + 0.20f * t + u(-0.03f, 0.03f), 0.58f + 0.30f * t + u(-0.04f, 0.04f)};
  S.gum = mixc(C3{208, 104, 114}, C3{150, 78, 86}, 0.6f * t) * u(0.94f, 1.04f);
  S.teeth = C3{232, 224, 206} * u(0.90f, 1.02f);
  S.teeth.b *= u(0.86f, 1.0f);
  S.teeth.g *= u(0.96f, 1.0f);
  S.cavity = C3{u(40, 52), u(12, 18), u(15, 22)};
  S.tongue = C3{u(188, 206), u(94, 112), u(100, 116)};

  S.W0 = u(58, 66);
  S.TU = u(13.0f, 19.0f);
  S.TL = u(17.0f, 24.0f);
  S.jc = u(-2.0f, 1.5f);
  S.raise = u(0.8f, 1.25f);
  S.u0 = u(0.5f, 2.5f);
  S.overbite = u(2.0f, 4.0f);
  S.R = u(40, 46);
  S.Rl = S.R * u(0.86f, 0.92f);
  S.gap = u(0.6f, 1.3f);
  S.gap_dark = u(0.25f, 0.55f);
  S.midgap = r.uniform() < 0.2 ? u(1.2f, 2.6f) : 0.0f;
  S.bow = u(9, 14);
  S.cx = u(-4, 4);
  S.cy = 93.0f + u(-4, 4);

  const float tw = u(0.92f, 1.08f), th = u(0.9f, 1.12f);
  constexpr float uw[kUpperTeeth] = {13.0f, 9.8f, 9.6f, 8.2f, 7.8f, 9.8f};
  constexpr float uh[kUpperTeeth] = {15.5f, 13.0f, 15.0f, 12.0f, 11.0f, 9.5f};
  constexpr float ul[kUpperTeeth] = {0.0f, 1.4f, 0.7f, 1.8f, 2.6f, 3.4f};
  constexpr float lw[kLowerTeeth] = {6.8f, 7.3f, 8.0f, 8.2f, 8.4f};
  constexpr float lh[kLowerTeeth] = {10.0f, 10.0f, 11.0f, 9.5f, 9.0f};
  constexpr float ll[kLowerTeeth] = {0.0f, 0.2f, -0.4f, 0.6f, 1.2f};
  for (int side = 0; side < 2; ++side) {
    for (int i = 0; i < kUpperTeeth; ++i)
      S.up[size_t(side * kUpperTeeth + i)] = {uw[i] * tw * u(0.96f, 1.04f), uh[i] * th, ul[i] + u(-0.5f, 0.5f),
                                              u(0.93f, 1.05f), u(0.0f, 1.0f), u(-0.08f, 0.08f)};
    for (int i = 0; i < kLowerTeeth; ++i)
      S.lo[size_t(side * kLowerTeeth + i)] = {lw[i] * tw * u(0.95f, 1.05f), lh[i] * th, ll[i] + u(-0.4f, 0.4f),
                                              u(0.92f, 1.04f), u(0.0f, 1.0f), u(-0.08f, 0.08f)};
  }
  S.tex = seed_for(seed, 0x7e8, uint64_t(s));
  return S;
}

// ---------------------------------------------------------------- poses

// The mouth at a label's peak, relative to the subject's rest shape.
struct LabelShape {
  float wscale;     // mouth width factor (spread /i/, rounded /u/)
  float wo;         // opening half width / mouth half width
  float hu, hl;     // opening above / below the lip line at the centre (px)
  float pu, pl;     // exponents of the opening's upper / lower contour
  float tu, tl;     // lip thickness factors (rounded lips protrude)
  float lower_vis;  // lower teeth showing above the lower lip (px)
  float corner;     // corner lift (negative: up)
};
constexpr LabelShape kShapes[kLabels] = {
    /* a  */ {1.00f, 0.86f, 17.0f, 36.0f, 0.55f, 0.60f, 0.85f, 0.90f, 6.0f, 0.0f},
    /* i  */ {1.10f, 0.80f, 5.5f, 7.5f, 0.35f, 0.40f, 0.80f, 0.85f, 4.0f, -2.0f},
    /* u  */ {0.62f, 0.40f, 5.5f, 7.0f, 0.50f, 0.50f, 1.25f, 1.15f, -4.0f, 0.5f},
    /* e  */ {1.05f, 0.76f, 10.0f, 19.0f, 0.50f, 0.55f, 0.88f, 0.90f, 5.0f, -1.0f},
    /* o  */ {0.74f, 0.62f, 10.0f, 17.0f, 0.50f, 0.50f, 1.10f, 1.05f, 2.0f, 0.5f},
    /* te */ {1.02f, 0.70f, 10.0f, 18.0f, 0.50f, 0.55f, 0.90f, 0.92f, 4.0f, -0.5f},
    /* re */ {0.97f, 0.62f, 10.0f, 19.0f, 0.50f, 0.55f, 0.95f, 0.95f, 3.0f, 0.0f},
    /* je */ {1.04f, 0.72f, 9.0f, 15.0f, 0.45f, 0.50f, 0.90f, 0.90f, 4.0f, -1.0f},
    /* θe */ {1.03f, 0.70f, 10.0f, 16.0f, 0.50f, 0.55f, 0.90f, 0.95f, 3.0f, -0.5f},
    /* fa */ {1.02f, 0.62f, 11.0f, -6.0f, 0.50f, 0.50f, 0.90f, 0.72f, 0.0f, 0.0f},
    /* va */ {1.00f, 0.58f, 10.0f, -5.0f, 0.50f, 0.50f, 0.92f, 0.76f, 0.0f, 0.0f},
};

enum class Tongue { kNone, kDorsum, kTip, kUnder, kForward };

struct Pose {
  int label = 0;
  float open = 0;       // 0 closed .. 1 the label's peak
  float W, jc, wo, hu, hl, pu, pl, TU, TL;
  float yU, yL;         // upper / lower incisal edge at the centre
  bool tuck = false;    // /f v/: the lower lip under the upper teeth
  Tongue tongue = Tongue::kNone;
  float t_top = 0, t_curv = 0, t_bright = 0;
  float t_recede = 0.5f;  // how much darker the tongue is at its top edge (further back)
};

Pose make_pose(const Subject& S, int label, float o, Rng& r) {
  const LabelShape& L = kShapes[label];
  auto var = [&](float amount) { return 1.0f + amount * std::clamp(float(r.normal()), -2.5f, 2.5f); };
  Pose P;
  P.label = label;
  P.open = o;
  P.W = S.W0 * (1.0f + (L.wscale - 1.0f) * o) * var(0.01f);
  P.jc = S.jc + L.corner * o;
  // Lips part in the middle first: the opening widens as it grows.
  P.wo = P.W * L.wo * (0.55f + 0.45f * o) * var(0.03f);
  P.hu = L.hu * o * S.raise * var(0.05f);
  P.hl = L.hl * o * var(0.05f);
  P.pu = L.pu;
  P.pl = L.pl;
  P.TU = S.TU * (1.0f + (L.tu - 1.0f) * o);
  P.TL = S.TL * (1.0f + (L.tl - 1.0f) * o);
  P.yU = S.u0;
  P.tuck = label == kFa || label == kVa;
  // The jaw drops so that lower_vis px of the lower teeth show above the
  // lower lip; when tucked the lower teeth stay closed behind the lip.
  const float J = P.tuck ? 0.0f : std::max(0.0f, P.hl - L.lower_vis * o - P.yU + S.overbite);
  P.yL = P.yU - S.overbite + J;

  const float gapT = P.yL - P.yU, ww = std::max(4.0f, P.wo);
  switch (label) {
    case kA:  // low and flat, just above the lower incisors
      P.tongue = Tongue::kDorsum;
      P.t_top = P.yL - 9.0f * o;
      P.t_curv = 9.0f / sq(0.7f * ww);
      P.t_bright = 0.72f;
      break;
    case kE:  // front of the tongue visible, halfway up
      P.tongue = Tongue::kDorsum;
      P.t_top = P.yU + 0.45f * gapT;
      P.t_curv = 6.0f / sq(0.7f * ww);
      P.t_bright = 0.95f;
      P.t_recede = 0.35f;
      break;
    case kI:  // high but behind the nearly closed teeth
      P.tongue = Tongue::kDorsum;
      P.t_top = P.yL - 0.5f;
      P.t_curv = 4.0f / sq(0.7f * ww);
      P.t_bright = 0.55f;
      break;
    case kO:  // back and low: only a dim glimpse
      P.tongue = Tongue::kDorsum;
      P.t_top = P.yL - 1.5f * o;
      P.t_curv = 6.0f / sq(0.7f * ww);
      P.t_bright = 0.5f;
      break;
    case kTe:  // tip raised to the alveolar ridge, behind the upper incisors
      P.tongue = Tongue::kTip;
      P.t_top = P.yU - 3.0f;
      P.t_curv = std::max(0.0f, P.yL - P.t_top) / sq(0.42f * ww);
      P.t_bright = 0.92f;
      break;
    case kRe:  // tip curled up and back: the underside faces the camera
      P.tongue = Tongue::kUnder;
      P.t_top = P.yU - 1.0f;
      P.t_curv = std::max(0.0f, P.yL - P.t_top) / sq(0.30f * ww);
      P.t_bright = 0.82f;
      break;
    case kJe:  // body high, front fills the gap between the rows
      P.tongue = Tongue::kDorsum;
      P.t_top = P.yU + std::max(2.0f, 0.18f * gapT);
      P.t_curv = 3.5f / sq(0.8f * ww);
      P.t_bright = 1.0f;
      P.t_recede = 0.15f;
      break;
    case kTh:  // tip forward between the teeth, in front of the lower row
      P.tongue = Tongue::kForward;
      P.t_top = P.yU - 1.5f;
      P.t_curv = 10.0f / sq(0.45f * ww);
      P.t_bright = 1.12f;
      break;
    default:  // /u/ and /f v/: the tongue does not show
      P.tongue = Tongue::kNone;
      break;
  }
  return P;
}

// ---------------------------------------------------------------- per column

// One tooth as seen in one image column.
struct ToothCol {
  bool on = false;
  int i = 0;           // 0 = central incisor
  float tl = 0;        // 0..1 across the tooth
  float db = 0;        // px to the nearest side of the tooth
  float edge = 0;      // incisal edge y
  float margin = 0;    // gum margin y
  float kedge = 1;     // slope factor of the edge
  float end = 0;       // px inside the end of the arch (gum stops there)
  C3 base{0, 0, 0};    // enamel colour, depth shading included
};

struct Col {
  float x = 0;
  bool lip = false, open = false;
  float j = 0, ui = 0, li = 0, uo = 0, lo = 0, mid = 0;
  float kui = 1, kli = 1, kuo = 1, klo = 1;
  float prof_l = 0;    // lower lip thickness profile (shadow under it)
  float buccal = 1;    // darkening toward the corners of the opening
  float closed = 1;    // 1 where the lips touch
  ToothCol up, lo_t;
  float t_top = 1e9f, kt = 1;
  // x-only factors of the shading, computed once per column.
  float sk = 1, nose = 0, chin = 0, peri = 0, ridge = 0, sqrt_prof_l = 0;
  float hl_u = 0, hl_l = 0, spec_x = 0, rx = 0;
};

// y-only factors of the skin shading, once per row.
struct Row {
  float y, top, nose, chin, peri, fold, fold_x;
};

// The noise layers of one image.
struct Tex {
  NoiseGrid n1, n2, n3, n4;             // skin: blotches, mottle, fine, pores
  NoiseGrid crease, fine;               // lips
  NoiseGrid cavity, papillae, enamel;   // inside the mouth
};

struct Curves {
  float j, ui, li, uo, lo, prof_l;
};

Curves lip_curves(const Subject& S, const Pose& P, float x) {
  Curves c;
  const float ax = std::fabs(x);
  const float rw = ax / P.W;
  c.j = P.jc * rw * rw;
  const float so = ax < P.wo ? 1.0f - sq(ax / P.wo) : 0.0f;
  const float su = so > 0 ? std::pow(so, P.pu) : 0.0f, sl = so > 0 ? std::pow(so, P.pl) : 0.0f;
  c.ui = c.j - P.hu * su;
  c.li = c.j + P.hl * sl;
  if (c.li < c.ui) c.li = c.ui;
  const float pw = rw < 1.0f ? 1.0f - rw * rw : 0.0f;
  const float prof_u = pw > 0 ? std::pow(pw, 0.8f) : 0.0f;
  c.prof_l = pw > 0 ? std::pow(pw, 0.7f) : 0.0f;
  // Cupid's bow: the border peaks at +-bow and dips at the philtrum.
  const float peaks = gauss((ax - S.bow) / (0.7f * S.bow));
  const float dip = 0.14f * P.TU * gauss(x / (0.35f * S.bow));
  // The outer borders follow the opening over a wider, smoother span than
  // the inner edges, so the lips stay round instead of growing thin wings.
  const float wout = P.wo + 0.6f * std::max(0.0f, P.W - P.wo);
  const float sw = ax < wout ? 1.0f - sq(ax / wout) : 0.0f;
  const float sou = sw > 0 ? std::pow(sw, 0.8f) : 0.0f;
  c.uo = c.j - 0.75f * P.hu * sou - P.TU * prof_u * (1.0f + 0.16f * peaks) + dip * prof_u;
  c.lo = c.j + 0.85f * P.hl * sou + P.TL * c.prof_l;
  c.uo = std::min(c.uo, c.ui);
  if (c.lo < c.li) c.lo = c.li;
  return c;
}

// The upper (lower = false) or lower tooth row at column x. Widths are laid
// along a circular arch of radius R and projected frontally, so teeth get
// narrower and darker toward the corners.
ToothCol tooth_at(const Subject& S, const Pose& P, float x, bool lower) {
  ToothCol t;
  const float R = lower ? S.Rl : S.R;
  const float ax = std::fabs(x);
  const int n = lower ? kLowerTeeth : kUpperTeeth;
  const int side = x < 0 ? 0 : 1;
  const Tooth* row = lower ? &S.lo[size_t(side * n)] : &S.up[size_t(side * n)];
  float total = (lower ? 0.0f : 0.5f * S.midgap);
  for (int i = 0; i < n; ++i) total += row[i].w;
  const float x_end = R * std::sin(std::min(total / R, 1.45f));
  t.end = x_end - ax;
  if (ax >= x_end) return t;
  const float s = R * std::asin(std::min(1.0f, ax / R)) - (lower ? 0.0f : 0.5f * S.midgap);
  float s0 = 0;
  int i = 0;
  if (s < 0) {  // inside the diastema: no tooth, gum above
    t.on = true;
    t.db = s;  // negative: outside every tooth
    i = 0;
  } else {
    while (i < n - 1 && s >= s0 + row[i].w) s0 += row[i].w, ++i;
    t.on = true;
  }
  const Tooth& T = row[i];
  const float off = lower ? 0.0f : 0.5f * S.midgap;
  const float xb0 = R * std::sin(std::min((s0 + off) / R, 1.5f));
  const float xb1 = R * std::sin(std::min((s0 + off + T.w) / R, 1.5f));
  t.i = i;
  t.tl = clamp01((ax - xb0) / std::max(0.5f, xb1 - xb0));
  if (s >= 0) t.db = std::min(ax - xb0, xb1 - ax);
  const float depth = 1.0f - std::cos(std::min((s0 + off + 0.5f * T.w) / R, 1.5f));
  const float shade = T.shade * (1.0f - 0.75f * depth);
  C3 warm = mixc(C3{1, 1, 1}, C3{1.0f, 0.97f, 0.88f}, T.warm);
  t.base = S.teeth * warm * shade;

  const float smile = (lower ? 0.0012f : 0.0016f) * x * x;
  const float a = std::fabs(2.0f * t.tl - 1.0f);  // 0 mid-tooth, 1 at its sides
  float cusp = 0, rr = 1.5f;
  if (!lower) {
    if (i == 0) rr = 1.8f;
    else if (i == 1) rr = 2.6f;
    else if (i == 2) cusp = 2.2f * std::pow(a, 1.2f);
    else cusp = 1.4f * std::pow(a, 1.5f);
  } else {
    rr = 1.2f;
    if (i == 2) cusp = 1.6f * std::pow(a, 1.2f);
    else if (i >= 3) cusp = 1.2f * std::pow(a, 1.5f);
  }
  const float dd = t.db - 0.5f * S.gap;
  const float round = dd < rr ? rr - std::sqrt(std::max(0.0f, rr * rr - sq(rr - std::max(0.0f, dd)))) : 0.0f;
  const float tilt = T.tilt * (t.tl - 0.5f) * (xb1 - xb0);
  const float pap = 3.2f * (1.0f - std::sin(std::numbers::pi_v<float> * t.tl));
  if (!lower) {
    const float base = P.yU + smile - T.lift;
    t.edge = base - cusp - round + tilt;
    t.margin = base - T.h + pap;
  } else {
    const float base = P.yL + smile + T.lift;
    t.edge = base + cusp + round + tilt;
    t.margin = base + T.h - 0.8f * pap;
  }
  return t;
}

Col make_col(const Subject& S, const Pose& P, float x) {
  Col c;
  c.x = x;
  const Curves m = lip_curves(S, P, x), a = lip_curves(S, P, x - 0.5f), b = lip_curves(S, P, x + 0.5f);
  c.j = m.j;
  c.ui = m.ui;
  c.li = m.li;
  c.uo = m.uo;
  c.lo = m.lo;
  c.mid = 0.5f * (m.ui + m.li);
  c.prof_l = m.prof_l;
  c.kui = slope_k(b.ui - a.ui);
  c.kli = slope_k(b.li - a.li);
  c.kuo = slope_k(b.uo - a.uo);
  c.klo = slope_k(b.lo - a.lo);
  c.lip = std::fabs(x) < P.W + 1.0f;
  c.open = m.li - m.ui > 0.02f;
  c.closed = 1.0f - clamp01((m.li - m.ui) / 1.5f);
  c.buccal = 1.0f - 0.7f * smooth(0.4f, 1.05f, std::fabs(x) / std::max(4.0f, P.wo));
  c.sk = 1.0f - 0.22f * sq(x / 120.0f);
  c.nose = gauss(x / 45.0f);
  c.chin = gauss(x / 40.0f);
  c.peri = gauss(x / (P.W + 18.0f));
  c.ridge = 0.05f * (gauss((std::fabs(x) - 0.55f * S.bow) / 2.6f) - 0.9f * gauss(x / 3.2f));
  c.sqrt_prof_l = std::sqrt(m.prof_l);
  c.hl_u = gauss(x / (0.45f * P.W));
  c.hl_l = gauss(x / (0.5f * P.W));
  c.spec_x = gauss(x / (0.28f * P.W));
  c.rx = std::fabs(x) / P.W;
  if (c.open || P.tuck) {
    c.up = tooth_at(S, P, x, false);
    const ToothCol ua = tooth_at(S, P, x - 0.5f, false), ub = tooth_at(S, P, x + 0.5f, false);
    if (ua.on && ub.on && ua.i == ub.i) c.up.kedge = slope_k(std::clamp(ub.edge - ua.edge, -3.0f, 3.0f));
    c.lo_t = tooth_at(S, P, x, true);
    const ToothCol la = tooth_at(S, P, x - 0.5f, true), lb = tooth_at(S, P, x + 0.5f, true);
    if (la.on && lb.on && la.i == lb.i) c.lo_t.kedge = slope_k(std::clamp(lb.edge - la.edge, -3.0f, 3.0f));
    if (P.tongue != Tongue::kNone) {
      auto top = [&](float xx) { return P.t_top + P.t_curv * xx * xx; };
      c.t_top = top(x);
      c.kt = slope_k(top(x + 0.5f) - top(x - 0.5f));
    }
  }
  return c;
}

// ---------------------------------------------------------------- shading

C3 skin_color(const Subject& S, const Pose& P, const Col& c, const Row& r, const Tex& T) {
  const float x = c.x, y = r.y;
  const float n2 = T.n2.at(x, y);
  float f = 1.0f + 0.08f * (T.n1.at(x, y) - 0.5f) + 0.05f * (n2 - 0.5f) + 0.05f * (T.n3.at(x, y) - 0.5f);
  f *= 1.0f - 0.045f * smooth(0.62f, 0.9f, T.n4.at(x, y));  // pores
  // Soft light from above and in front on a rounded face: the cheeks turn
  // away at the sides, the nose shades the top middle, the chin bulges.
  f *= (c.sk + r.top) * (1.0f - r.nose * c.nose) * (1.0f + 0.05f * r.chin * c.chin);
  if (y < c.uo + 1.0f && c.lip) {
    const float d = c.uo - y;
    // Philtrum: two ridges and the groove between them, above the bow.
    if (c.ridge != 0.0f) f *= 1.0f + c.ridge * fall(std::max(0.0f, d) / 28.0f);
    // The pale "white roll" just above the vermilion border.
    if (d < 6.0f) f *= 1.0f + 0.06f * gauss((d - 1.4f) / 1.3f);
  }
  if (y > c.lo - 1.0f && c.prof_l > 0) {
    const float d = std::max(0.0f, y - c.lo);
    // The lower lip's shadow, then the crease above the chin.
    f *= 1.0f - (0.26f * fall(d / 4.5f) + 0.08f * gauss((d - 14.0f) / 7.0f)) * c.sqrt_prof_l;
  }
  // Commissures: a small shadowed dimple at each corner, and the cheek fold
  // curving down from it.
  const float ex = std::fabs(x) - P.W;
  f *= 1.0f - 0.26f * fall((sq(ex + 1.0f) + sq(y - P.jc)) / 45.0f);
  if (r.fold > 0.0f) f *= 1.0f - 0.035f * gauss((ex - 14.0f - r.fold_x) / 6.0f) * r.fold;
  C3 col = S.skin * f;
  // Around the mouth the skin is a little redder.
  const float peri = c.peri * r.peri;
  col.r *= 1.0f + 0.035f * (n2 - 0.5f) + 0.02f * peri;
  col.b *= 1.0f - 0.03f * peri;
  return col;
}

C3 lip_color(const Subject& S, const Pose& P, const Col& c, float y, bool upper, const Tex& T) {
  const float x = c.x;
  const float crease = T.crease.at(x, y);
  const float fine = T.fine.at(x, y);
  const float rx = c.rx;
  float f;
  float spec = 0;
  if (upper) {
    const float v = clamp01((y - c.uo) / std::max(1.0f, c.ui - c.uo));
    f = 0.92f - 0.22f * v * v + 0.10f * gauss((v - 0.3f) / 0.22f) * c.hl_u;
    if (c.open) f *= 1.0f - 0.28f * fall(std::max(0.0f, c.ui - y) / 1.3f) * (1.0f - c.closed);
  } else {
    const float v = clamp01((y - c.li) / std::max(1.0f, c.lo - c.li));
    f = 1.0f - 0.30f * v * v + 0.12f * gauss((v - 0.35f) / 0.25f) * c.hl_l;
    if (c.open) f *= 1.0f - 0.25f * fall(std::max(0.0f, y - c.li) / 1.3f) * (1.0f - c.closed);
    // /f v/: the lip is rolled in under the teeth, its wet inner side up.
    if (P.tuck) f *= 1.0f - 0.25f * P.open * (1.0f - smooth(0.0f, 0.4f, v)) * (1.0f - rx);
    // The wet glint of the lower lip, broken up by its creases.
    if (c.spec_x > 0.0f) spec = 46.0f * gauss((v - 0.32f) / 0.10f) * c.spec_x * (0.3f + 1.1f * crease);
  }
  f *= (0.93f + 0.10f * crease) * (0.97f + 0.05f * fine);
  f *= 1.0f - 0.38f * rx * rx * rx * rx;
  // Where the lips touch, a dark line between them.
  if (c.closed > 0.0f) f *= 1.0f - 0.55f * gauss((y - c.mid) / 1.1f) * c.closed * (1.0f - 0.6f * rx * rx);
  C3 col = S.lip * f;
  return col + C3{spec, spec * 0.92f, spec * 0.9f};
}

C3 tongue_color(const Subject& S, const Pose& P, const Col& c, float x, float y, const Tex& T) {
  const float d = y - c.t_top;
  const float lat = clamp01(std::fabs(x) / std::max(4.0f, 0.85f * P.wo));
  float b = P.t_bright;
  C3 base = S.tongue;
  float spec = 0;
  switch (P.tongue) {
    case Tongue::kDorsum:
      b *= (1.0f - P.t_recede * (1.0f - smooth(0.0f, 9.0f, d))) * (1.0f - 0.4f * lat * lat);
      b *= 1.0f - 0.2f * gauss(x / 1.7f) * smooth(0.0f, 6.0f, d);  // median groove
      spec = 16.0f * P.t_bright * gauss((d - 5.0f) / 3.0f) * gauss(x / 10.0f);
      break;
    case Tongue::kTip:
      b *= (0.75f + 0.25f * smooth(0.0f, 10.0f, d)) * (1.0f - 0.35f * lat * lat);
      spec = 12.0f * gauss((d - 6.0f) / 3.5f) * gauss(x / 6.0f);
      break;
    case Tongue::kUnder: {
      // The underside: bluer, with the two deep lingual veins and the
      // frenulum down the middle.
      base = base * C3{0.86f, 0.72f, 0.98f};
      b *= (0.8f + 0.2f * smooth(0.0f, 8.0f, d)) * (1.0f - 0.35f * lat * lat);
      const float vein = gauss((std::fabs(x) - 5.5f) / 1.3f) * smooth(2.0f, 8.0f, d);
      base = mixc(base, C3{96, 58, 104}, 0.5f * vein);
      b *= 1.0f - 0.18f * gauss(x / 1.0f) * smooth(6.0f, 14.0f, d);
      break;
    }
    case Tongue::kForward:
      b *= (1.05f - 0.25f * smooth(0.0f, 12.0f, d)) * (1.0f - 0.3f * lat * lat);
      spec = 34.0f * gauss((d - 3.0f) / 2.2f) * gauss(x / 8.0f);
      break;
    case Tongue::kNone:
      break;
  }
  const float pap = T.papillae.at(x, y);
  b *= 0.92f + 0.16f * pap;
  return base * b + C3{spec, spec * 0.9f, spec * 0.9f};
}

// Neighbouring teeth touch: where they meet there is a thin shadowed line,
// not a hole (the cavity shows only in the embrasures at the rounded corners).
float interproximal(const Subject& S, const ToothCol& t) {
  return 1.0f - S.gap_dark * (1.0f - smooth(0.0f, S.gap + 0.9f, t.db));
}

C3 upper_tooth_color(const ToothCol& t, const Subject& S, float x, float y, const Tex& T) {
  const float v = clamp01((y - t.margin) / std::max(1.0f, t.edge - t.margin));
  C3 col = t.base * (0.86f + 0.14f * std::sqrt(std::sin(std::numbers::pi_v<float> * t.tl))) * interproximal(S, t);
  col = col * mixc(C3{0.93f, 0.86f, 0.74f}, C3{1, 1, 1}, smooth(0.0f, 0.4f, v));  // cervical third
  if (t.i <= 1) {
    // Incisal translucency and the soft highlight of a convex incisor.
    col = mixc(col, col * C3{0.78f, 0.82f, 0.90f}, 0.5f * fall(std::max(0.0f, t.edge - y) / 1.6f));
    const float h = 30.0f * gauss((t.tl - 0.36f) / 0.13f) * gauss((v - 0.45f) / 0.28f);
    col = col + C3{h, h, h};
  }
  return col * (0.975f + 0.05f * T.enamel.at(x, y));
}

C3 gum_color(const Subject& S, const ToothCol& t, float y, bool lower) {
  const float d = lower ? y - t.margin : t.margin - y;  // px away from the teeth
  float f = (1.0f - 0.3f * smooth(0.0f, 9.0f, d)) * (1.0f - 0.75f * (1.0f - t.base.g / std::max(1.0f, S.teeth.g)));
  f *= 1.0f - 0.25f * fall(std::max(0.0f, d) / 0.8f);  // the crevice at the margin
  return S.gum * f;
}

// Everything seen through the opening at (x, y), back to front.
C3 inner_color(const Subject& S, const Pose& P, const Col& c, float x, float y, const Tex& T) {
  const float cn = T.cavity.at(x, y);
  // Darkest in the middle and at the back, the cheek walls a little lit.
  const float lat = clamp01(std::fabs(x) / std::max(4.0f, P.wo));
  C3 col = S.cavity * ((0.55f + 0.5f * cn) * (0.75f + 0.6f * lat * lat));
  // Wet mucosa on the inside of the lips.
  const float dl = std::min(y - c.ui, c.li - y);
  col = mixc(col, S.lip * 0.6f, 0.7f * fall(std::max(0.0f, dl) / 2.2f));

  auto tongue = [&]() {
    if (P.tongue == Tongue::kNone) return;
    const float a = cov((y - c.t_top) * c.kt * 1.2f);
    if (a <= 0) return;
    C3 t = tongue_color(S, P, c, x, y, T);
    // The upper teeth shade the tongue just below their edge.
    t = t * (1.0f - 0.25f * fall(std::max(0.0f, y - P.yU) / 3.5f));
    col = mixc(col, t, a);
  };
  if (P.tongue != Tongue::kForward) tongue();

  const ToothCol& L = c.lo_t;
  if (L.on) {
    const float a = (L.db < 0 ? 0.0f : 1.0f) * cov((y - L.edge) * L.kedge) * cov(L.margin - y);
    const float g = cov(y - L.margin) * cov(L.end);
    if (a > 0 || g > 0) {
      const float v = clamp01((y - L.edge) / 8.0f);
      C3 t = L.base * (0.80f + 0.20f * std::sqrt(std::sin(std::numbers::pi_v<float> * L.tl))) * (0.9f - 0.1f * v) *
             interproximal(S, L);
      t = t * (0.975f + 0.05f * T.enamel.at(x, y));
      // In the shadow of the upper teeth.
      t = t * (0.93f * (1.0f - 0.4f * fall(std::max(0.0f, y - P.yU) / 2.5f)));
      col = mixc(col, t, a);
      col = mixc(col, gum_color(S, L, y, true) * 0.85f, g);
    }
  }
  if (P.tongue == Tongue::kForward) tongue();

  const ToothCol& U = c.up;
  if (U.on) {
    const float a = (U.db < 0 ? 0.0f : 1.0f) * cov((U.edge - y) * U.kedge) * cov(y - U.margin);
    const float g = cov(U.margin - y) * cov(U.end);
    if (a > 0) col = mixc(col, upper_tooth_color(U, S, x, y, T), a);
    if (g > 0) col = mixc(col, gum_color(S, U, y, false), g);
  }
  // The upper lip shades what is just under it; the corners of the opening
  // (the buccal corridors) are dark.
  return col * (c.buccal * (1.0f - 0.45f * fall(std::max(0.0f, y - c.ui) / 4.0f)));
}

inline uint8_t to8(float v) {
  v = v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v);
  return uint8_t(int(v + 0.5f));
}

void render(const Subject& S, const Pose& P, float ox, float oy, float sc, float exposure, uint64_t grain,
            uint8_t* out) {
  std::array<Col, kW> cols;
  for (int px = 0; px < kW; ++px) cols[size_t(px)] = make_col(S, P, (float(px) + 0.5f - ox) / sc);
  std::array<Row, kH> rows;
  for (int py = 0; py < kH; ++py) {
    Row& r = rows[size_t(py)];
    r.y = (float(py) + 0.5f - oy) / sc;
    r.top = -0.03f * (r.y / 100.0f);
    r.nose = 0.12f * smooth(-62.0f, -96.0f, r.y);
    r.chin = gauss((r.y - 78.0f) / 22.0f);
    r.peri = gauss(r.y / 50.0f);
    r.fold = smooth(-50.0f, 0.0f, r.y) * smooth(70.0f, 30.0f, r.y);
    r.fold_x = 0.004f * sq(r.y + 40.0f);
  }

  // Noise boxes: the whole frame for the skin, the lips' box for the rest.
  const float x0 = cols.front().x - 1.0f, x1 = cols.back().x + 1.0f;
  const float y0 = rows.front().y - 1.0f, y1 = rows.back().y + 1.0f;
  float my0 = 1e9f, my1 = -1e9f;
  bool inside = false;
  for (const Col& c : cols)
    if (c.lip) {
      my0 = std::min(my0, c.uo);
      my1 = std::max(my1, c.lo);
      inside = inside || c.open;
    }
  my0 = std::max(y0, my0 - 3.0f);
  my1 = std::min(y1, my1 + 3.0f);
  const float mx0 = std::max(x0, -P.W - 3.0f), mx1 = std::min(x1, P.W + 3.0f);
  Tex T;
  T.n1 = NoiseGrid(0.04f, 0.04f, 17.0f, 5.0f, S.tex, x0, x1, y0, y1);
  T.n2 = NoiseGrid(0.17f, 0.17f, 0.0f, 0.0f, S.tex + 1, x0, x1, y0, y1);
  T.n3 = NoiseGrid(0.62f, 0.62f, 0.0f, 0.0f, S.tex + 2, x0, x1, y0, y1);
  T.n4 = NoiseGrid(1.15f, 1.15f, 3.0f, 0.0f, S.tex + 3, x0, x1, y0, y1);
  if (my0 < my1) {
    T.crease = NoiseGrid(0.55f, 0.06f, 0.0f, 0.0f, S.tex + 10, mx0, mx1, my0, my1);
    T.fine = NoiseGrid(0.9f, 0.9f, 0.0f, 0.0f, S.tex + 11, mx0, mx1, my0, my1);
    if (inside || P.tuck) {
      T.cavity = NoiseGrid(0.09f, 0.09f, 0.0f, 0.0f, S.tex + 40, mx0, mx1, my0, my1);
      T.enamel = NoiseGrid(0.8f, 0.8f, 0.0f, 0.0f, S.tex + 30, mx0, mx1, my0, my1);
      if (P.tongue != Tongue::kNone)
        T.papillae = NoiseGrid(0.75f, 0.75f, 0.0f, 0.0f, S.tex + 20, mx0, mx1, my0, my1);
    }
  }

  for (int py = 0; py < kH; ++py) {
    const Row& r = rows[size_t(py)];
    const float y = r.y;
    for (int px = 0; px < kW; ++px) {
      const Col& c = cols[size_t(px)];
      const float x = c.x;
      float au = 0, al = 0, ao = 0;
      if (c.lip && y > c.uo - 2.0f && y < c.lo + 2.0f) {
        const float km = 1.0f / 0.8f;
        au = cov((y - c.uo) * c.kuo / 1.7f) * cov((c.mid - y) * km);
        al = cov((c.lo - y) * c.klo / 1.9f) * cov((y - c.mid) * km);
      }
      if (c.open && y > c.ui - 1.5f && y < c.li + 1.5f)
        ao = cov((y - c.ui) * c.kui / 0.8f) * cov((c.li - y) * c.kli / 0.8f);
      C3 col{0, 0, 0};
      const float sw = 1.0f - au - al;
      if (sw > 0.0f) col = skin_color(S, P, c, r, T) * sw;
      if (au > 0.0f) col = col + lip_color(S, P, c, y, true, T) * au;
      if (al > 0.0f) {
        C3 lc = lip_color(S, P, c, y, false, T);
        if (P.tuck && c.up.on && y < c.up.edge + 6.0f) {
          // /f v/: the upper incisors rest on the lower lip, in front of it,
          // and shade it just below their edges.
          const ToothCol& U = c.up;
          lc = lc * (1.0f - 0.4f * fall(std::max(0.0f, y - U.edge) / 2.0f) * (U.db < 0 ? 0.0f : 1.0f));
          const float a = (U.db < 0 ? 0.0f : 1.0f) * cov((U.edge - y) * U.kedge) * cov(y - c.li + 0.5f);
          if (a > 0) lc = mixc(lc, upper_tooth_color(U, S, x, y, T) * c.buccal, a);
        }
        col = col + lc * al;
      }
      if (ao > 0.0f) col = mixc(col, inner_color(S, P, c, x, y, T), ao);
      // Camera grain, different in every frame.
      const float gr = 3.0f * (hash01(px, py, grain) - 0.5f);
      uint8_t* o = out + (size_t(py) * kW + size_t(px)) * 4;
      o[0] = to8(col.r * exposure + gr);
      o[1] = to8(col.g * exposure + gr);
      o[2] = to8(col.b * exposure + gr);
      o[3] = 255;
    }
  }
}

}  // namespace

std::vector<std::string> mouth_labels() { return {"a", "i", "u", "e", "o", "te", "re", "je", "\u03b8e", "fa", "va"}; }

std::vector<MouthImageInfo> plan_mouth_db(uint64_t /*seed*/, int n, int subjects) {
  check_args(n, subjects);
  const std::vector<std::string> labels = mouth_labels();
  const std::vector<int> count = frame_counts(n, subjects);
  std::vector<MouthImageInfo> plan;
  plan.reserve(size_t(n));
  for (int c = 0; c < subjects * kLabels; ++c) {
    std::string subject = std::to_string(c / kLabels + 1);
    subject.insert(subject.begin(), 's');
    for (int f = 0; f < count[size_t(c)]; ++f) plan.push_back({subject, labels[size_t(c % kLabels)], f});
  }
  return plan;
}

void render_mouth_image(uint64_t seed, int n, int subjects, int index, uint8_t* rgba) {
  check_args(n, subjects);
  if (index < 0 || index >= n)
    throw UsageError("mouth database: image index " + std::to_string(index) + " is outside 0.." +
                     std::to_string(n - 1));
  const Slot slot = locate(n, subjects, index);
  const Subject S = make_subject(seed, slot.subject, subjects);
  // Openness over the utterance: nearly closed, up to the peak, back down.
  const float t = (float(slot.frame) + 0.5f) / float(slot.frames);
  const float o = 0.06f + 0.94f * std::pow(std::sin(std::numbers::pi_v<float> * t), 1.4f);
  Rng r(seed_for(seed, 0xf4a3e, uint64_t(index)));
  const Pose P = make_pose(S, slot.label, o, r);
  const float dx = float(r.uniform(-1.5, 1.5)), dy = float(r.uniform(-1.5, 1.5));
  const float sc = float(r.uniform(0.975, 1.025));
  const float exposure = float(r.uniform(0.97, 1.03));
  render(S, P, 120.5f + S.cx + dx, S.cy + dy, sc, exposure, r.next(), rgba);
}

MouthDb make_mouth_db(uint64_t seed, int n, int subjects, int threads,
                      const std::function<void(int done, int total)>& progress) {
  const std::vector<MouthImageInfo> plan = plan_mouth_db(seed, n, subjects);
  MouthDb db;
  db.width = kW;
  db.height = kH;
  // The frame by construction (make_subject, render): each subject's rest
  // mouth is drawn centred at (120.5 + cx, 93 + cy), cx and cy uniform in
  // [-4, 4] px, with a rest half width W0 uniform in [58, 66] px.
  db.frame = {120.5f, 93.0f, 62.0f,
              "by construction: the synthetic generator draws each subject's rest mouth centred at (120.5 + cx, 93 + "
              "cy), cx and cy uniform in [-4, 4] px, rest half width uniform in [58, 66] px; these are the middles"};
  db.entries.reserve(size_t(n));
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    db.entries.push_back({name, plan[size_t(i)].subject, plan[size_t(i)].label});
  }
  db.rgba.resize(size_t(n) * db.image_bytes());

  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, n);
  std::atomic<int> next{0}, done{0};
  auto work = [&]() {
    for (int i; (i = next.fetch_add(1)) < n;) {
      render_mouth_image(seed, n, subjects, i, db.rgba.data() + size_t(i) * db.image_bytes());
      done.fetch_add(1);
    }
  };
  if (!progress) {
    run_threads(threads, [&](int) { work(); });
  } else if (threads == 1) {
    for (int i; (i = next.fetch_add(1)) < n;) {
      render_mouth_image(seed, n, subjects, i, db.rgba.data() + size_t(i) * db.image_bytes());
      progress(i + 1, n);
    }
  } else {
    // All workers render; the caller's thread (0) only reports, so progress
    // callbacks never run on a worker. A worker that fails stops the report.
    std::atomic<bool> failed{false};
    run_threads(threads + 1, [&](int t) {
      if (t > 0) {
        try {
          work();
        } catch (...) {
          failed = true;
          throw;
        }
        return;
      }
      for (int last = -1, d; (d = done.load()) < n && !failed; std::this_thread::sleep_for(std::chrono::milliseconds(20)))
        if (d != last) progress(d, n), last = d;
      if (!failed) progress(n, n);
    });
  }
  return db;
}

}  // namespace im::synth
