// The fast CPU reference of the exact patch search (method.md, "Multi-view
// Detailization (paper 6.1) - conventions"). Same result bit for bit as
// patch_search_naive, ties included.
//
// Exactness. For a query patch q and a database patch d (108 values each:
// R, G, B of 36 pixels, 0..255):
//   cost = |q - d|^2 = |q|^2 + |d|^2 - 2 q.d
// and with the database stored as signed bytes s = d - 128:
//   q.d  = q.s + 128 sum(q)
//   cost = K(q) + D2(d) - 2 q.s,   K(q) = |q|^2 - 256 sum(q),  D2(d) = |d|^2.
// Every term is an integer well inside int32 (|q.s| <= 108 * 255 * 128 < 2^22,
// D2 <= 7,022,700 < 2^23), so the cost comes out exact. q.s is a u8 x s8 dot
// product: VPDPBUSD (AVX-512 VNNI / AVX-VNNI) does 4 such products and their
// sum into an int32 lane in one instruction, without saturation; the AVX2 path
// widens the bytes to int16 and uses VPMADDWD (also exact). K(q) is constant
// per query, so the kernels minimise S = D2 - 2 q.s and K(q) is added at the end.
//
// Layout (built once in the constructor). The grid stride is 3 and a patch is
// 6 x 6, so patch (col, row) is exactly the 2 x 2 "cells" of 3 x 3 pixels
// (col .. col + 1, row .. row + 1). A cell of one image is 27 values (9 pixels
// x RGB, row-major, alpha dropped) plus one zero byte = 7 dwords. Images are
// grouped in blocks of 16; a block stores, for each cell (row-major over the
// (cols + 1) x (rows + 1) cells that patches use) and each of its 7 dwords, the
// 16 images' dwords side by side: 64 bytes = one zmm = "the same 4 values of 16
// images". So a patch is 28 VPDPBUSD per 16 images (36 with RGBA pixels). The
// last block is padded with zero lanes that are never reported. Next to it,
// D2 of every grid patch of every image: int32, [block][row][col][lane].
//
// Memory: ceil(N / 16) * 16 * (cols + 1) * (rows + 1) * 28 bytes for the
// pixels (0.78 of the RGBA input at 241 x 201, plus at most 15 padding images)
// and ceil(N / 16) * 16 * cols * rows * 4 bytes for D2 (0.11 of the input).
//
// Ties. Per lane (image) the kernels keep the best S and a packed index
// (block << 5 | window position 0..24), updated only on a strict '<' while
// blocks go up and window positions go in row-major order (row, then col): each
// lane holds the lowest block and the lowest (row, col) of its minimum. Lanes,
// threads and blocks are then merged on (cost, image, row, col), the order of
// the naive loops.
//
// Threads: work items are (block, query chunk) pairs handed out in increasing
// order by an atomic counter, so each thread meets the blocks of a chunk in
// increasing order; each thread keeps its own per-query lane state; the states
// are merged at the end with the tie rule above. Queries are visited in
// row-major order so that neighbours reuse the block's cells from cache.
//
// Dispatch at construction with __builtin_cpu_supports: AVX-512 VNNI (512-bit
// VPDPBUSD), else AVX-VNNI (256-bit VPDPBUSD), else AVX2 (VPMADDWD), else a
// portable scalar loop; the binary needs nothing beyond x86-64 (or any other
// target, where only the scalar loop is built). The environment variable
// IM_PATCH_SEARCH_ISA = avx512vnni | avxvnni | avx2 | scalar, read by the
// constructor, caps the path (for tests and benchmarks); a path the CPU lacks
// is never chosen.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#define IM_X86 1
#else
#define IM_X86 0
#endif

#include "core/parallel.h"
#include "detail/patch_search.h"

namespace im {

namespace {

constexpr int kLanes = 16;                        // images per block
constexpr int kVec = kLanes * 4;                  // 64 bytes: one dword of 16 images
constexpr int kCellValues = 27;                   // 3 x 3 pixels x RGB
constexpr int kCellDwords = 7;                    // 27 values + 1 zero byte
constexpr int kCellBytes = kCellDwords * kVec;    // 448: one cell of a block
constexpr int kWin = 2 * kRadius + 1;             // 5: window side in grid cells
constexpr int kPosBits = 5;                       // packed index = block << 5 | position
static_assert(kStride == 3 && kPatch == 2 * kStride, "the cell layout needs 6 x 6 patches at stride 3");

enum class Isa { Scalar = 0, Avx2 = 1, AvxVnni = 2, Avx512Vnni = 3 };

struct AlignedFree {
  void operator()(void* p) const { ::operator delete(p, std::align_val_t(64)); }
};
template <class T>
using AlignedPtr = std::unique_ptr<T[], AlignedFree>;
template <class T>
AlignedPtr<T> aligned_array(size_t n) {
  void* p = ::operator new(std::max<size_t>(n, 1) * sizeof(T), std::align_val_t(64));
  return AlignedPtr<T>(static_cast<T*>(p));
}

// A query patch prepared for the kernels.
struct QPrep {
  uint32_t q8[2][2][kCellDwords];  // [cell row][cell col][dword]: 4 bytes of the cell's 27 values + 0
  int32_t k;                       // |q|^2 - 256 sum(q)
  int col, row;                    // the query patch
  int wr0, wc0;                    // window origin: row - 2, col - 2 (may be < 0)
  int r0, r1, c0, c1;              // the window clipped to the grid, inclusive
};

// Per query and thread: best S and packed index per lane.
struct alignas(64) LaneBest {
  int32_t s[kLanes];
  int32_t idx[kLanes];
};

struct KernelArgs {
  const int8_t* blk;  // the block's cells
  const int32_t* d2;  // the block's D2, [row][col][lane]
  int cells_x;        // cells per row: cols + 1
  int cols;
  int32_t idx_base;  // block << kPosBits
};

using Kernel = void (*)(const KernelArgs&, const QPrep&, LaneBest&);

inline const int8_t* cell_ptr(const KernelArgs& a, int cy, int cx) {
  return a.blk + (size_t(cy) * size_t(a.cells_x) + size_t(cx)) * kCellBytes;
}
inline int32_t packed(const KernelArgs& a, const QPrep& q, int r, int c) {
  return a.idx_base | ((r - q.wr0) * kWin + (c - q.wc0));
}

// ---------------------------------------------------------------------------
// Portable scalar kernel (same layout, same update order).
void kernel_scalar(const KernelArgs& a, const QPrep& q, LaneBest& best) {
  for (int r = q.r0; r <= q.r1; ++r)
    for (int c = q.c0; c <= q.c1; ++c) {
      // Byte t of the 64 is value t % 4 of lane t / 4: a plain loop over the
      // 64 bytes that compilers vectorise well.
      int32_t part[kVec] = {};
      for (int ky = 0; ky < 2; ++ky)
        for (int kx = 0; kx < 2; ++kx) {
          const int8_t* p = cell_ptr(a, r + ky, c + kx);
          for (int k = 0; k < kCellDwords; ++k, p += kVec) {
            const uint32_t qq = q.q8[ky][kx][k];
            const int32_t qb[4] = {int32_t(qq & 0xff), int32_t((qq >> 8) & 0xff), int32_t((qq >> 16) & 0xff),
                                   int32_t(qq >> 24)};
            for (int t = 0; t < kVec; ++t) part[t] += qb[t & 3] * p[t];
          }
        }
      const int32_t* d2 = a.d2 + (size_t(r) * a.cols + c) * kLanes;
      for (int lane = 0; lane < kLanes; ++lane) {
        const int32_t dot = part[4 * lane] + part[4 * lane + 1] + part[4 * lane + 2] + part[4 * lane + 3];
        const int32_t s = d2[lane] - 2 * dot;
        if (s < best.s[lane]) {
          best.s[lane] = s;
          best.idx[lane] = packed(a, q, r, c);
        }
      }
    }
}

#if IM_X86
#define IM_AI __attribute__((always_inline)) inline

// ---------------------------------------------------------------------------
// AVX-512 VNNI. The whole clipped window (NR rows x NC cols, up to 5 x 5) is
// done at once, one accumulator of 16 images per position. For each of the 7
// dwords K, the 4 query cells' dword K sit broadcast in registers, and each
// database vector (dword K of one cell of the (NC + 1) x (NR + 1) cells the
// window covers) is loaded once and fed to every position whose patch holds
// that cell: up to 4 VPDPBUSD per load (0.36 loads per VPDPBUSD for 5 x 5),
// 25 + 4 + 1 of the 32 zmm registers. The recursive templates unroll it all at
// compile time (GCC does not reliably unroll the equivalent loops), and the asm
// keeps each loaded vector in a register: left to itself, GCC folds a reload
// into every VPDPBUSD as a memory operand instead (one load per VPDPBUSD, which
// measured slower here).
#define IM_T __attribute__((target("avx512f,avx512bw,avx512vnni")))
// acc += u8 x s8 dot products of (q, d); AT&T and Intel operand orders.
#define IM_VPDPBUSD "vpdpbusd {%2, %1, %0|%0, %1, %2}"
namespace avx512 {

// Dword K of cell (X, Y) (relative to the first window position of the group)
// feeds every position (X - kx, Y - ky), kx, ky in {0, 1}, whose patch holds the
// cell: up to 4 VPDPBUSD per load.
template <int Y, int X, int K, int NR, int NC>
IM_T IM_AI void cell(__m512i* acc, const __m512i* qb, const int8_t* p) {
  if constexpr (X <= NC) {
    const __m512i d = _mm512_load_si512(p + X * kCellBytes + K * kVec);
    if constexpr (Y < NR && X < NC)
      __asm__(IM_VPDPBUSD : "+v"(acc[Y * NC + X]) : "v"(qb[0]), "v"(d));
    if constexpr (Y < NR && X >= 1)
      __asm__(IM_VPDPBUSD : "+v"(acc[Y * NC + X - 1]) : "v"(qb[1]), "v"(d));
    if constexpr (Y >= 1 && X < NC)
      __asm__(IM_VPDPBUSD : "+v"(acc[(Y - 1) * NC + X]) : "v"(qb[2]), "v"(d));
    if constexpr (Y >= 1 && X >= 1)
      __asm__(IM_VPDPBUSD : "+v"(acc[(Y - 1) * NC + X - 1]) : "v"(qb[3]), "v"(d));
    cell<Y, X + 1, K, NR, NC>(acc, qb, p);
  }
}

template <int Y, int K, int NR, int NC>
IM_T IM_AI void cell_rows(__m512i* acc, const __m512i* qb, const int8_t* const* p) {
  if constexpr (Y <= NR) {
    cell<Y, 0, K, NR, NC>(acc, qb, p[Y]);
    cell_rows<Y + 1, K, NR, NC>(acc, qb, p);
  }
}

// Dword K of the 4 query cells, broadcast, against every cell of the group.
template <int K, int NR, int NC>
IM_T IM_AI void dwords(__m512i* acc, const QPrep& q, const int8_t* const* p) {
  if constexpr (K < kCellDwords) {
    // qb: [ky][kx] = (0, 0), (0, 1), (1, 0), (1, 1).
    const __m512i qb[4] = {_mm512_set1_epi32(int(q.q8[0][0][K])), _mm512_set1_epi32(int(q.q8[0][1][K])),
                           _mm512_set1_epi32(int(q.q8[1][0][K])), _mm512_set1_epi32(int(q.q8[1][1][K]))};
    cell_rows<0, K, NR, NC>(acc, qb, p);
    dwords<K + 1, NR, NC>(acc, q, p);
  }
}

template <int NR, int NC>
IM_T IM_AI void rows(const KernelArgs& a, const QPrep& q, int r, __m512i& bs, __m512i& bi) {
  __m512i acc[NR * NC];
  for (int k = 0; k < NR * NC; ++k) acc[k] = _mm512_setzero_si512();
  const int8_t* p[NR + 1];
  for (int y = 0; y <= NR; ++y) {
    p[y] = cell_ptr(a, r + y, q.c0);
    // Hide that the rows are one stride apart, or GCC may keep loaded vectors
    // in stack slots instead of loading them again.
    __asm__("" : "+r"(p[y]));
  }
  dwords<0, NR, NC>(acc, q, p);
  // Positions in row-major order: a strict '<' keeps the lowest (row, col).
  for (int k = 0; k < NR * NC; ++k) {
    const int rr = r + k / NC, cc = q.c0 + k % NC;
    const __m512i d2 = _mm512_load_si512(a.d2 + (size_t(rr) * a.cols + cc) * kLanes);
    const __m512i s = _mm512_sub_epi32(d2, _mm512_add_epi32(acc[k], acc[k]));
    const __mmask16 m = _mm512_cmplt_epi32_mask(s, bs);
    bs = _mm512_mask_mov_epi32(bs, m, s);
    bi = _mm512_mask_mov_epi32(bi, m, _mm512_set1_epi32(packed(a, q, rr, cc)));
  }
}

template <int NC>
IM_T void kernel(const KernelArgs& a, const QPrep& q, LaneBest& best) {
  __m512i bs = _mm512_load_si512(best.s), bi = _mm512_load_si512(best.idx);
  // All window rows at once: up to 25 accumulators + 4 query broadcasts + 1
  // data vector of the 32 zmm registers.
  switch (q.r1 - q.r0 + 1) {
    case 5: rows<5, NC>(a, q, q.r0, bs, bi); break;
    case 4: rows<4, NC>(a, q, q.r0, bs, bi); break;
    case 3: rows<3, NC>(a, q, q.r0, bs, bi); break;
    case 2: rows<2, NC>(a, q, q.r0, bs, bi); break;
    default: rows<1, NC>(a, q, q.r0, bs, bi); break;
  }
  _mm512_store_si512(best.s, bs);
  _mm512_store_si512(best.idx, bi);
}

}  // namespace avx512
#undef IM_VPDPBUSD
#undef IM_T

// ---------------------------------------------------------------------------
// AVX-VNNI (VEX VPDPBUSD on ymm, 16 registers): a block is two ymm halves of 8
// images. Register blocking as in the AVX2 kernel below: window rows in groups
// of 2, 10 accumulators + 2 query broadcasts + 1 data vector, each loaded cell
// dword fed to the (up to 2) positions of the window row that hold it; the asm
// keeps GCC from folding a reload into every VPDPBUSD.
#define IM_T __attribute__((target("avx2,avxvnni")))
// acc += u8 x s8 dot products of (q, d); AT&T and Intel operand orders.
#define IM_VPDPBUSD "%{vex%} vpdpbusd {%2, %1, %0|%0, %1, %2}"
namespace avxvnni {

template <int X, int NC>
IM_T IM_AI void cell(__m256i* acc, __m256i q_left, __m256i q_right, const int8_t* p) {
  if constexpr (X <= NC) {
    const __m256i d = _mm256_load_si256(reinterpret_cast<const __m256i*>(p + X * kCellBytes));
    if constexpr (X < NC) __asm__(IM_VPDPBUSD : "+x"(acc[X]) : "x"(q_left), "x"(d));
    if constexpr (X >= 1) __asm__(IM_VPDPBUSD : "+x"(acc[X - 1]) : "x"(q_right), "x"(d));
    cell<X + 1, NC>(acc, q_left, q_right, p);
  }
}

template <int K, int KY, int I, int NR, int NC>
IM_T IM_AI void window_rows(__m256i* acc, __m256i q_left, __m256i q_right, const int8_t* const* p) {
  if constexpr (I < NR) {
    cell<0, NC>(acc + I * NC, q_left, q_right, p[I + KY] + K * kVec);
    window_rows<K, KY, I + 1, NR, NC>(acc, q_left, q_right, p);
  }
}

template <int K, int KY, int NR, int NC>
IM_T IM_AI void dwords(__m256i* acc, const QPrep& q, const int8_t* const* p) {
  if constexpr (K < kCellDwords) {
    if constexpr (KY < 2) {
      const __m256i q_left = _mm256_set1_epi32(int(q.q8[KY][0][K]));
      const __m256i q_right = _mm256_set1_epi32(int(q.q8[KY][1][K]));
      window_rows<K, KY, 0, NR, NC>(acc, q_left, q_right, p);
      dwords<K, KY + 1, NR, NC>(acc, q, p);
    } else {
      dwords<K + 1, 0, NR, NC>(acc, q, p);
    }
  }
}

template <int NR, int NC>
IM_T IM_AI void rows(const KernelArgs& a, const QPrep& q, int r, int half, __m256i& bs, __m256i& bi) {
  __m256i acc[NR * NC];
  for (int k = 0; k < NR * NC; ++k) acc[k] = _mm256_setzero_si256();
  const int8_t* p[NR + 1];
  for (int y = 0; y <= NR; ++y) {
    p[y] = cell_ptr(a, r + y, q.c0) + 32 * half;
    __asm__("" : "+r"(p[y]));  // see the AVX-512 kernel
  }
  dwords<0, 0, NR, NC>(acc, q, p);
  // Positions in row-major order: a strict '<' keeps the lowest (row, col).
  for (int k = 0; k < NR * NC; ++k) {
    const int rr = r + k / NC, cc = q.c0 + k % NC;
    const __m256i d2 =
        _mm256_load_si256(reinterpret_cast<const __m256i*>(a.d2 + (size_t(rr) * a.cols + cc) * kLanes + 8 * half));
    const __m256i s = _mm256_sub_epi32(d2, _mm256_add_epi32(acc[k], acc[k]));
    const __m256i m = _mm256_cmpgt_epi32(bs, s);
    bs = _mm256_blendv_epi8(bs, s, m);
    bi = _mm256_blendv_epi8(bi, _mm256_set1_epi32(packed(a, q, rr, cc)), m);
  }
}

template <int NC>
IM_T void kernel(const KernelArgs& a, const QPrep& q, LaneBest& best) {
  for (int half = 0; half < 2; ++half) {
    __m256i bs = _mm256_load_si256(reinterpret_cast<const __m256i*>(best.s + 8 * half));
    __m256i bi = _mm256_load_si256(reinterpret_cast<const __m256i*>(best.idx + 8 * half));
    int r = q.r0;
    for (; r + 1 <= q.r1; r += 2) rows<2, NC>(a, q, r, half, bs, bi);
    if (r <= q.r1) rows<1, NC>(a, q, r, half, bs, bi);
    _mm256_store_si256(reinterpret_cast<__m256i*>(best.s + 8 * half), bs);
    _mm256_store_si256(reinterpret_cast<__m256i*>(best.idx + 8 * half), bi);
  }
}

}  // namespace avxvnni
#undef IM_VPDPBUSD
#undef IM_T

// ---------------------------------------------------------------------------
// AVX2. A quarter block (4 images x 4 values = 16 bytes) widened to 16 int16;
// VPMADDWD with the query dword widened the same way gives 2 int32 partial sums
// per image (summed at the end with VPHADDD). Register blocking on window row
// groups of 2: 10 accumulators + 2 query broadcasts + 1 data vector + 1
// product of the 16 ymm registers; each widened cell dword is fed to the (up
// to 2) positions of the window row that hold it.
#define IM_T __attribute__((target("avx2")))
namespace avx2 {

// acc += VPMADDWD(d, q). The empty asm pins acc to a register after each step;
// without it GCC reassociates the sums, computes all products first and spills.
IM_T IM_AI void madd_into(__m256i& acc, __m256i d, __m256i q) {
  acc = _mm256_add_epi32(acc, _mm256_madd_epi16(d, q));
  __asm__("" : "+x"(acc));
}

// Cell X of a cell row, for window row acc (cell row = window row + ky): the
// left cell (kx = 0) of position X, the right cell of X - 1.
template <int X, int NC>
IM_T IM_AI void cell(__m256i* acc, __m256i q_left, __m256i q_right, const int8_t* p) {
  if constexpr (X <= NC) {
    const __m256i d = _mm256_cvtepi8_epi16(_mm_load_si128(reinterpret_cast<const __m128i*>(p + X * kCellBytes)));
    if constexpr (X < NC) madd_into(acc[X], d, q_left);
    if constexpr (X >= 1) madd_into(acc[X - 1], d, q_right);
    cell<X + 1, NC>(acc, q_left, q_right, p);
  }
}

template <int K, int KY, int I, int NR, int NC>
IM_T IM_AI void window_rows(__m256i* acc, __m256i q_left, __m256i q_right, const int8_t* const* p) {
  if constexpr (I < NR) {
    cell<0, NC>(acc + I * NC, q_left, q_right, p[I + KY] + K * kVec);
    window_rows<K, KY, I + 1, NR, NC>(acc, q_left, q_right, p);
  }
}

// Dword K of cell row KY of the query (2 broadcasts live: 10 accumulators + 2
// + 1 data + 1 product of the 16 ymm registers).
template <int K, int KY, int NR, int NC>
IM_T IM_AI void dwords(__m256i* acc, const QPrep& q, const int8_t* const* p) {
  if constexpr (K < kCellDwords) {
    if constexpr (KY < 2) {
      const __m256i q_left = _mm256_cvtepu8_epi16(_mm_set1_epi32(int(q.q8[KY][0][K])));
      const __m256i q_right = _mm256_cvtepu8_epi16(_mm_set1_epi32(int(q.q8[KY][1][K])));
      window_rows<K, KY, 0, NR, NC>(acc, q_left, q_right, p);
      dwords<K, KY + 1, NR, NC>(acc, q, p);
    } else {
      dwords<K + 1, 0, NR, NC>(acc, q, p);
    }
  }
}

template <int NR, int NC>
IM_T IM_AI void rows(const KernelArgs& a, const QPrep& q, int r, int quarter, __m128i& bs, __m128i& bi) {
  __m256i acc[NR * NC];
  for (int k = 0; k < NR * NC; ++k) acc[k] = _mm256_setzero_si256();
  const int8_t* p[NR + 1];
  for (int y = 0; y <= NR; ++y) p[y] = cell_ptr(a, r + y, q.c0) + 16 * quarter;
  dwords<0, 0, NR, NC>(acc, q, p);
  // Positions in row-major order: a strict '<' keeps the lowest (row, col).
  for (int k = 0; k < NR * NC; ++k) {
    const int rr = r + k / NC, cc = q.c0 + k % NC;
    // hadd(x, x) = [x0+x1, x2+x3, ., . | x4+x5, x6+x7, ., .]: images 0 1 | 2 3.
    const __m256i h = _mm256_hadd_epi32(acc[k], acc[k]);
    const __m128i dot = _mm_unpacklo_epi64(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1));
    const __m128i d2 =
        _mm_load_si128(reinterpret_cast<const __m128i*>(a.d2 + (size_t(rr) * a.cols + cc) * kLanes + 4 * quarter));
    const __m128i s = _mm_sub_epi32(d2, _mm_add_epi32(dot, dot));
    const __m128i m = _mm_cmpgt_epi32(bs, s);
    bs = _mm_blendv_epi8(bs, s, m);
    bi = _mm_blendv_epi8(bi, _mm_set1_epi32(packed(a, q, rr, cc)), m);
  }
}

template <int NC>
IM_T void kernel(const KernelArgs& a, const QPrep& q, LaneBest& best) {
  for (int quarter = 0; quarter < 4; ++quarter) {
    __m128i bs = _mm_load_si128(reinterpret_cast<const __m128i*>(best.s + 4 * quarter));
    __m128i bi = _mm_load_si128(reinterpret_cast<const __m128i*>(best.idx + 4 * quarter));
    // Window rows in increasing order, in groups of 2 (5 = 2 + 2 + 1).
    int r = q.r0;
    for (; r + 1 <= q.r1; r += 2) rows<2, NC>(a, q, r, quarter, bs, bi);
    if (r <= q.r1) rows<1, NC>(a, q, r, quarter, bs, bi);
    _mm_store_si128(reinterpret_cast<__m128i*>(best.s + 4 * quarter), bs);
    _mm_store_si128(reinterpret_cast<__m128i*>(best.idx + 4 * quarter), bi);
  }
}

}  // namespace avx2
#undef IM_T
#undef IM_AI

bool cpu_has(Isa isa) {
  __builtin_cpu_init();
  switch (isa) {
    case Isa::Avx512Vnni:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vnni");
    case Isa::AvxVnni: {
      // CPUID.(EAX=7, ECX=1):EAX bit 4 (not every compiler's
      // __builtin_cpu_supports knows "avxvnni"); the OS's YMM support comes
      // with the avx2 check.
      unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
      return __builtin_cpu_supports("avx2") && __get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx) && (eax & (1u << 4));
    }
    case Isa::Avx2:
      return __builtin_cpu_supports("avx2");
    case Isa::Scalar:
      return true;
  }
  return false;
}
#else
bool cpu_has(Isa isa) { return isa == Isa::Scalar; }
#endif

Isa choose_isa() {
  Isa cap = Isa::Avx512Vnni;
  if (const char* e = std::getenv("IM_PATCH_SEARCH_ISA")) {
    const std::string s = e;
    if (s == "scalar") cap = Isa::Scalar;
    else if (s == "avx2") cap = Isa::Avx2;
    else if (s == "avxvnni") cap = Isa::AvxVnni;
  }
  for (int i = int(cap); i > 0; --i)
    if (cpu_has(Isa(i))) return Isa(i);
  return Isa::Scalar;
}

// kernels[nc - 1] serves a clipped window of nc columns.
void pick_kernels(Isa isa, Kernel (&k)[kWin]) {
  switch (isa) {
#if IM_X86
    case Isa::Avx512Vnni:
      k[0] = avx512::kernel<1>, k[1] = avx512::kernel<2>, k[2] = avx512::kernel<3>, k[3] = avx512::kernel<4>,
      k[4] = avx512::kernel<5>;
      return;
    case Isa::AvxVnni:
      k[0] = avxvnni::kernel<1>, k[1] = avxvnni::kernel<2>, k[2] = avxvnni::kernel<3>, k[3] = avxvnni::kernel<4>,
      k[4] = avxvnni::kernel<5>;
      return;
    case Isa::Avx2:
      k[0] = avx2::kernel<1>, k[1] = avx2::kernel<2>, k[2] = avx2::kernel<3>, k[3] = avx2::kernel<4>,
      k[4] = avx2::kernel<5>;
      return;
#endif
    default:
      for (Kernel& f : k) f = kernel_scalar;
      return;
  }
}

// run_threads (core/parallel.h): f(t) for t in [0, n), the calling thread
// being thread 0, an exception in any rethrown here.

// Lexicographic (cost, image, row, col): the order of the naive loops.
bool better(const NnfEntry& a, const NnfEntry& b) {
  if (a.cost != b.cost) return a.cost < b.cost;
  if (a.image != b.image) return a.image < b.image;
  if (a.src_row != b.src_row) return a.src_row < b.src_row;
  return a.src_col < b.src_col;
}

// Byte offset in an RGBA image, relative to the cell's top-left pixel, of value
// v (0..26) of the cell: pixel v / 3 (row-major in 3 x 3), channel v % 3.
size_t cell_value_offset(int v, int width) {
  const int px = v / 3, ch = v % 3;
  return (size_t(px / 3) * size_t(width) + size_t(px % 3)) * 4 + size_t(ch);
}

}  // namespace

struct CpuPatchSearch::Impl {
  int width = 0, height = 0, count = 0;
  Grid grid;
  int cells_x = 0, cells_y = 0;  // cols + 1, rows + 1
  int blocks = 0;
  int threads = 1;
  size_t block_bytes = 0;  // cells_x * cells_y * 448
  size_t block_d2 = 0;     // cols * rows * 16
  AlignedPtr<int8_t> data;
  AlignedPtr<int32_t> d2;
  Isa isa = Isa::Scalar;
  Kernel kernels[kWin] = {};
};

CpuPatchSearch::CpuPatchSearch(const MouthDbView& db, int threads) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (db.width < kPatch || db.height < kPatch)
    throw std::invalid_argument("CpuPatchSearch: image " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + " is smaller than one 6x6 patch");
  if (db.count < 0) throw std::invalid_argument("CpuPatchSearch: negative image count");
  if (db.count > 0 && db.rgba == nullptr) throw std::invalid_argument("CpuPatchSearch: no image data");
  m.width = db.width;
  m.height = db.height;
  m.count = db.count;
  m.grid = Grid::for_size(db.width, db.height);
  m.cells_x = m.grid.cols + 1;
  m.cells_y = m.grid.rows + 1;
  m.blocks = (db.count + kLanes - 1) / kLanes;
  m.threads = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
  m.block_bytes = size_t(m.cells_x) * size_t(m.cells_y) * kCellBytes;
  m.block_d2 = size_t(m.grid.cols) * size_t(m.grid.rows) * kLanes;
  m.data = aligned_array<int8_t>(size_t(m.blocks) * m.block_bytes);
  m.d2 = aligned_array<int32_t>(size_t(m.blocks) * m.block_d2);
  m.isa = choose_isa();
  pick_kernels(m.isa, m.kernels);

  // Re-lay block by block, in parallel.
  const int W = m.width, H = m.height, cols = m.grid.cols, rows = m.grid.rows;
  size_t offs[kCellValues];
  for (int v = 0; v < kCellValues; ++v) offs[v] = cell_value_offset(v, W);
  const int nthreads = std::min(m.threads, std::max(1, m.blocks));
  // Scratch per thread, allocated here so that the threads themselves cannot throw.
  std::vector<std::vector<int32_t>> sq_of(size_t(nthreads), std::vector<int32_t>(size_t(W) * H));
  std::vector<std::vector<int32_t>> hsum_of(size_t(nthreads), std::vector<int32_t>(size_t(H) * cols));
  std::atomic<int> next{0};
  run_threads(nthreads, [&](int t) {
    std::vector<int32_t>& sq = sq_of[size_t(t)];
    std::vector<int32_t>& hsum = hsum_of[size_t(t)];
    for (int b; (b = next.fetch_add(1)) < m.blocks;) {
      int8_t* dst = m.data.get() + size_t(b) * m.block_bytes;
      int32_t* d2 = m.d2.get() + size_t(b) * m.block_d2;
      std::memset(dst, 0, m.block_bytes);  // padding lanes and the 28th byte of each cell stay 0
      for (int lane = 0; lane < kLanes; ++lane) {
        const int i = b * kLanes + lane;
        if (i >= m.count) {
          // Padding lane: a D2 no real candidate reaches (real S = cost - K(q)
          // < 2^24); never reported either way.
          for (size_t p = 0; p < size_t(cols) * rows; ++p) d2[p * kLanes + lane] = 1 << 29;
          continue;
        }
        const uint8_t* src = db.image(i);
        for (int cy = 0; cy < m.cells_y; ++cy)
          for (int cx = 0; cx < m.cells_x; ++cx) {
            const uint8_t* s = src + (size_t(3 * cy) * W + size_t(3 * cx)) * 4;
            int8_t* d = dst + (size_t(cy) * m.cells_x + cx) * kCellBytes + lane * 4;
            for (int v = 0; v < kCellValues; ++v) d[(v >> 2) * kVec + (v & 3)] = int8_t(int(s[offs[v]]) - 128);
          }
        // D2 of every grid patch: 6-wide sums at stride 3 along x, then along y.
        for (size_t p = 0; p < size_t(W) * H; ++p) {
          const uint8_t* s = src + p * 4;
          sq[p] = int32_t(s[0]) * s[0] + int32_t(s[1]) * s[1] + int32_t(s[2]) * s[2];
        }
        for (int y = 0; y < H; ++y)
          for (int c = 0; c < cols; ++c) {
            int32_t acc = 0;
            for (int dx = 0; dx < kPatch; ++dx) acc += sq[size_t(y) * W + kStride * c + dx];
            hsum[size_t(y) * cols + c] = acc;
          }
        for (int r = 0; r < rows; ++r)
          for (int c = 0; c < cols; ++c) {
            int32_t acc = 0;
            for (int dy = 0; dy < kPatch; ++dy) acc += hsum[size_t(kStride * r + dy) * cols + c];
            d2[(size_t(r) * cols + c) * kLanes + lane] = acc;
          }
      }
    }
  });
}

CpuPatchSearch::~CpuPatchSearch() = default;
CpuPatchSearch::CpuPatchSearch(CpuPatchSearch&&) noexcept = default;
CpuPatchSearch& CpuPatchSearch::operator=(CpuPatchSearch&&) noexcept = default;

int CpuPatchSearch::width() const { return impl_->width; }
int CpuPatchSearch::height() const { return impl_->height; }
int CpuPatchSearch::count() const { return impl_->count; }

std::vector<NnfEntry> CpuPatchSearch::search(const uint8_t* query, const std::vector<PatchPos>& queries) const {
  const Impl& m = *impl_;
  const Grid& g = m.grid;
  if (m.count <= 0) throw std::invalid_argument("CpuPatchSearch::search: the database has no images");
  const size_t nq = queries.size();
  if (nq == 0) return {};
  if (query == nullptr) throw std::invalid_argument("CpuPatchSearch::search: no query image");

  // Prepare the queries.
  size_t offs[kCellValues];
  for (int v = 0; v < kCellValues; ++v) offs[v] = cell_value_offset(v, m.width);
  std::vector<QPrep> prep(nq);
  for (size_t n = 0; n < nq; ++n) {
    const PatchPos qp = queries[n];
    if (qp.col < 0 || qp.col >= g.cols || qp.row < 0 || qp.row >= g.rows)
      throw std::invalid_argument("CpuPatchSearch::search: query patch (" + std::to_string(qp.col) + ", " +
                                  std::to_string(qp.row) + ") is outside the " + std::to_string(g.cols) + "x" +
                                  std::to_string(g.rows) + " grid");
    QPrep& p = prep[n];
    p.col = qp.col;
    p.row = qp.row;
    p.wr0 = qp.row - kRadius;
    p.wc0 = qp.col - kRadius;
    p.r0 = std::max(0, p.wr0);
    p.r1 = std::min(g.rows - 1, qp.row + kRadius);
    p.c0 = std::max(0, p.wc0);
    p.c1 = std::min(g.cols - 1, qp.col + kRadius);
    int32_t sq = 0, sum = 0;
    for (int ky = 0; ky < 2; ++ky)
      for (int kx = 0; kx < 2; ++kx) {
        const uint8_t* s = query + (size_t(3 * (qp.row + ky)) * m.width + size_t(3 * (qp.col + kx))) * 4;
        uint8_t bytes[4 * kCellDwords] = {};
        for (int v = 0; v < kCellValues; ++v) {
          const uint8_t x = s[offs[v]];
          bytes[v] = x;
          sq += int32_t(x) * x;
          sum += x;
        }
        for (int k = 0; k < kCellDwords; ++k)
          p.q8[ky][kx][k] = uint32_t(bytes[4 * k]) | uint32_t(bytes[4 * k + 1]) << 8 |
                            uint32_t(bytes[4 * k + 2]) << 16 | uint32_t(bytes[4 * k + 3]) << 24;
      }
    p.k = sq - 256 * sum;
  }

  // Visit queries in row-major order so that neighbours reuse cached cells.
  std::vector<uint32_t> order(nq);
  for (size_t n = 0; n < nq; ++n) order[n] = uint32_t(n);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return prep[a].row != prep[b].row ? prep[a].row < prep[b].row : prep[a].col < prep[b].col;
  });

  // Work items (block, query chunk), block-major; enough chunks that every
  // thread has several items even when there are few blocks.
  const int nthreads = std::max(1, m.threads);
  const size_t want_items = size_t(8) * size_t(nthreads);
  const size_t chunks = std::min(nq, std::max<size_t>(1, (want_items + m.blocks - 1) / size_t(m.blocks)));
  const size_t chunk_len = (nq + chunks - 1) / chunks;
  const size_t items = size_t(m.blocks) * chunks;
  const int used_threads = int(std::min(size_t(nthreads), items));

  // Per thread and query (index into `order`): lane state, and whether it was
  // touched. Allocated here so that the threads themselves cannot throw.
  std::vector<std::vector<LaneBest>> states(static_cast<size_t>(used_threads), std::vector<LaneBest>(nq));
  std::vector<std::vector<uint8_t>> touched(static_cast<size_t>(used_threads), std::vector<uint8_t>(nq, 0));
  std::atomic<size_t> next{0};
  run_threads(used_threads, [&](int t) {
    std::vector<LaneBest>& st = states[size_t(t)];
    std::vector<uint8_t>& seen = touched[size_t(t)];
    for (size_t it; (it = next.fetch_add(1)) < items;) {
      const int b = int(it / chunks);
      const size_t ch = it % chunks;
      const size_t k0 = ch * chunk_len, k1 = std::min(nq, k0 + chunk_len);
      const KernelArgs a{m.data.get() + size_t(b) * m.block_bytes, m.d2.get() + size_t(b) * m.block_d2, m.cells_x,
                         g.cols, int32_t(b) << kPosBits};
      for (size_t n = k0; n < k1; ++n) {
        LaneBest& lb = st[n];
        if (!seen[n]) {
          for (int l = 0; l < kLanes; ++l) lb.s[l] = INT32_MAX, lb.idx[l] = 0;
          seen[n] = 1;
        }
        const QPrep& q = prep[order[n]];
        m.kernels[q.c1 - q.c0](a, q, lb);
      }
    }
  });

  // Merge lanes and threads with the tie rule.
  std::vector<NnfEntry> out(nq);
  for (size_t n = 0; n < nq; ++n) {
    const QPrep& q = prep[order[n]];
    NnfEntry best{q.col, q.row, -1, -1, -1, UINT32_MAX};
    for (int t = 0; t < used_threads; ++t) {
      if (!touched[size_t(t)][n]) continue;
      const LaneBest& lb = states[size_t(t)][n];
      for (int l = 0; l < kLanes; ++l) {
        if (lb.s[l] == INT32_MAX) continue;
        const int b = lb.idx[l] >> kPosBits, pos = lb.idx[l] & ((1 << kPosBits) - 1);
        const int image = b * kLanes + l;
        if (image >= m.count) continue;
        const NnfEntry e{q.col, q.row, image, q.wc0 + pos % kWin, q.wr0 + pos / kWin, uint32_t(q.k + lb.s[l])};
        if (better(e, best)) best = e;
      }
    }
    out[order[n]] = best;
  }
  return out;
}

}  // namespace im
