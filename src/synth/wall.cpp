// The inner mouth wall texture. All noise is periodic value noise on a lattice
// whose period divides the image, so the texture tiles seamlessly.
#include "synth/wall.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "synth/rng.h"

namespace im::synth {
namespace {

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
float smooth(float e0, float e1, float x) {
  const float t = clampf((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}
Rgb mix(Rgb a, Rgb b, float t) {
  return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}
Rgb mul(Rgb c, float k) { return {c[0] * k, c[1] * k, c[2] * k}; }

int wrap(int i, int p) {
  const int m = i % p;
  return m < 0 ? m + p : m;
}

// Value noise in [0, 1) with period p cells in x and y; (u, v) in [0, 1) of the tile.
float pnoise(float u, float v, int p, uint64_t seed) {
  const float x = u * float(p), y = v * float(p);
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = int(fx), iy = int(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0f - 2.0f * tx);
  ty = ty * ty * (3.0f - 2.0f * ty);
  const int x0 = wrap(ix, p), x1 = wrap(ix + 1, p), y0 = wrap(iy, p), y1 = wrap(iy + 1, p);
  const float a = hash01(x0, y0, seed), b = hash01(x1, y0, seed);
  const float c = hash01(x0, y1, seed), d = hash01(x1, y1, seed);
  const float top = a + (b - a) * tx, bot = c + (d - c) * tx;
  return top + (bot - top) * ty;
}

// Periodic fractal sum: the period doubles with each octave, so it stays periodic.
float pfbm(float u, float v, int p, int octaves, uint64_t seed) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * pnoise(u, v, p, seed + uint64_t(o) * 1013);
    norm += amp;
    p *= 2;
    amp *= 0.5f;
  }
  return sum / norm;
}

// Like pfbm, but every other octave runs on the diagonal lattice (u+v, u-v),
// which is still periodic in the tile and hides the axis-aligned grid.
float pfbm_diag(float u, float v, int p, int octaves, uint64_t seed) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    const float a = (o & 1) ? u + v : u, b = (o & 1) ? u - v : v;
    sum += amp * pnoise(a, b, p, seed + uint64_t(o) * 1013);
    norm += amp;
    p *= 2;
    amp *= 0.5f;
  }
  return sum / norm;
}

// A field sampled at the pixel centres of an n x n tile.
template <class F>
std::vector<float> field(int n, F f) {
  std::vector<float> out(size_t(n) * n);
  const float inv = 1.0f / float(n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) out[size_t(y) * n + x] = f((float(x) + 0.5f) * inv, (float(y) + 0.5f) * inv);
  return out;
}

// Thin lines of about `width` px along the iso-line n = 0.5 of a field
// (distance to the iso-line estimated from the gradient), for vessels.
std::vector<float> iso_lines(const std::vector<float>& f, int n, float width) {
  std::vector<float> out(f.size());
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float gx = 0.5f * (f[size_t(y) * n + size_t(wrap(x + 1, n))] - f[size_t(y) * n + size_t(wrap(x - 1, n))]);
      const float gy = 0.5f * (f[size_t(wrap(y + 1, n)) * n + x] - f[size_t(wrap(y - 1, n)) * n + x]);
      const float g = std::sqrt(gx * gx + gy * gy) + 1e-6f;
      const float d = std::fabs(f[size_t(y) * n + x] - 0.5f) / g;
      out[size_t(y) * n + x] = std::exp(-(d / width) * (d / width));
    }
  return out;
}

}  // namespace

Rgba8Image make_wall(uint64_t seed, const Speaker& sp, int size) {
  if (size < 16 || size > 8192) throw std::invalid_argument("make_wall: size must be in [16, 8192]");
  const int n = size;
  const uint64_t s0 = seed_for(seed, 40);
  Rng rng(seed_for(seed, 41));
  const float inv = 1.0f / float(n);

  // Height field of the mucosa surface (soft folds, fine bumps), in pixels.
  const float px_scale = float(n) / 512.0f;
  const std::vector<float> folds = field(n, [&](float u, float v) { return 30.0f * px_scale * pfbm_diag(u, v, 3, 3, s0 + 10); });
  std::vector<float> hgt = field(n, [&](float u, float v) { return 1.8f * pfbm_diag(u, v, 40, 3, s0 + 11); });
  for (size_t i = 0; i < hgt.size(); ++i) hgt[i] += folds[i];
  // Vessels: iso-lines of warped noise, faded in and out by masks so they
  // start, end and cross like a vessel network; coarse ones and capillaries.
  auto warped = [&](int p, uint64_t sd, float amt) {
    return field(n, [&, p, sd, amt](float u, float v) {
      const float wu = amt * (pfbm(u, v, 4, 2, sd + 1) - 0.5f), wv = amt * (pfbm(u, v, 4, 2, sd + 2) - 0.5f);
      return pfbm_diag(u + wu, v + wv, p, 3, sd);
    });
  };
  const std::vector<float> v1 = iso_lines(warped(3, s0 + 30, 0.12f), n, 1.8f * px_scale);
  const std::vector<float> v2 = iso_lines(warped(4, s0 + 31, 0.10f), n, 1.2f * px_scale);
  const std::vector<float> v3 = iso_lines(warped(9, s0 + 32, 0.08f), n, 0.8f * px_scale);
  const std::vector<float> m1 = field(n, [&](float u, float v) { return smooth(0.40f, 0.62f, pfbm(u, v, 3, 2, s0 + 33)); });
  const std::vector<float> m2 = field(n, [&](float u, float v) { return smooth(0.45f, 0.65f, pfbm(u, v, 4, 2, s0 + 34)); });

  // Small pale spots (Fordyce granules), a few dozen; positions wrap.
  struct Spot { float x, y, r, k; };
  std::vector<Spot> spots;
  const int nspots = 20 + rng.below(20);
  for (int i = 0; i < nspots; ++i)
    spots.push_back({float(rng.uniform(0, n)), float(rng.uniform(0, n)), float(rng.uniform(1.0, 2.6)) * px_scale,
                     float(rng.uniform(0.15, 0.35))});

  const Rgb base = mix(sp.gum, Rgb{214, 138, 140}, 0.35f);
  const Rgb deep = mix(sp.gum, Rgb{150, 48, 66}, 0.6f);
  const Rgb vessel = Rgb{138, 28, 48};
  const float lx = -0.35f, ly = -0.45f, lz = 0.82f;  // light from the upper left, in front
  Rgba8Image img(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = (float(x) + 0.5f) * inv, v = (float(y) + 0.5f) * inv;
      // Colour variation.
      const float l = pfbm(u, v, 4, 4, s0 + 20);
      Rgb c = mix(base, deep, clampf(0.25f + 0.9f * (0.5f - l), 0.0f, 1.0f));
      c = mul(c, 0.86f + 0.28f * l);
      const size_t i = size_t(y) * n + x;
      c = mix(c, vessel, clampf(0.30f * v1[i] * m1[i] + 0.22f * v2[i] * m2[i] + 0.16f * v3[i] * m2[i] * m1[i], 0.0f, 0.5f));
      // Pale spots.
      for (const Spot& sp2 : spots) {
        float dx = std::fabs(float(x) + 0.5f - sp2.x), dy = std::fabs(float(y) + 0.5f - sp2.y);
        dx = std::min(dx, float(n) - dx);
        dy = std::min(dy, float(n) - dy);
        const float d2 = (dx * dx + dy * dy) / (sp2.r * sp2.r);
        if (d2 < 4.0f) c = mix(c, Rgb{230, 196, 170}, sp2.k * std::exp(-d2));
      }
      // Surface lighting from the height field (periodic differences).
      auto normal = [&](const std::vector<float>& h, float& nx, float& ny, float& nz) {
        const float hx = h[size_t(y) * n + size_t(wrap(x + 1, n))] - h[size_t(y) * n + size_t(wrap(x - 1, n))];
        const float hy = h[size_t(wrap(y + 1, n)) * n + x] - h[size_t(wrap(y - 1, n)) * n + x];
        nx = -0.5f * hx; ny = -0.5f * hy; nz = 1.0f;
        const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
        nx /= len; ny /= len; nz /= len;
      };
      float nx, ny, nz, fnx, fny, fnz;
      normal(hgt, nx, ny, nz);
      normal(folds, fnx, fny, fnz);
      const float lam = std::max(0.0f, nx * lx + ny * ly + nz * lz);
      c = mul(c, 0.55f + 0.5f * lam);
      // Wet highlights (Blinn-Phong): broad soft ones on the folds, fine
      // glints on the bumps, both patchy where the surface is wetter.
      const float hxv = lx, hyv = ly, hzv = lz + 1.0f;
      const float hl = std::sqrt(hxv * hxv + hyv * hyv + hzv * hzv);
      const float nh = std::max(0.0f, (nx * hxv + ny * hyv + nz * hzv) / hl);
      const float fnh = std::max(0.0f, (fnx * hxv + fny * hyv + fnz * hzv) / hl);
      const float wet = smooth(0.4f, 0.75f, pfbm(u, v, 5, 3, s0 + 40));
      const float spec = 0.30f * std::pow(fnh, 30.0f) * (0.4f + 0.6f * wet) + 0.45f * std::pow(nh, 80.0f) * wet;
      c = mix(c, Rgb{255, 244, 244}, clampf(spec, 0.0f, 0.8f));
      // Grain.
      const float g = (hash01(x, y, s0 + 50) + hash01(x, y, s0 + 51) - 1.0f) * 3.0f;
      uint8_t* o = img.at(x, y);
      for (int ch = 0; ch < 3; ++ch) o[ch] = uint8_t(clampf(std::round(c[size_t(ch)] + g), 0.0f, 255.0f));
      o[3] = 255;
    }
  return img;
}

}  // namespace im::synth
