// Deterministic random numbers and noise for the synthetic speaker (issue 3).
// Everything generated from a seed must come out byte-identical on every run
// and every machine, so nothing here uses std:: distributions (their output is
// implementation-defined) or the clock: only integer hashing and IEEE float
// arithmetic in a fixed order.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace im::synth {

// SplitMix64 finaliser: a good 64-bit mixing function.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
// Derives an independent seed for a named part: seed_for(seed, 7, i).
inline uint64_t seed_for(uint64_t seed, uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  return mix64(mix64(mix64(seed ^ 0x5bd1e995u) + a) + b * 0x9e3779b97f4a7c15ull + c);
}

// xoshiro256** seeded through SplitMix64.
class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& v : s_) { x += 0x9e3779b97f4a7c15ull; v = mix64(x); }
  }
  uint64_t next() {
    const uint64_t r = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
    s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3];
    s_[2] ^= t; s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Uniform integer in [0, n), n > 0 (tiny modulo bias is irrelevant here).
  int below(int n) { return int(next() % uint64_t(n)); }
  // Standard normal by Box-Muller (deterministic: uses std::log/cos/sqrt,
  // which glibc computes correctly rounded or identically on x86-64).
  double normal() {
    double u1 = uniform(), u2 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Hash of a lattice point to [0, 1).
inline float hash01(int x, int y, uint64_t seed) {
  uint64_t h = mix64(seed ^ (uint64_t(uint32_t(x)) * 0x9e3779b97f4a7c15ull) ^ (uint64_t(uint32_t(y)) << 32));
  return float(h >> 40) * (1.0f / 16777216.0f);
}

// Smooth value noise in [0, 1), one lattice cell per unit.
inline float value_noise(float x, float y, uint64_t seed) {
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = int(fx), iy = int(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0f - 2.0f * tx);
  ty = ty * ty * (3.0f - 2.0f * ty);
  const float a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
  const float c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

// Fractal sum of `octaves` value-noise layers, result in [0, 1).
inline float fbm(float x, float y, uint64_t seed, int octaves = 4) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(x, y, seed + uint64_t(o) * 1013);
    norm += amp;
    x *= 2.03f; y *= 2.03f; amp *= 0.5f;
  }
  return sum / norm;
}

// Deterministic noise bytes (xorshift64*), fast enough for 800 MB: random
// databases and queries for the tests and the benchmarks.
inline std::vector<uint8_t> noise_bytes(size_t bytes, uint64_t seed) {
  std::vector<uint8_t> v(bytes);
  uint64_t s = seed * 0x9E3779B97F4A7C15ull + 1;
  size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    const uint64_t r = s * 2685821657736338717ull;
    std::memcpy(v.data() + i, &r, 8);
  }
  for (; i < bytes; ++i) v[i] = uint8_t(i * 131 + seed);
  return v;
}

}  // namespace im::synth
