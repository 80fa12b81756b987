#include <immintrin.h>

#include <atomic>
#include <thread>

#include "bench.h"

namespace im::bench {
namespace {

// 12 independent accumulator chains hide the FMA latency (4-5 cycles, 2 ports).
__attribute__((target("avx2,fma"))) float fma_loop_avx2(long iters) {
  __m256 a[12];
  for (int i = 0; i < 12; ++i) a[i] = _mm256_set1_ps(1.0f + i * 1e-3f);
  const __m256 m = _mm256_set1_ps(0.999999f), c = _mm256_set1_ps(1e-6f);
  for (long k = 0; k < iters; ++k)
    for (int i = 0; i < 12; ++i) a[i] = _mm256_fmadd_ps(a[i], m, c);
  __m256 s = a[0];
  for (int i = 1; i < 12; ++i) s = _mm256_add_ps(s, a[i]);
  float out[8];
  _mm256_storeu_ps(out, s);
  return out[0] + out[7];
}

float muladd_loop_sse(long iters) {
  __m128 a[12];
  for (int i = 0; i < 12; ++i) a[i] = _mm_set1_ps(1.0f + i * 1e-3f);
  const __m128 m = _mm_set1_ps(0.999999f), c = _mm_set1_ps(1e-6f);
  for (long k = 0; k < iters; ++k)
    for (int i = 0; i < 12; ++i) a[i] = _mm_add_ps(_mm_mul_ps(a[i], m), c);
  __m128 s = a[0];
  for (int i = 1; i < 12; ++i) s = _mm_add_ps(s, a[i]);
  return _mm_cvtss_f32(s);
}

}  // namespace

double measure_fma_peak_gflops(int threads, std::string* isa) {
  bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (isa) *isa = avx2 ? "avx2-fma" : "sse-muladd";
  const long iters = 40'000'000;  // ~0.2-0.4 s a thread
  std::vector<double> runs;
  for (int rep = 0; rep < 3; ++rep) {
    std::atomic<float> sink{0};
    auto t0 = Clock::now();
    std::vector<std::thread> ts;
    for (int t = 0; t < threads; ++t)
      ts.emplace_back([&] { sink = sink + (avx2 ? fma_loop_avx2(iters) : muladd_loop_sse(iters)); });
    for (auto& t : ts) t.join();
    double s = ms_since(t0) * 1e-3;
    double flops = double(threads) * iters * 12 * (avx2 ? 8 : 4) * 2;
    runs.push_back(flops / s * 1e-9);
  }
  return *std::max_element(runs.begin(), runs.end());  // peak: the best of three
}

}  // namespace im::bench
