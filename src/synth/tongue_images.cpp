// Synthetic frontal tongue images (see tongue_images.h).
//
// Image model, in pixels of the 128 x 96 frame (x right, y down):
//  - outline: an ellipse (centre cx, cy; radii rx, ry_top above the centre,
//    ry_bot below), cut at the bottom by the lower-teeth line
//    y = 89 - 6 ((x - 64) / 64)^2; soft edge (alpha ramps over ~1.6 px);
//  - tip (tx, ty): the front-most point; the lighting falls off with the
//    distance from it (gaussian, radius `fall`), a wet highlight sits on it,
//    and it is tinted lighter the more forward the tongue is (`depth`);
//  - surface: median groove through the tip line, fine grain, fungiform
//    papillae (sparse red dots), low-frequency mottling, darker sides and
//    rim; for a curled tongue (`curl`) the smoother, purplish underside
//    with two veins and the frenulum shows below the tip;
//  - gain: the diffuse colour is scaled so that the mean luma of the
//    tongue pixels equals the pose's `luma` (the pose rule reads depth from
//    it); a few fixed-point steps account for clipping.
#include "core/parallel.h"
#include "synth/tongue_images.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "phonetics/combinations.h"
#include "synth/rng.h"

namespace im::synth {

namespace {

using phon::Pattern;
constexpr int W = kTongueWidth, H = kTongueHeight;

struct Pose {
  float cx, cy, rx, ry_top, ry_bot;  // outline
  float tx, ty;                      // tip
  float fall;                        // lighting falloff radius around the tip (px)
  float depth;                       // 0 at the back .. 1 between the teeth
  float curl;                        // 0 .. 1: underside visible
  float luma;                        // target mean luma of the tongue pixels
};

Pose lerp(const Pose& a, const Pose& b, float t) {
  auto l = [t](float x, float y) { return x + (y - x) * t; };
  return {l(a.cx, b.cx),   l(a.cy, b.cy),     l(a.rx, b.rx),       l(a.ry_top, b.ry_top), l(a.ry_bot, b.ry_bot),
          l(a.tx, b.tx),   l(a.ty, b.ty),     l(a.fall, b.fall),   l(a.depth, b.depth),   l(a.curl, b.curl),
          l(a.luma, b.luma)};
}
float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

// The outline's ellipse reaches below the lower-teeth line, so the tongue
// is cut there like a tongue seen through the open mouth.
//                        cx    cy    rx    ry_top ry_bot tx    ty    fall  depth  curl   luma
constexpr Pose kRest   = {64.f, 80.f, 40.f, 22.f, 40.f, 64.f, 80.f, 30.f, 0.00f, 0.00f, 58.f};
constexpr Pose kE      = {64.f, 66.f, 50.f, 28.f, 50.f, 64.f, 74.f, 36.f, 0.65f, 0.00f, 110.f};
constexpr Pose kTheta  = {64.f, 58.f, 42.f, 28.f, 50.f, 64.f, 50.f, 30.f, 1.00f, 0.00f, 134.f};
constexpr Pose kT      = {64.f, 56.f, 38.f, 42.f, 50.f, 64.f, 19.f, 38.f, 0.75f, 0.35f, 118.f};
constexpr Pose kR      = {64.f, 54.f, 35.f, 44.f, 50.f, 64.f, 15.f, 36.f, 0.50f, 1.00f, 96.f};
constexpr Pose kJ      = {64.f, 58.f, 54.f, 34.f, 50.f, 64.f, 70.f, 52.f, 0.55f, 0.00f, 102.f};

Pose with_luma(Pose p, float luma) {
  p.luma = luma;
  return p;
}

// The held pose of a visible pattern at the start of its peak frames.
Pose peak_pose(Pattern p) {
  switch (p) {
    case Pattern::kAe: return kE;
    case Pattern::kAthe: return kTheta;
    case Pattern::kAte: return kT;
    case Pattern::kAre: return kR;
    case Pattern::kAje: return kJ;
    case Pattern::kBtha: return with_luma(kTheta, 130.f);
    case Pattern::kBta: return with_luma(kT, 114.f);
    case Pattern::kBra: return with_luma(kR, 94.f);
    case Pattern::kBja: return with_luma(kJ, 98.f);
    case Pattern::kCpe: return with_luma(kE, 108.f);
    case Pattern::kCfe: {
      Pose q = with_luma(kE, 106.f);
      q.ty += 2.f;
      return q;
    }
    case Pattern::kCke: {
      Pose q = with_luma(kE, 100.f);  // the body still high from /k/
      q.cy -= 2.f;
      q.ry_top += 4.f;
      return q;
    }
    case Pattern::kChe: return with_luma(kE, 104.f);
    case Pattern::kD: break;
  }
  return kRest;
}

// Where a visible pattern's peak frames end: A relaxes a little toward /e/,
// B fades toward the rest pose (the back vowel), C drifts slightly.
Pose peak_end_pose(Pattern p, const Pose& s, const Pose& rest) {
  switch (phon::pattern_class(p)) {
    case phon::TongueClass::A: {
      if (p == Pattern::kAe) {
        Pose q = s;
        q.ty += 2.f;
        q.luma -= 3.f;
        return q;
      }
      return lerp(s, with_luma(kE, s.luma * kE.luma / peak_pose(p).luma), 0.2f);
    }
    case phon::TongueClass::B: return lerp(s, rest, 0.45f);
    case phon::TongueClass::C: {
      Pose q = s;
      q.cy -= 1.f;
      q.luma += 2.f;
      return q;
    }
    case phon::TongueClass::D: break;
  }
  return s;
}

// Rest pose before / after the visible part: after /k/ the body is a bit
// higher; after a back vowel (B) the tongue lies a bit lower.
Pose rest_pose(Pattern p) {
  Pose r = kRest;
  if (p == Pattern::kCke) {
    r.cy -= 2.f;
    r.ry_top += 3.f;
  }
  if (phon::pattern_class(p) == phon::TongueClass::B) r.cy += 1.f;
  return r;
}

// Surface texture in tongue-local coordinates (1 unit = 1 px at rx = 40),
// precomputed once per database on a kTex x kTex grid centred on 0.
constexpr int kTex = 256;
struct Texture {
  std::vector<float> lum;  // multiplicative, about 1 +- 0.1
  std::vector<float> dot;  // papillae, 0 .. 1

  explicit Texture(uint64_t seed) : lum(size_t(kTex) * kTex), dot(size_t(kTex) * kTex) {
    const uint64_t s_low = seed_for(seed, 1), s_grain = seed_for(seed, 2), s_dot = seed_for(seed, 3);
    for (int y = 0; y < kTex; ++y)
      for (int x = 0; x < kTex; ++x) {
        const float fx = float(x), fy = float(y);
        const float low = fbm(fx / 14.f, fy / 14.f, s_low, 3);        // mottling
        const float grain = value_noise(fx / 1.3f, fy / 1.3f, s_grain);  // filiform papillae
        lum[size_t(y) * kTex + x] = 1.0f + 0.12f * (low - 0.5f) + 0.10f * (grain - 0.5f);
        // Fungiform papillae: one candidate per 4x4 cell, a quarter of them shown.
        const int cx = x / 4, cy = y / 4;
        float d = 0.f;
        for (int oy = -1; oy <= 1; ++oy)
          for (int ox = -1; ox <= 1; ++ox) {
            const int gx = cx + ox, gy = cy + oy;
            if (hash01(gx, gy, s_dot) > 0.28f) continue;
            const float px = gx * 4.f + 4.f * hash01(gx, gy, s_dot + 1);
            const float py = gy * 4.f + 4.f * hash01(gx, gy, s_dot + 2);
            const float r2 = (fx - px) * (fx - px) + (fy - py) * (fy - py);
            d = std::max(d, std::exp(-r2 / 0.9f));
          }
        dot[size_t(y) * kTex + x] = d;
      }
  }
  // Bilinear sample at local (u, v); clamps at the border.
  void sample(float u, float v, float& l, float& d) const {
    float x = std::clamp(u + kTex / 2.f, 0.f, kTex - 1.001f), y = std::clamp(v + kTex / 2.f, 0.f, kTex - 1.001f);
    const int ix = int(x), iy = int(y);
    const float fx = x - float(ix), fy = y - float(iy);
    const size_t i = size_t(iy) * kTex + size_t(ix);
    auto bl = [&](const std::vector<float>& t) {
      const float a = t[i] + (t[i + 1] - t[i]) * fx;
      const float b = t[i + kTex] + (t[i + kTex + 1] - t[i + kTex]) * fx;
      return a + (b - a) * fy;
    };
    l = bl(lum);
    d = bl(dot);
  }
};

float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

// Renders one frame into `out` (W * H * 4 bytes). frame_seed drives the
// per-frame sensor noise only.
void render(const Pose& p, const Texture& tex, const Speaker& sp, uint64_t frame_seed, uint8_t* out) {
  const size_t n = size_t(W) * H;
  std::vector<float> dr(n, 0.f), dg(n, 0.f), db(n, 0.f), spec(n, 0.f), alpha(n, 0.f);
  const float scale = p.rx / 40.f;  // texture scale: a nearer tongue looks bigger
  const float spec_amp = 12.f + 42.f * p.depth;
  const Rgb base = sp.tongue;
  const Rgb under{base[0] * 0.92f, base[1] * 0.98f, base[2] * 1.22f};   // purplish ventral surface
  const Rgb tip_tint{std::min(255.f, base[0] * 1.22f), std::min(255.f, base[1] * 1.55f),
                     std::min(255.f, base[2] * 1.45f)};                   // lighter pink tip
  const Rgb coat_c{base[0] * 1.02f, base[1] * 1.45f, base[2] * 1.35f};
  const Rgb vein{base[0] * 0.55f, base[1] * 0.55f, base[2] * 0.95f};
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float px = x + 0.5f, py = y + 0.5f;
      // Outline: distance to the ellipse edge (first order) and to the teeth line.
      const float ry = py < p.cy ? p.ry_top : p.ry_bot;
      const float u = (px - p.cx) / p.rx, v = (py - p.cy) / ry;
      const float g = std::sqrt(u * u + v * v);
      float d_edge;
      if (g < 1e-4f) {
        d_edge = std::min(p.rx, ry);
      } else {
        const float gx = u / (p.rx * g), gy = v / (ry * g);
        d_edge = (1.f - g) / std::max(1e-4f, std::sqrt(gx * gx + gy * gy));
      }
      const float xn = (px - 64.f) / 64.f;
      const float d_cut = (89.f - 6.f * xn * xn) - py;
      const float dist = std::min(d_edge, d_cut);
      const float a = std::clamp(dist / 1.6f + 0.5f, 0.f, 1.f);
      if (a <= 0.f) continue;
      const size_t i = size_t(y) * W + size_t(x);
      alpha[i] = a;

      const float rx_t = px - p.tx, ry_t = py - p.ty;
      const float r = std::sqrt(rx_t * rx_t + ry_t * ry_t);
      const float near_tip = smoothstep(2.f, 7.f, r);  // 0 at the tip, 1 away from it
      // Lighting: falls off away from the tip, darker sides and rim.
      const float light = 0.55f + 0.45f * std::exp(-(r * r) / (p.fall * p.fall));
      const float side = 0.80f + 0.20f * std::sqrt(std::max(0.f, 1.f - u * u));
      const float rim = 0.72f + 0.28f * smoothstep(0.f, 5.f, d_edge);
      // Median groove: from the tip back along the dorsum, which recedes
      // upward in the frame (a raised tip shows its underside below it).
      const float gdx = (px - p.tx - 0.6f * std::sin(py * 0.11f)) / 2.8f;
      const float groove_len = smoothstep(4.f, 11.f, p.ty - py) * (1.f - 0.5f * smoothstep(0.f, 40.f, p.ty - py));
      const float groove = 1.f + (1.f - p.curl) * groove_len *
                                     (0.05f * std::exp(-0.25f * (std::fabs(gdx) - 2.f) * (std::fabs(gdx) - 2.f)) -
                                      0.13f * std::exp(-gdx * gdx));  // a dip between two soft shoulders
      // The lower teeth shade the tongue just above their line.
      const float occl = 0.82f + 0.18f * smoothstep(0.f, 6.f, d_cut);
      float tl, td;
      tex.sample((px - p.cx) / scale, (py - p.cy) / scale, tl, td);
      const float tex_amt = near_tip * (1.f - 0.6f * p.curl);
      const float f = light * side * rim * groove * occl * (1.f + (tl - 1.f) * tex_amt);

      // Colour: body, underside below a curled tip, lighter tip, papillae, veins.
      Rgb c = base;
      const float under_amt = p.curl * smoothstep(p.ty + 1.f, p.ty + 7.f, py);
      for (int k = 0; k < 3; ++k) c[k] += (under[k] - c[k]) * under_amt;
      const float tint = p.depth * 0.45f * std::exp(-(r * r) / 81.f);
      for (int k = 0; k < 3; ++k) c[k] += (tip_tint[k] - c[k]) * tint;
      // A faint whitish coating on the middle of the dorsum, away from the tip.
      const float coat = 0.16f * (1.f - p.curl) * smoothstep(8.f, 30.f, r) *
                         std::exp(-((px - p.tx) * (px - p.tx)) / (2.f * 14.f * 14.f)) * tl;
      for (int k = 0; k < 3; ++k) c[k] += (coat_c[k] - c[k]) * coat;
      // Fungiform papillae: small lighter, redder dots on the dorsum.
      const float dot = td * near_tip * (1.f - p.curl) * 0.9f;
      c[0] *= 1.f + 0.16f * dot;
      c[1] *= 1.f + 0.02f * dot;
      c[2] *= 1.f + 0.04f * dot;
      const float veins = smoothstep(0.4f, 1.f, p.curl) * smoothstep(p.ty + 4.f, p.ty + 12.f, py);
      if (veins > 0.f) {
        // Two wavy veins diverging downward either side of the frenulum.
        const float off = 5.f + 0.14f * (py - p.ty) + 0.8f * std::sin(py * 0.33f);
        const float vx = (std::fabs(px - p.tx) - off) / 1.0f;
        const float fade = 1.f - smoothstep(20.f, 60.f, py - p.ty);
        const float vm = 0.45f * veins * fade * std::exp(-vx * vx);
        for (int k = 0; k < 3; ++k) c[k] += (vein[k] - c[k]) * vm;
        const float fx = (px - p.tx) / 1.4f;
        const float fm = 0.22f * veins * fade * std::exp(-fx * fx);  // frenulum: a lighter fold
        for (int k = 0; k < 3; ++k) c[k] += (std::min(255.f, c[k] * 1.25f) - c[k]) * fm;
      }
      dr[i] = c[0] * f;
      dg[i] = c[1] * f;
      db[i] = c[2] * f;
      // Wet highlight on the tip, weaker glints on the blade either side.
      float s = std::exp(-(r * r) / (2.6f * 2.6f));
      const float gl = std::exp(-(std::pow((std::fabs(px - p.tx) - 11.f) / 2.5f, 2.f) +
                                  std::pow((py - p.ty - (p.ty < p.cy ? 9.f : -9.f)) / 1.6f, 2.f)));
      s += 0.30f * gl * (1.f - p.curl);
      spec[i] = spec_amp * s;
    }

  // Solve the diffuse gain so the tongue pixels' mean luma hits p.luma.
  auto mean_luma = [&](float gain) {
    double sum = 0.0;
    int cnt = 0;
    for (size_t i = 0; i < n; ++i) {
      if (alpha[i] * 255.f + 0.5f < 128.f) continue;
      const float r = std::min(255.f, gain * dr[i] + spec[i]);
      const float g = std::min(255.f, gain * dg[i] + spec[i]);
      const float b = std::min(255.f, gain * db[i] + spec[i]);
      sum += 0.299 * r + 0.587 * g + 0.114 * b;
      ++cnt;
    }
    return cnt ? sum / cnt : 0.0;
  };
  float gain = 1.f;
  {
    const double m0 = mean_luma(0.f), m1 = mean_luma(1.f);
    if (m1 - m0 > 1e-6) gain = float((p.luma - m0) / (m1 - m0));
    for (int it = 0; it < 4; ++it) {
      const double m = mean_luma(gain);
      if (std::fabs(m - p.luma) < 0.02) break;
      const double diffuse = m - m0;
      if (diffuse > 1e-6) gain = float(gain * (p.luma - m0) / diffuse);
    }
    gain = std::max(gain, 0.f);
  }
  for (size_t i = 0; i < n; ++i) {
    uint8_t* o = out + i * 4;
    const uint8_t a8 = uint8_t(std::lround(alpha[i] * 255.f));
    if (a8 == 0) {
      o[0] = o[1] = o[2] = o[3] = 0;
      continue;
    }
    const float noise = (hash01(int(i % W), int(i / W), frame_seed) - 0.5f) * 2.4f;
    const float rgb[3] = {gain * dr[i] + spec[i] + noise, gain * dg[i] + spec[i] + noise,
                          gain * db[i] + spec[i] + noise};
    for (int k = 0; k < 3; ++k) o[k] = uint8_t(std::lround(std::clamp(rgb[k], 0.f, 255.f)));
    o[3] = a8;
  }
}

// The frames of one combination: the poses of its in, peak and out parts.
struct SetPlan {
  std::vector<Pose> in, peak, out;
};

SetPlan plan_set(const phon::Combination& c, uint64_t seed) {
  Rng rng(seed_for(seed, 0x544f4e47u /* "TONG" */, uint64_t(c.index)));
  SetPlan plan;
  const int n_in = 3 + rng.below(3);
  std::vector<Pattern> visible;
  for (Pattern p : c.patterns)
    if (phon::pattern_visible(p)) visible.push_back(p);
  std::vector<int> n_peak;
  for (size_t k = 0; k < visible.size(); ++k) n_peak.push_back(2 + rng.below(3));
  const int n_out = 3 + rng.below(3);

  // This recording's small differences: where the tongue sits, how bright.
  const float dx = float(rng.uniform(-2.0, 2.0)), dy = float(rng.uniform(-1.5, 1.5));
  const float lum_k = float(1.0 + rng.uniform(-0.015, 0.015));
  const float rest_luma = float(58.0 + rng.uniform(-2.0, 2.0));
  // Moves a pose to this recording's place, with a little motion from frame
  // to frame; the caller sets the luma.
  auto place = [&](Pose p) {
    p.cx += dx;
    p.tx += dx + float(rng.uniform(-0.4, 0.4));
    p.cy += dy;
    p.ty += dy + float(rng.uniform(-0.4, 0.4));
    return p;
  };
  Pose rin = rest_pose(c.patterns.front()), rout = rest_pose(c.patterns.back());
  rin.luma = rout.luma = rest_luma;
  std::vector<Pose> starts, ends;
  for (Pattern p : visible) {
    Pose s = peak_pose(p);
    s.luma *= lum_k;
    starts.push_back(s);
    ends.push_back(peak_end_pose(p, s, rout));
  }
  // Transit in: from the rest pose (frame 0 is the rest pose itself).
  for (int i = 0; i < n_in; ++i) plan.in.push_back(place(lerp(rin, starts.front(), smooth(float(i) / float(n_in)))));
  for (size_t k = 0; k < visible.size(); ++k)
    for (int i = 0; i < n_peak[k]; ++i) {
      Pose q = lerp(starts[k], ends[k], smooth(float(i) / float(n_peak[k] - 1)));
      if (k > 0 && i == 0) q = lerp(ends[k - 1], starts[k], 0.65f);  // the move between two patterns
      plan.peak.push_back(place(q));
    }
  // Transit out: back to the rest pose (the last frame is the rest pose).
  for (int i = 0; i < n_out; ++i)
    plan.out.push_back(place(lerp(ends.back(), rout, smooth(float(i + 1) / float(n_out)))));
  return plan;
}

}  // namespace

TongueDb make_tongue_sets(uint64_t seed, const Speaker& sp, const std::vector<int>& combinations, int threads,
                          const TongueProgress& progress) {
  const auto& all = phon::all_combinations();
  TongueDb db;
  db.width = W;
  db.height = H;
  std::vector<SetPlan> plans;
  plans.reserve(combinations.size());
  for (int ci : combinations) {
    if (ci < 0 || ci >= int(all.size())) throw std::out_of_range("make_tongue_sets: combination index out of range");
    const phon::Combination& c = all[size_t(ci)];
    plans.push_back(plan_set(c, seed));
    TongueDb::Set s;
    s.combination = c.index;
    s.name = c.name;
    const SetPlan& pl = plans.back();
    for (size_t k = 0; k < pl.in.size(); ++k) s.in.push_back(tongue_default_file(c.index, TonguePart::kIn, int(k)));
    for (size_t k = 0; k < pl.peak.size(); ++k)
      s.peak.push_back(tongue_default_file(c.index, TonguePart::kPeak, int(k)));
    for (size_t k = 0; k < pl.out.size(); ++k)
      s.out.push_back(tongue_default_file(c.index, TonguePart::kOut, int(k)));
    db.sets.push_back(std::move(s));
  }
  db.assign_first_images();
  db.rgba.assign(size_t(db.image_count()) * db.image_bytes(), 0);

  const Texture tex(seed_for(seed, 0x54544558u /* "TTEX" */));
  unsigned nt = threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
  nt = std::clamp(nt, 1u, unsigned(std::max<size_t>(1, std::min<size_t>(8, plans.size()))));
  std::atomic<size_t> next{0};
  std::mutex progress_mu;
  int done = 0;
  auto worker = [&] {
    for (;;) {
      const size_t k = next.fetch_add(1);
      if (k >= plans.size()) return;
      const SetPlan& pl = plans[k];
      const uint64_t set_seed = seed_for(seed, 0x4e4f4953u /* "NOIS" */, uint64_t(db.sets[k].combination));
      int img = db.sets[k].first_image, frame = 0;
      for (const auto* part : {&pl.in, &pl.peak, &pl.out})
        for (const Pose& p : *part) render(p, tex, sp, seed_for(set_seed, uint64_t(frame++)), db.image(img++));
      if (progress) {
        std::lock_guard<std::mutex> lk(progress_mu);
        progress(++done, int(plans.size()));
      }
    }
  };
  if (nt == 1) {
    worker();
  } else {
    run_threads(int(nt), [&](int) { worker(); });
  }
  return db;
}

TongueDb make_tongue_db(uint64_t seed, const Speaker& sp, int threads, const TongueProgress& progress) {
  std::vector<int> all(static_cast<size_t>(phon::kCombinationCount));
  for (int i = 0; i < phon::kCombinationCount; ++i) all[size_t(i)] = i;
  return make_tongue_sets(seed, sp, all, threads, progress);
}

}  // namespace im::synth
