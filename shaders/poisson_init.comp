#version 450
// The start of VkPoisson::solve_device (detail/poisson_vk.h): what
// VkPoisson::solve computes on the host from the pixels, computed on the
// device from the frame f* and the guide g in device buffers, bit for bit.
// Specialization constant 0 picks the step (one dispatch each, in order):
//   0: the ring sums: sum over the ring list (fixed box cell q, weight n_q =
//      how many Omega cells q is next to) of n_q (f*_q - g_q) per channel,
//      in integers, into slots[slot + 1 + c] (exact: the host's double sum
//      of the same integers);
//   1: ONE invocation: the boundary mean float(double(sum) / double(ring))
//      per channel, in 32-bit integer arithmetic (no float64 on the device
//      is needed), into slots[slot + 4 + c] (float bits);
//   2: h on the box: (f* - g, 0) at fixed cells, (mean, 1) in Omega, into
//      both level-0 buffers;
//   3: level 1's right side for the first cycle: per level-1 unknown, the
//      level-0 residual r = (h_l + h_r) + (h_u + h_d) - 4 h at the Omega
//      cells next to the ring (r = 0 exactly elsewhere), restricted with
//      weights 1, 1/2, 1/4, summed in the host's order (fine cells row-major);
//   4: the start's max |r| (kCertified) into slots[slot] (float bits).
// Omega on the box: one byte a cell, packed 4 to a uint.
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "poisson_config.h"
layout(local_size_x = 64) in;
layout(constant_id = 0) const int MODE = 0;
layout(std430, binding = 0) readonly buffer Frame { uint frame_px[]; };
layout(std430, binding = 1) readonly buffer Guide { uint guide_px[]; };
layout(std430, binding = 2) readonly buffer Omega { uint omega_w[]; };
layout(std430, binding = 3) buffer HA { vec4 ha[]; };
layout(std430, binding = 4) buffer HB { vec4 hb[]; };
layout(std430, binding = 5) buffer Work { vec4 work[]; };
layout(std430, binding = 6) buffer Slots { uint slots[]; };
layout(binding = 7) uniform isamplerBuffer Ints;
layout(push_constant) uniform PC { PV_INIT_PC_FIELDS } pc;

bool in_omega(int p) { return ((omega_w[p >> 2] >> (8 * (p & 3))) & 0xffu) != 0u; }

// f* - g at box cell p, per channel.
ivec3 seam(int p) {
  int x = p % pc.w0, y = p / pc.w0;
  int P = (y + pc.by) * pc.w + (x + pc.bx);
  uint f = frame_px[P], g = guide_px[P];
  return ivec3(int(f & 0xffu) - int(g & 0xffu), int((f >> 8) & 0xffu) - int((g >> 8) & 0xffu),
               int((f >> 16) & 0xffu) - int((g >> 16) & 0xffu));
}

// float(double(s) / double(r)) for |s| < 2^31, 0 < r < 2^31: the quotient
// rounded to 53 bits, then to 24 (round to nearest even both times), from a
// bit-by-bit long division (at most 121 steps).
float div_as_host(int s, int r) {
  if (s == 0) return 0.0;
  uint a = uint(abs(s)), b = uint(r);
  uint rem = 0u, hi = 0u, lo = 0u, round_bit = 0u;
  int nbits = 0, e = 0;
  for (int i = 30; i >= -90 && nbits < 54; --i) {
    rem = (rem << 1) | (i >= 0 ? (a >> uint(i)) & 1u : 0u);  // rem < b < 2^31: no overflow
    uint qb = 0u;
    if (rem >= b) {
      rem -= b;
      qb = 1u;
    }
    if (nbits == 0) {
      if (qb == 0u) continue;
      e = i;  // the leading bit: 2^e
    }
    if (nbits < 53) {
      hi = (hi << 1) | (lo >> 31);
      lo = (lo << 1) | qb;
    } else {
      round_bit = qb;
    }
    ++nbits;
  }
  // To 53 bits (hi: bits 52..32, lo: 31..0), nearest even; the remainder is
  // the sticky bit.
  if (round_bit != 0u && (rem != 0u || (lo & 1u) != 0u)) {
    lo += 1u;
    if (lo == 0u) hi += 1u;
  }
  if ((hi >> 21) != 0u) {  // carried to 2^53
    hi = 1u << 20;
    lo = 0u;
    e += 1;
  }
  // To 24 bits, nearest even.
  uint m = (hi << 3) | (lo >> 29);
  if (((lo >> 28) & 1u) != 0u && ((lo & 0x0fffffffu) != 0u || (m & 1u) != 0u)) m += 1u;
  if (m == (1u << 24)) {
    m = 1u << 23;
    e += 1;
  }
  return uintBitsToFloat((s < 0 ? 0x80000000u : 0u) | (uint(e + 127) << 23) | (m & 0x7fffffu));
}

// Omega cell p with a neighbour outside Omega (r != 0 possible there).
bool on_ring(int p) {
  return in_omega(p) && !(in_omega(p - 1) && in_omega(p + 1) && in_omega(p - pc.w0) && in_omega(p + pc.w0));
}

vec3 residual(int p) {
  precise vec3 r = (ha[p - 1].rgb + ha[p + 1].rgb) + (ha[p - pc.w0].rgb + ha[p + pc.w0].rgb) - 4.0 * ha[p].rgb;
  return r;
}

void main() {
  int t = int(gl_GlobalInvocationID.x);
  if (MODE == 0) {
    ivec3 d = ivec3(0);
    if (t < pc.ring_n) {
      int q = texelFetch(Ints, pc.ring_off + 2 * t).x, n = texelFetch(Ints, pc.ring_off + 2 * t + 1).x;
      d = n * seam(q);
    }
    ivec3 s = subgroupAdd(d);
    if (subgroupElect())
      for (int c = 0; c < 3; ++c) atomicAdd(slots[pc.slot + 1 + c], uint(s[c]));  // two's complement
  } else if (MODE == 1) {
    if (t != 0) return;
    for (int c = 0; c < 3; ++c)
      slots[pc.slot + 4 + c] = floatBitsToUint(div_as_host(int(slots[pc.slot + 1 + c]), pc.ring));
  } else if (MODE == 2) {
    if (t >= pc.w0 * pc.h0) return;
    vec4 v;
    if (in_omega(t))
      v = vec4(uintBitsToFloat(slots[pc.slot + 4]), uintBitsToFloat(slots[pc.slot + 5]),
               uintBitsToFloat(slots[pc.slot + 6]), 1.0);
    else
      v = vec4(vec3(seam(t)), 0.0);
    ha[t] = v;
    hb[t] = v;
  } else if (MODE == 3) {
    if (t >= pc.list_n) return;
    int q = texelFetch(Ints, pc.list_off + t).x;  // a level-1 unknown
    int I = q % pc.w1, J = q / pc.w1;
    precise vec3 acc = vec3(0.0);
    for (int y = 2 * J - 1; y <= 2 * J + 1; ++y)
      for (int x = 2 * I - 1; x <= 2 * I + 1; ++x) {
        if (x < 1 || y < 1 || x > pc.w0 - 2 || y > pc.h0 - 2) continue;
        int p = y * pc.w0 + x;
        if (!on_ring(p)) continue;
        float wgt = ((x & 1) != 0 ? 0.5 : 1.0) * ((y & 1) != 0 ? 0.5 : 1.0);
        precise vec3 c = wgt * residual(p);
        acc = acc + c;
      }
    work[pc.f1_base + q] = vec4(acc, 0.0);
  } else {
    float m = 0.0;
    if (t < pc.w0 * pc.h0) {
      int x = t % pc.w0, y = t / pc.w0;
      if (x >= 1 && y >= 1 && x <= pc.w0 - 2 && y <= pc.h0 - 2 && on_ring(t)) {
        vec3 a = abs(residual(t));
        m = max(a.r, max(a.g, a.b));
      }
    }
    float sm = subgroupMax(m);
    if (subgroupElect()) atomicMax(slots[pc.slot], floatBitsToUint(sm));
  }
}
