// Exact patch search by successive elimination; the bounds, their exactness
// and their memory cost are described in patch_search_pruned.h.
#include "detail/patch_search_pruned.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace im {

namespace {

constexpr int kLanePad = 16;           // image count padded to this
constexpr int kCellTerms = 12;         // 4 cells x 3 channels
constexpr int kWinSide = 2 * kRadius + 1;
constexpr int kSampleImages = 8;       // co-located guesses spread over the database
static_assert(kStride == 3 && kPatch == 2 * kStride, "the cell bound needs 6 x 6 patches at stride 3");

// key[i] = sum over the 12 (cell, channel) terms of (q[k] - s[k][i])^2, for i in [0, n).
#define IM_KEYS_BODY                                                     \
  int32_t qk[kCellTerms];                                                \
  const int16_t* sk[kCellTerms];                                         \
  for (int k = 0; k < kCellTerms; ++k) qk[k] = q[k], sk[k] = s[k];       \
  for (int i = 0; i < n; ++i) {                                          \
    int32_t acc = 0;                                                     \
    for (int k = 0; k < kCellTerms; ++k) {                               \
      const int32_t d = qk[k] - int32_t(sk[k][i]);                       \
      acc += d * d;                                                      \
    }                                                                    \
    out[i] = acc;                                                        \
  }

using KeysFn = void (*)(const int16_t* const* s, const int32_t* q, int n, int32_t* __restrict out);

void keys_default(const int16_t* const* s, const int32_t* q, int n, int32_t* __restrict out) { IM_KEYS_BODY }

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx2"))) void keys_avx2(const int16_t* const* s, const int32_t* q, int n,
                                               int32_t* __restrict out) {
  IM_KEYS_BODY
}
__attribute__((target("avx512f,avx512bw"))) void keys_avx512(const int16_t* const* s, const int32_t* q, int n,
                                                             int32_t* __restrict out) {
  IM_KEYS_BODY
}
#endif
#undef IM_KEYS_BODY

KeysFn pick_keys() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512bw")) return keys_avx512;
  if (__builtin_cpu_supports("avx2")) return keys_avx2;
#endif
  return keys_default;
}

// Best so far, compared on (cost, image, row, col): the tie rule of method.md.
struct Best {
  uint32_t cost = UINT32_MAX;
  int32_t image = -1, row = -1, col = -1;
  bool offer(uint32_t c, int32_t i, int32_t r, int32_t cc) {
    const bool take = c < cost || (c == cost && (i < image || (i == image && (r < row || (r == row && cc < col)))));
    if (take) cost = c, image = i, row = r, col = cc;
    return take;
  }
};

}  // namespace

PrunedPatchSearch::PrunedPatchSearch(const MouthDbView& db) : db_(db) {
  if (db.width < kPatch || db.height < kPatch)
    throw std::invalid_argument("PrunedPatchSearch: image " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + " is smaller than one 6x6 patch");
  if (db.count < 0) throw std::invalid_argument("PrunedPatchSearch: negative image count");
  if (db.count > 0 && db.rgba == nullptr) throw std::invalid_argument("PrunedPatchSearch: no image data");
  grid_ = Grid::for_size(db.width, db.height);
  cells_x_ = grid_.cols + 1;
  cells_y_ = grid_.rows + 1;
  npad_ = (db.count + kLanePad - 1) / kLanePad * kLanePad;
  sums_.assign(size_t(cells_x_) * size_t(cells_y_) * 3 * size_t(npad_), 0);
  const int W = db.width;
  for (int i = 0; i < db.count; ++i) {
    const uint8_t* img = db.image(i);
    for (int cy = 0; cy < cells_y_; ++cy)
      for (int cx = 0; cx < cells_x_; ++cx) {
        int32_t s[3] = {0, 0, 0};
        for (int dy = 0; dy < kStride; ++dy) {
          const uint8_t* p = img + (size_t(kStride * cy + dy) * size_t(W) + size_t(kStride * cx)) * 4;
          for (int dx = 0; dx < kStride; ++dx, p += 4) s[0] += p[0], s[1] += p[1], s[2] += p[2];
        }
        const size_t base = (size_t(cy) * size_t(cells_x_) + size_t(cx)) * 3;
        for (int ch = 0; ch < 3; ++ch) sums_[(base + size_t(ch)) * size_t(npad_) + size_t(i)] = int16_t(s[ch]);
      }
  }
}

size_t PrunedPatchSearch::bound_bytes() const { return sums_.size() * sizeof(int16_t); }

std::vector<NnfEntry> PrunedPatchSearch::search(const uint8_t* query, const std::vector<PatchPos>& queries,
                                                const std::vector<NnfEntry>* guess, PrunedStats* stats) const {
  const Grid& g = grid_;
  const int W = db_.width, N = db_.count;
  if (N <= 0) throw std::invalid_argument("PrunedPatchSearch::search: the database has no images");
  if (queries.empty()) return {};
  if (query == nullptr) throw std::invalid_argument("PrunedPatchSearch::search: no query image");
  for (const PatchPos& qp : queries)
    if (qp.col < 0 || qp.col >= g.cols || qp.row < 0 || qp.row >= g.rows)
      throw std::invalid_argument("PrunedPatchSearch::search: query patch (" + std::to_string(qp.col) + ", " +
                                  std::to_string(qp.row) + ") is outside the " + std::to_string(g.cols) + "x" +
                                  std::to_string(g.rows) + " grid");
  static const KeysFn keys_fn = pick_keys();

  std::vector<NnfEntry> out(queries.size());
  // Index into `out` of the latest result at each grid position, -1 if none yet.
  std::vector<int32_t> found(size_t(g.cols) * size_t(g.rows), -1);
  std::vector<int32_t> keys(size_t(kWinSide * kWinSide) * size_t(npad_));
  std::vector<uint64_t> surv;
  surv.reserve(size_t(kWinSide * kWinSide) * size_t(N));
  uint64_t n_cand = 0, n_eval = 0;

  for (size_t n = 0; n < queries.size(); ++n) {
    const PatchPos qp = queries[n];
    const int r0 = std::max(0, qp.row - kRadius), r1 = std::min(g.rows - 1, qp.row + kRadius);
    const int c0 = std::max(0, qp.col - kRadius), c1 = std::min(g.cols - 1, qp.col + kRadius);
    const int nc = c1 - c0 + 1, npos = (r1 - r0 + 1) * nc;
    n_cand += uint64_t(npos) * uint64_t(N);

    // The query patch: its 108 values and its 12 cell sums.
    // qv keeps the RGBA layout (alpha masked out below) so that a patch row is
    // one straight loop of 24 values.
    int32_t qv[kPatch][kPatch * 4];
    int32_t qs[kCellTerms] = {};
    for (int dy = 0; dy < kPatch; ++dy) {
      const uint8_t* p = query + (size_t(kStride * qp.row + dy) * size_t(W) + size_t(kStride * qp.col)) * 4;
      for (int dx = 0; dx < kPatch; ++dx, p += 4) {
        for (int ch = 0; ch < 3; ++ch) {
          qv[dy][dx * 4 + ch] = p[ch];
          qs[((dy / kStride) * 2 + dx / kStride) * 3 + ch] += p[ch];
        }
        qv[dy][dx * 4 + 3] = 0;
      }
    }
    // Exact SSD against image i at grid patch (c, r); stops (returning some
    // value > limit) once a row's partial sum exceeds limit.
    auto ssd = [&](int i, int r, int c, uint32_t limit) {
      ++n_eval;
      const uint8_t* img = db_.image(i);
      uint32_t sum = 0;
      for (int dy = 0; dy < kPatch; ++dy) {
        const uint8_t* p = img + (size_t(kStride * r + dy) * size_t(W) + size_t(kStride * c)) * 4;
        const int32_t* qrow = qv[dy];
        uint32_t row = 0;
        for (int k = 0; k < kPatch * 4; ++k) {
          const int32_t d = qrow[k] - int32_t(p[k]);
          row += uint32_t(d * d) & ((k & 3) == 3 ? 0u : ~0u);  // alpha ignored
        }
        sum += row;
        if (sum > limit) return sum;
      }
      return sum;
    };
    auto valid = [&](int i, int r, int c) { return i >= 0 && i < N && r >= r0 && r <= r1 && c >= c0 && c <= c1; };

    // (1) Upper bound from guesses (each re-costed exactly).
    Best best;
    auto try_guess = [&](int i, int r, int c) {
      if (!valid(i, r, c)) return;
      best.offer(ssd(i, r, c, best.cost), i, r, c);
    };
    if (guess != nullptr && n < guess->size()) {
      const NnfEntry& e = (*guess)[n];
      try_guess(e.image, e.src_row, e.src_col);
    }
    if (qp.col > 0) {
      const int32_t k = found[size_t(qp.row) * size_t(g.cols) + size_t(qp.col - 1)];
      if (k >= 0) try_guess(out[size_t(k)].image, out[size_t(k)].src_row, out[size_t(k)].src_col + 1);
    }
    if (qp.row > 0) {
      const int32_t k = found[size_t(qp.row - 1) * size_t(g.cols) + size_t(qp.col)];
      if (k >= 0) try_guess(out[size_t(k)].image, out[size_t(k)].src_row + 1, out[size_t(k)].src_col);
    }
    for (int s = 0, last = -1; s < kSampleImages; ++s) {
      const int i = int(int64_t(s) * N / kSampleImages);
      if (i == last) continue;
      last = i;
      try_guess(i, qp.row, qp.col);
    }

    // (2) The cell bound of every candidate, vectorised over images.
    for (int r = r0, pos = 0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c, ++pos) {
        const int16_t* s[kCellTerms];
        for (int k = 0; k < 4; ++k) {
          const size_t cell = size_t(r + k / 2) * size_t(cells_x_) + size_t(c + k % 2);
          for (int ch = 0; ch < 3; ++ch) s[k * 3 + ch] = sums_.data() + (cell * 3 + size_t(ch)) * size_t(npad_);
        }
        keys_fn(s, qs, npad_, keys.data() + size_t(pos) * size_t(npad_));
      }
    // The candidate of the smallest key is often the match: cost it first so
    // that the survivors below are few.
    {
      int32_t kmin = INT32_MAX;
      int at = -1;
      for (int pos = 0; pos < npos; ++pos) {
        const int32_t* kp = keys.data() + size_t(pos) * size_t(npad_);
        int32_t m = INT32_MAX;
        for (int i = 0; i < N; ++i) m = std::min(m, kp[i]);
        if (m < kmin) {
          kmin = m;
          at = pos;
        }
      }
      const int32_t* kp = keys.data() + size_t(at) * size_t(npad_);
      const int i = int(std::find(kp, kp + N, kmin) - kp);
      const int r = r0 + at / nc, c = c0 + at % nc;
      if (int64_t(kmin) <= 9 * int64_t(best.cost) && !(i == best.image && r == best.row && c == best.col))
        best.offer(ssd(i, r, c, best.cost), i, r, c);
    }
    // Survivors: key <= 9 * best, packed as key << 32 | image << 5 | position.
    surv.clear();
    const int64_t limit = 9 * int64_t(best.cost);
    for (int pos = 0; pos < npos; ++pos) {
      const int32_t* kp = keys.data() + size_t(pos) * size_t(npad_);
      for (int i = 0; i < N; ++i)
        if (int64_t(kp[i]) <= limit) surv.push_back(uint64_t(uint32_t(kp[i])) << 32 | uint64_t(i) << 5 | uint64_t(pos));
    }

    // (3) Best-first exact evaluation.
    // Sorting pays only when the bound leaves few (unstructured data leaves
    // nearly all): then the survivors are costed in tie order instead.
    const bool sorted = surv.size() * 8 <= size_t(npos) * size_t(N);
    if (sorted) std::sort(surv.begin(), surv.end());
    for (const uint64_t v : surv) {
      if (int64_t(v >> 32) > 9 * int64_t(best.cost)) {
        if (sorted) break;
        continue;
      }
      const int i = int((v >> 5) & ((uint64_t(1) << 27) - 1)), pos = int(v & 31);
      const int r = r0 + pos / nc, c = c0 + pos % nc;
      if (i == best.image && r == best.row && c == best.col) continue;  // a guess already costed
      best.offer(ssd(i, r, c, best.cost), i, r, c);
    }

    out[n] = NnfEntry{qp.col, qp.row, best.image, best.col, best.row, best.cost};
    found[size_t(qp.row) * size_t(g.cols) + size_t(qp.col)] = int32_t(n);
  }
  if (stats != nullptr) {
    stats->candidates += n_cand;
    stats->evaluated += n_eval;
  }
  return out;
}

}  // namespace im
