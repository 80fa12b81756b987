// Exact patch search by successive elimination; the bounds, their exactness
// and the scan order are described in patch_search_pruned.h.
#include "detail/patch_search_pruned.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel.h"
#include "detail/patch_search.h"
#include "patch_search_config.h"  // PS_PRUNE_MAX_WINDOW: the same rule as the Vulkan kernel

namespace im {

namespace {

constexpr int kSampleImages = 8;  // co-located guesses spread over the database

// Best so far, compared on (cost, image, row, col): the tie rule of method.md.
struct Best {
  uint32_t cost = UINT32_MAX;
  int32_t image = -1, row = -1, col = -1;
  bool before(int32_t i, int32_t r, int32_t c) const {  // (i, r, c) precedes the best's index
    return i < image || (i == image && (r < row || (r == row && c < col)));
  }
  void offer(uint32_t cst, int32_t i, int32_t r, int32_t c) {
    if (cst < cost || (cst == cost && before(i, r, c))) cost = cst, image = i, row = r, col = c;
  }
};

// One query patch: 6 rows of 24 bytes (RGBA, alpha zeroed) and its sums.
struct QueryPatch {
  alignas(32) uint8_t px[kPatch][kPatch * 4];
  int32_t cell[12];  // [k * 3 + ch]: cell k = (dx / 3) + 2 (dy / 3)
  int32_t t;
};

// Largest h with h * h <= v.
int64_t isqrt(uint64_t v) {
  uint64_t h = uint64_t(std::sqrt(double(v)));
  while (h * h > v) --h;
  while ((h + 1) * (h + 1) <= v) ++h;
  return int64_t(h);
}

// Exact SSD of the query patch against the database patch at `p` (its top
// left pixel, rows `pitch` bytes apart); stops (returning some value >
// limit) once a row's partial sum exceeds limit.
inline uint32_t ssd(const QueryPatch& q, const uint8_t* p, size_t pitch, uint32_t limit) {
  uint32_t sum = 0;
  for (int dy = 0; dy < kPatch; ++dy, p += pitch) {
    const uint8_t* qr = q.px[dy];
    uint32_t row = 0;
    for (int k = 0; k < kPatch * 4; ++k) {
      const int32_t d = int32_t(qr[k]) - int32_t((k & 3) == 3 ? qr[k] : p[k]);  // alpha ignored
      row += uint32_t(d * d);
    }
    sum += row;
    if (sum > limit) return sum;
  }
  return sum;
}

inline void prefetch_patch(const uint8_t* p, size_t pitch) {
  for (int dy = 0; dy < kPatch; ++dy, p += pitch) {
    __builtin_prefetch(p);
    __builtin_prefetch(p + kPatch * 4 - 1);  // a row of 24 bytes may cross a cache line
  }
}

constexpr int kBatch = 16;  // candidates listed before they are costed
struct Pending {
  int32_t i;
  int64_t dt2, key;
};

}  // namespace

PrunedPatchSearch::PrunedPatchSearch(const MouthDbView& db, PrunedOptions opt)
    : PrunedPatchSearch(db, PatchBounds::compute(db, opt.threads), opt) {}

PrunedPatchSearch::PrunedPatchSearch(const MouthDbView& db, PatchBounds bounds, PrunedOptions opt)
    : db_(db), opt_(opt), bounds_(std::move(bounds)) {
  if (db.width < kPatch || db.height < kPatch)
    throw std::invalid_argument("PrunedPatchSearch: image " + std::to_string(db.width) + "x" +
                                std::to_string(db.height) + " is smaller than one 6x6 patch");
  if (db.count < 0) throw std::invalid_argument("PrunedPatchSearch: negative image count");
  if (db.count > 0 && db.rgba == nullptr) throw std::invalid_argument("PrunedPatchSearch: no image data");
  if (bounds_.count() != db.count || bounds_.grid().width != db.width || bounds_.grid().height != db.height)
    throw std::invalid_argument("PrunedPatchSearch: the bound table is not the database's");
  if (opt_.dense_fraction < 1.0 && db.count > 0) dense_ = std::make_unique<CpuPatchSearch>(db, opt.threads);
}

PrunedPatchSearch::~PrunedPatchSearch() = default;

std::vector<NnfEntry> PrunedPatchSearch::search_exhaustive(const uint8_t* query,
                                                           const std::vector<PatchPos>& queries) const {
  if (!dense_) throw std::logic_error("PrunedPatchSearch::search_exhaustive: built without the brute-force search");
  return dense_->search(query, queries);
}
PrunedPatchSearch::PrunedPatchSearch(PrunedPatchSearch&&) noexcept = default;
PrunedPatchSearch& PrunedPatchSearch::operator=(PrunedPatchSearch&&) noexcept = default;

std::vector<NnfEntry> PrunedPatchSearch::search(const uint8_t* query, const std::vector<PatchPos>& queries,
                                                const std::vector<NnfEntry>* previous, PrunedStats* stats) const {
  const Grid& g = bounds_.grid();
  const int W = db_.width, N = db_.count;
  if (N <= 0) throw std::invalid_argument("PrunedPatchSearch::search: the database has no images");
  if (queries.empty()) return {};
  if (query == nullptr) throw std::invalid_argument("PrunedPatchSearch::search: no query image");
  for (const PatchPos& qp : queries)
    if (qp.col < 0 || qp.col >= g.cols || qp.row < 0 || qp.row >= g.rows)
      throw std::invalid_argument("PrunedPatchSearch::search: query patch (" + std::to_string(qp.col) + ", " +
                                  std::to_string(qp.row) + ") is outside the " + std::to_string(g.cols) + "x" +
                                  std::to_string(g.rows) + " grid");
  const size_t pitch = size_t(W) * 4;
  // The dense rule in integers, as the Vulkan kernel has it.
  const uint64_t dense_q10 = uint64_t(std::clamp(opt_.dense_fraction, 0.0, 1.0) * 1024.0 + 0.5);

  // The previous field by grid position.
  std::vector<int32_t> prev_at;
  if (previous != nullptr && !previous->empty()) {
    prev_at.assign(size_t(g.cols) * size_t(g.rows), -1);
    for (size_t k = 0; k < previous->size(); ++k) {
      const NnfEntry& e = (*previous)[k];
      if (e.col >= 0 && e.col < g.cols && e.row >= 0 && e.row < g.rows)
        prev_at[size_t(e.row) * size_t(g.cols) + size_t(e.col)] = int32_t(k);
    }
  }

  // Chunks: runs of queries on one grid row (any query order is accepted;
  // a chunk is cut wherever the row changes).
  std::vector<size_t> chunk_start{0};
  for (size_t n = 1; n < queries.size(); ++n)
    if (queries[n].row != queries[n - 1].row) chunk_start.push_back(n);
  chunk_start.push_back(queries.size());
  const int chunks = int(chunk_start.size()) - 1;

  std::vector<NnfEntry> out(queries.size());
  std::vector<uint8_t> is_dense(queries.size(), 0);
  std::vector<PrunedStats> chunk_stats(static_cast<size_t>(chunks));

  auto run_chunk = [&](int ck) {
    PrunedStats st;
    Pending batch[kBatch];
    for (size_t n = chunk_start[size_t(ck)]; n < chunk_start[size_t(ck) + 1]; ++n) {
      const PatchPos qp = queries[n];
      const int r0 = std::max(0, qp.row - kRadius), r1 = std::min(g.rows - 1, qp.row + kRadius);
      const int c0 = std::max(0, qp.col - kRadius), c1 = std::min(g.cols - 1, qp.col + kRadius);
      const uint64_t cands = uint64_t((r1 - r0 + 1) * (c1 - c0 + 1)) * uint64_t(N);
      st.candidates += cands;
      ++st.queries;

      QueryPatch q;
      std::fill(std::begin(q.cell), std::end(q.cell), 0);
      for (int dy = 0; dy < kPatch; ++dy) {
        const uint8_t* p = query + (size_t(kStride * qp.row + dy) * size_t(W) + size_t(kStride * qp.col)) * 4;
        std::memcpy(q.px[dy], p, kPatch * 4);
        for (int dx = 0; dx < kPatch; ++dx) {
          for (int ch = 0; ch < 3; ++ch) q.cell[(dx / kStride + 2 * (dy / kStride)) * 3 + ch] += p[dx * 4 + ch];
          q.px[dy][dx * 4 + 3] = 0;
        }
      }
      q.t = 0;
      for (int k = 0; k < 12; ++k) q.t += q.cell[k];
      auto patch_at = [&](int i, int r, int c) {
        return db_.image(i) + (size_t(kStride * r) * size_t(W) + size_t(kStride * c)) * 4;
      };

      // (1) Upper bound from guesses (each re-costed exactly). The valid ones
      // are listed and their rows prefetched first: each is in another image,
      // so each would otherwise wait on memory in turn.
      Best best;
      struct Guess {
        int32_t i, r, c;
      };
      Guess guesses[5 + kSampleImages];
      int n_guesses = 0;
      auto try_guess = [&](int64_t i, int64_t r, int64_t c) {
        if (i < 0 || i >= N || r < r0 || r > r1 || c < c0 || c > c1) return;
        guesses[n_guesses++] = Guess{int32_t(i), int32_t(r), int32_t(c)};
        prefetch_patch(patch_at(int(i), int(r), int(c)), pitch);
      };
      if (!prev_at.empty()) {
        // The previous field at this patch, then at its 4 neighbours shifted by one patch.
        static constexpr int kNb[5][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}};
        for (const auto& nb : kNb) {
          const int pc = qp.col + nb[0], pr = qp.row + nb[1];
          if (pc < 0 || pc >= g.cols || pr < 0 || pr >= g.rows) continue;
          const int32_t k = prev_at[size_t(pr) * size_t(g.cols) + size_t(pc)];
          if (k < 0) continue;
          const NnfEntry& e = (*previous)[size_t(k)];
          try_guess(e.image, int64_t(e.src_row) - nb[1], int64_t(e.src_col) - nb[0]);
        }
      }
      try_guess(0, qp.row, qp.col);  // sample 0: image 0 here (always a candidate)
      int costed = 0;
      auto cost_guesses = [&] {
        for (; costed < n_guesses; ++costed) {
          const Guess& e = guesses[costed];
          if (e.i == best.image && e.r == best.row && e.c == best.col) continue;
          ++st.evaluated;
          best.offer(ssd(q, patch_at(e.i, e.r, e.c), pitch, best.cost), e.i, e.r, e.c);
        }
      };
      cost_guesses();

      // (2) The window of each position: (Tq - T)^2 <= 108 best.
      auto by_t = [](const PatchBoundEntry& e, int32_t v) { return int32_t(e.t) < v; };
      {
        const int64_t h = isqrt(108 * uint64_t(best.cost));
        uint64_t in_window = 0;
        // The sum stops once it is over the limit (the same decision, fewer
        // binary searches where the window is wide).
        auto over = [&] { return in_window * 1024 > cands * dense_q10 || in_window > PS_PRUNE_MAX_WINDOW; };
        for (int r = r0; r <= r1 && !(dense_ && over()); ++r)
          for (int c = c0; c <= c1 && !(dense_ && over()); ++c) {
            const PatchBoundEntry* e = bounds_.at(c, r);
            const PatchBoundEntry* lo = std::lower_bound(e, e + N, int32_t(std::max<int64_t>(0, q.t - h)), by_t);
            const PatchBoundEntry* hi = std::lower_bound(lo, e + N, int32_t(std::min<int64_t>(65536, q.t + h + 1)), by_t);
            in_window += uint64_t(hi - lo);
          }
        if (dense_ && over()) {
          is_dense[n] = 1;
          ++st.dense_queries;
          st.evaluated += cands;
          continue;
        }
      }
      // The other 7 samples, only for a query that will be walked.
      for (int s = 1, last = 0; s < kSampleImages; ++s) {
        const int i = int(int64_t(s) * N / kSampleImages);
        if (i == last) continue;
        last = i;
        try_guess(i, qp.row, qp.col);
      }
      cost_guesses();

      // (3) Walk each position's entries outward from Tq, nearer side first;
      // the cell key of each, then the exact cost of those it cannot rule out.
      for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c) {
          const PatchBoundEntry* e = bounds_.at(c, r);
          const uint32_t* cs[4];
          for (int k = 0; k < 4; ++k) cs[k] = bounds_.cell(c + k % 2, r + k / 2);
          const PatchBoundEntry* mid = std::lower_bound(e, e + N, q.t, by_t);
          int64_t L = int64_t(mid - e) - 1, R = int64_t(mid - e);
          // The walk in batches: the entries the keys cannot rule out (against
          // the best as it stands) are listed and their rows prefetched, then
          // costed in the walk's order, each re-checked against the best as
          // it then is. So exactly the candidates of the one-by-one walk are
          // costed (what the Vulkan kernel does); only the keys formed differ.
          for (bool more = true; more;) {
            int nb = 0;
            while (nb < kBatch) {
              const int64_t dl = L >= 0 ? int64_t(q.t) - e[L].t : INT64_MAX;
              const int64_t dr = R < N ? int64_t(e[R].t) - q.t : INT64_MAX;
              const bool left = dl <= dr;
              const int64_t d = left ? dl : dr;
              if (d == INT64_MAX || d * d > 108 * int64_t(best.cost)) {
                more = false;
                break;
              }
              const int32_t i = (left ? e[L--] : e[R++]).image;
              ++st.scanned;
              int64_t key = 0;
              for (int k = 0; k < 4; ++k) {
                const uint32_t w = cs[k][i];
                for (int ch = 0; ch < 3; ++ch) {
                  const int64_t gk = PatchBounds::gap(q.cell[k * 3 + ch], (w >> (10 * ch)) & 0x3ffu);
                  key += gk * gk;
                }
              }
              const int64_t lim = 9 * int64_t(best.cost);
              if (key > lim || (key == lim && !best.before(i, r, c))) continue;
              batch[nb++] = Pending{i, d * d, key};
              prefetch_patch(patch_at(i, r, c), pitch);
            }
            for (int k = 0; k < nb; ++k) {
              const Pending& x = batch[k];
              const int64_t cost = int64_t(best.cost), lim = 9 * cost;
              if (x.dt2 > 108 * cost || x.key > lim || (x.key == lim && !best.before(x.i, r, c))) continue;
              if (x.i == best.image && r == best.row && c == best.col) continue;  // a guess already costed
              ++st.evaluated;
              best.offer(ssd(q, patch_at(x.i, r, c), pitch, best.cost), x.i, r, c);
            }
          }
        }
      out[n] = NnfEntry{qp.col, qp.row, best.image, best.col, best.row, best.cost};
    }
    chunk_stats[size_t(ck)] = st;
  };

  parallel_for(chunks, opt_.threads, run_chunk);

  // The dense queries, brute force.
  std::vector<PatchPos> dq;
  std::vector<size_t> dn;
  for (size_t n = 0; n < queries.size(); ++n)
    if (is_dense[n]) dq.push_back(queries[n]), dn.push_back(n);
  if (!dq.empty()) {
    const std::vector<NnfEntry> d = dense_->search(query, dq);
    for (size_t k = 0; k < d.size(); ++k) out[dn[k]] = d[k];
  }
  if (stats != nullptr)
    for (const PrunedStats& s : chunk_stats) *stats += s;
  return out;
}

}  // namespace im
