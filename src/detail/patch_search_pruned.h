// Exact patch search by successive elimination (issue 12; docs/detail.md,
// "Pruned search"). Same result as patch_search_naive / CpuPatchSearch entry
// for entry (image, src position and cost, ties included: lowest image, then
// row, then col), whatever the guesses hold.
//
// The bounds (detail/patch_bounds.h): for a query patch q of total Tq and
// cell sums Q(k, ch), and a candidate d of total T and cell sums C(k, ch),
//   (Tq - T)^2 <= 108 SSD   and   key = sum_k,ch (Q(k, ch) - C(k, ch))^2 <= 9 SSD
// (Cauchy-Schwarz over the 108 and over each cell's 9 values). All integer.
// A candidate is skipped when it provably cannot win on (cost, image, row,
// col): 9 best < key (so SSD > best), or 9 best == key and (image, row, col)
// comes after the best's (SSD >= best: at most a tie, which the best wins).
// Otherwise its exact SSD is computed, stopping once a row's partial sum
// exceeds best. Every costed candidate is compared on (cost, image, row,
// col), so the order of evaluation cannot change the answer.
//
// One query. (1) An upper bound: the exact cost of a few guesses, each
// checked to be a real candidate (image in [0, N), src in the query's 5 x 5
// window and inside the grid) and re-costed (a guess's cost field is never
// trusted): from the `previous` field (e.g. the previous frame's), the
// match at the same grid patch and those of its 4 neighbours shifted by one
// patch toward it (as PatchMatch propagates); then image 0 at this patch.
// (2) The window: per grid position of the 25, the entries with
// (Tq - T)^2 <= 108 best (two binary searches; the sum stops once over the
// limit). If they are more than `dense_fraction` of the query's candidates
// the bounds cannot pay, and the query goes to the brute-force
// CpuPatchSearch (unstructured data). Otherwise the co-located patch of
// images s N / 8 (s = 1..7) is costed too. (3) Then, position by position in row-major
// order, the sorted entries are walked outward from Tq, always taking the
// nearer side, until (Tq - T)^2 > 108 best; each entry's cell key decides
// whether its exact SSD is computed. The Vulkan kernel
// (shaders/patch_prune.comp) runs the same steps in the same order, so its
// counts equal these.
//
// Threads: the queries are cut into chunks of one grid row each, handed out
// by an atomic counter; results and stats do not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "detail/grid.h"
#include "detail/patch_bounds.h"
#include "mouthdb/mouth_db.h"

namespace im {

class CpuPatchSearch;

struct PrunedStats {
  uint64_t candidates = 0;  // (query, image, position) triples the exact search compares
  uint64_t evaluated = 0;   // exact SSDs started (guesses and brute-forced queries included)
  uint64_t scanned = 0;     // window entries whose cell key was formed
  uint64_t dense_queries = 0;  // queries handed to the brute-force search
  uint64_t queries = 0;
  double fraction() const { return candidates ? double(evaluated) / double(candidates) : 0.0; }
  PrunedStats& operator+=(const PrunedStats& o) {
    candidates += o.candidates, evaluated += o.evaluated, scanned += o.scanned, dense_queries += o.dense_queries, queries += o.queries;
    return *this;
  }
};

struct PrunedOptions {
  int threads = 0;               // <= 0: all hardware threads
  // A query whose T window holds more than this fraction of its candidates
  // (rounded to 1/1024ths), or more than PS_PRUNE_MAX_WINDOW entries, is
  // brute-forced. 1 or more: never (every query is walked, no brute-force
  // search is built).
  double dense_fraction = 0.02;
};

class PrunedPatchSearch {
 public:
  // Computes the bound table (or takes `bounds`, e.g. mapped from a pack;
  // it must be the table of `db`) and re-lays the database for the
  // brute-force fallback. The database pixels are read in place by the exact
  // costs: the view's memory must outlive the search. Throws
  // std::invalid_argument for an image smaller than one patch, a negative
  // count, or missing pixels.
  explicit PrunedPatchSearch(const MouthDbView& db, PrunedOptions opt = {});
  PrunedPatchSearch(const MouthDbView& db, PatchBounds bounds, PrunedOptions opt = {});
  ~PrunedPatchSearch();
  PrunedPatchSearch(PrunedPatchSearch&&) noexcept;
  PrunedPatchSearch& operator=(PrunedPatchSearch&&) noexcept;

  // `query`: RGBA8, the database's width x height. `previous`, if given, is
  // a nearest-neighbour field (any order, any content: e.g. the previous
  // frame's); its entry at a query's (col, row) seeds that query's bound.
  // `stats`, if given, is added to.
  std::vector<NnfEntry> search(const uint8_t* query, const std::vector<PatchPos>& queries,
                               const std::vector<NnfEntry>* previous = nullptr, PrunedStats* stats = nullptr) const;

  // Brute force over all `queries` (the fallback's CpuPatchSearch; the
  // same answer): for frames a SearchPolicy sends to brute force. Needs
  // dense_fraction < 1 (std::logic_error otherwise).
  std::vector<NnfEntry> search_exhaustive(const uint8_t* query, const std::vector<PatchPos>& queries) const;

  const PatchBounds& bounds() const { return bounds_; }
  // Bytes of the bound table.
  size_t bound_bytes() const { return bounds_.bytes(); }

 private:
  MouthDbView db_;
  PrunedOptions opt_;
  PatchBounds bounds_;
  std::unique_ptr<CpuPatchSearch> dense_;
};

}  // namespace im
