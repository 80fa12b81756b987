// The exact patch search in a colour-normalised space (detail/patch_search.h,
// DetailOptions::mean_removed_search): the plain reference and the
// multi-threaded one. Both minimise, over the same candidates and with the
// same ties as patch_search_naive,
//   cost = 36 SSD(q, d) - sum_c (Sq_c - Sd_c)^2
// (Sq_c, Sd_c: the patches' sums of channel c over their 36 pixels), which is
// 36 times the SSD of the patches with their mean colours removed. Integers
// throughout: 36 SSD <= 252,817,200 < 2^28, so the cost fits a uint32.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel.h"
#include "detail/patch_search.h"

namespace im {

namespace {

void check_args(const char* fn, const Grid& g, const MouthDbView& db, const std::vector<PatchPos>& queries) {
  if (g.cols <= 0 || g.rows <= 0)
    throw std::invalid_argument(std::string(fn) + ": image " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + " is smaller than one 6x6 patch");
  if (db.count <= 0) throw std::invalid_argument(std::string(fn) + ": the database has no images");
  for (const PatchPos& q : queries)
    if (q.col < 0 || q.col >= g.cols || q.row < 0 || q.row >= g.rows)
      throw std::invalid_argument(std::string(fn) + ": query patch (" + std::to_string(q.col) + ", " +
                                  std::to_string(q.row) + ") is outside the " + std::to_string(g.cols) + "x" +
                                  std::to_string(g.rows) + " grid");
}

// Lexicographic (cost, image, row, col): the naive loops' order.
bool better(const NnfEntry& a, const NnfEntry& b) {
  if (a.cost != b.cost) return a.cost < b.cost;
  if (a.image != b.image) return a.image < b.image;
  if (a.src_row != b.src_row) return a.src_row < b.src_row;
  return a.src_col < b.src_col;
}

}  // namespace

uint32_t mean_removed_cost(const uint8_t* a, const uint8_t* b, int width, int ax, int ay, int bx, int by) {
  int64_t ssd = 0, sa[3] = {0, 0, 0}, sb[3] = {0, 0, 0};
  for (int dy = 0; dy < kPatch; ++dy)
    for (int dx = 0; dx < kPatch; ++dx) {
      const uint8_t* pa = a + (size_t(ay + dy) * size_t(width) + size_t(ax + dx)) * 4;
      const uint8_t* pb = b + (size_t(by + dy) * size_t(width) + size_t(bx + dx)) * 4;
      for (int ch = 0; ch < 3; ++ch) {
        const int64_t d = int64_t(pa[ch]) - int64_t(pb[ch]);
        ssd += d * d;
        sa[ch] += pa[ch];
        sb[ch] += pb[ch];
      }
    }
  int64_t corr = 0;
  for (int ch = 0; ch < 3; ++ch) corr += (sa[ch] - sb[ch]) * (sa[ch] - sb[ch]);
  return uint32_t(36 * ssd - corr);
}

std::vector<NnfEntry> patch_search_mean_removed_naive(const MouthDbView& db, const uint8_t* query,
                                                      const std::vector<PatchPos>& queries) {
  const Grid g = Grid::for_size(db.width, db.height);
  check_args("patch_search_mean_removed_naive", g, db, queries);
  std::vector<NnfEntry> out;
  out.reserve(queries.size());
  for (const PatchPos& q : queries) {
    NnfEntry best{q.col, q.row, -1, -1, -1, UINT32_MAX};
    for (int i = 0; i < db.count; ++i)
      for (int r = std::max(0, q.row - kRadius); r <= std::min(g.rows - 1, q.row + kRadius); ++r)
        for (int c = std::max(0, q.col - kRadius); c <= std::min(g.cols - 1, q.col + kRadius); ++c) {
          const uint32_t cost =
              mean_removed_cost(query, db.image(i), db.width, kStride * q.col, kStride * q.row, kStride * c, kStride * r);
          if (cost < best.cost) best = {q.col, q.row, i, c, r, cost};
        }
    out.push_back(best);
  }
  return out;
}

std::vector<NnfEntry> patch_search_mean_removed(const MouthDbView& db, const uint8_t* query,
                                                const std::vector<PatchPos>& queries, int threads) {
  const Grid g = Grid::for_size(db.width, db.height);
  check_args("patch_search_mean_removed", g, db, queries);
  if (queries.empty()) return {};
  const int W = db.width;
  const size_t nq = queries.size();
  // Per query: its 6 rows of 6 RGBA pixels with alpha 0 (so a 24-byte row
  // dot with the database's RGBA row counts R, G, B only), |q|^2 and Sq.
  std::vector<uint8_t> qpx(nq * 144);
  std::vector<int64_t> qk(nq);  // 36 |q|^2 - sum_c Sq_c^2
  std::vector<int32_t> qs(nq * 3);
  for (size_t k = 0; k < nq; ++k) {
    int64_t q2 = 0, s[3] = {0, 0, 0};
    for (int dy = 0; dy < kPatch; ++dy)
      for (int dx = 0; dx < kPatch; ++dx) {
        const uint8_t* p = query + (size_t(kStride * queries[k].row + dy) * W + size_t(kStride * queries[k].col + dx)) * 4;
        uint8_t* o = &qpx[k * 144 + size_t(dy) * 24 + size_t(dx) * 4];
        for (int c = 0; c < 3; ++c) {
          o[c] = p[c];
          q2 += int64_t(p[c]) * p[c];
          s[c] += p[c];
        }
        o[3] = 0;
      }
    qk[k] = 36 * q2 - (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int c = 0; c < 3; ++c) qs[k * 3 + c] = int32_t(s[c]);
  }
  const int nthreads = std::max(1, std::min(threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency())),
                                            db.count));
  std::vector<std::vector<NnfEntry>> best(static_cast<size_t>(nthreads));
  std::atomic<int> next{0};
  auto work = [&](int t) {
    std::vector<NnfEntry>& b = best[size_t(t)];
    for (size_t k = 0; k < nq; ++k) b.push_back({queries[k].col, queries[k].row, -1, -1, -1, UINT32_MAX});
    // Per image: each grid patch's 36 |d|^2 - sum_c Sd_c^2 and Sd, from 3x3 block sums.
    const int bc = g.cols + 1, br = g.rows + 1;  // 3x3 blocks the patches use
    std::vector<int64_t> blk(size_t(bc) * br * 4);
    std::vector<int64_t> dk(size_t(g.cols) * g.rows);
    std::vector<int32_t> ds(size_t(g.cols) * g.rows * 3);
    for (int i; (i = next.fetch_add(1)) < db.count;) {
      const uint8_t* img = db.image(i);
      for (int by = 0; by < br; ++by)
        for (int bx = 0; bx < bc; ++bx) {
          int64_t* o = &blk[(size_t(by) * bc + bx) * 4];
          o[0] = o[1] = o[2] = o[3] = 0;
          for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 3; ++x) {
              const uint8_t* p = img + (size_t(3 * by + y) * W + size_t(3 * bx + x)) * 4;
              for (int c = 0; c < 3; ++c) {
                o[c] += p[c];
                o[3] += int64_t(p[c]) * p[c];
              }
            }
        }
      for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.cols; ++c) {
          int64_t s[4] = {0, 0, 0, 0};
          for (int v = 0; v < 2; ++v)
            for (int u = 0; u < 2; ++u)
              for (int j = 0; j < 4; ++j) s[j] += blk[(size_t(r + v) * bc + size_t(c + u)) * 4 + size_t(j)];
          const size_t cell = size_t(r) * g.cols + c;
          dk[cell] = 36 * s[3] - (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
          for (int j = 0; j < 3; ++j) ds[cell * 3 + size_t(j)] = int32_t(s[j]);
        }
      for (size_t k = 0; k < nq; ++k) {
        const PatchPos q = queries[k];
        const uint8_t* qp = &qpx[k * 144];
        NnfEntry& e = b[k];
        for (int r = std::max(0, q.row - kRadius); r <= std::min(g.rows - 1, q.row + kRadius); ++r)
          for (int c = std::max(0, q.col - kRadius); c <= std::min(g.cols - 1, q.col + kRadius); ++c) {
            int32_t dot = 0;
            for (int dy = 0; dy < kPatch; ++dy) {
              const uint8_t* dp = img + (size_t(kStride * r + dy) * W + size_t(kStride * c)) * 4;
              const uint8_t* qr = qp + dy * 24;
              for (int x = 0; x < 24; ++x) dot += int32_t(qr[x]) * int32_t(dp[x]);
            }
            const size_t cell = size_t(r) * g.cols + c;
            // 36 SSD - sum (Sq - Sd)^2 = Kq + Kd - 2 (36 q.d - Sq.Sd)
            const int64_t sqd = int64_t(qs[k * 3]) * ds[cell * 3] + int64_t(qs[k * 3 + 1]) * ds[cell * 3 + 1] +
                                int64_t(qs[k * 3 + 2]) * ds[cell * 3 + 2];
            const uint32_t cost = uint32_t(qk[k] + dk[cell] - 2 * (36 * int64_t(dot) - sqd));
            const NnfEntry cand{q.col, q.row, i, c, r, cost};
            if (better(cand, e)) e = cand;
          }
      }
    }
  };
  run_threads(nthreads, work);
  std::vector<NnfEntry> out = std::move(best[0]);
  for (int t = 1; t < nthreads; ++t)
    for (size_t k = 0; k < nq; ++k)
      if (better(best[size_t(t)][k], out[k])) out[k] = best[size_t(t)][k];
  return out;
}

}  // namespace im
