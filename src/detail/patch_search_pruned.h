// Exact patch search by successive elimination (groundwork for issue 12).
// Same result as patch_search_naive / CpuPatchSearch entry for entry (image,
// src position and cost, ties included: lowest image, then row, then col).
//
// The bound. The grid stride is 3 and a patch is 6 x 6, so patch (col, row)
// is exactly the four 3 x 3 "cells" (col .. col + 1, row .. row + 1). For a
// query patch q and a candidate patch d, per cell k (4) and channel ch (R, G,
// B), let D(k, ch) = (sum of q's 9 values) - (sum of d's 9 values), an integer.
// By Cauchy-Schwarz, D(k, ch)^2 <= 9 * (sum of the 9 squared differences), so
//   key = sum over k, ch of D(k, ch)^2  <=  9 * SSD(q, d).
// (The coarse bound of the whole patch, sum over ch of (sum_k D(k, ch))^2 / 36,
// is never larger than key / 9, again by Cauchy-Schwarz, so only the quarter
// bound is used.) Everything is integer: D fits int16 (|D| <= 2,295), key <=
// 12 * 2,295^2 < 2^26, and the test "the candidate cannot win" is
//   key > 9 * best_cost           (strict: key == 9 * best is evaluated),
// with best_cost <= 7,022,700, so 9 * best_cost < 2^26 as well. A skipped
// candidate has SSD >= key / 9 > best_cost >= the final minimum: it can be
// neither the minimum nor tie with it.
//
// The search of one query. (1) An upper bound: the exact cost of a few guesses,
// each checked to be a real candidate (image in [0, N), src in the query's 5x5
// window and inside the grid) and re-costed (a guess's own cost field is never
// trusted): `guess[n]` if given, the matches already found in this call for
// the left and the upper neighbour query shifted by one patch, and the
// co-located patch of 8 images spread over the database. (2) key of every
// candidate (vectorised over images, from the table below); the candidate of
// the smallest key is costed next (it is often the match), then those with
// key > 9 * best are dropped. (3) The survivors, sorted by key when they are
// at most 1/8 of the candidates, are evaluated best-first: the scan stops at
// the first key > 9 * best (all later ones are larger). When more survive
// (unstructured data, where the bound is weak) they are costed unsorted, in
// (image, row, col) order, each skipped if key > 9 * the current best. The
// exact SSD stops as soon as a partial sum (per patch row) exceeds best. Every
// evaluated candidate is compared on (cost, image, row, col), so the order of
// evaluation does not matter for the tie rule.
//
// Memory (bound_bytes): the cell sums, int16, [cell][channel][image], with
// the image count padded to a multiple of 16:
//   (cols + 1) * (rows + 1) * 3 * 2 * N_pad bytes = 32,160 bytes per image at
//   241 x 201 (80 x 67 cells): 71.2 MB at N = 2,213 (N_pad = 2,224: 71.5 MB),
//   0.17 of the RGBA database (428.8 MB).
// The database pixels themselves are NOT copied: the view's memory must
// outlive the PrunedPatchSearch (the exact costs read it).
//
// Single-threaded; search() is const and may be called from several threads.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

namespace im {

struct PrunedStats {
  uint64_t candidates = 0;  // (query, image, position) triples the exact search compares
  uint64_t evaluated = 0;   // exact SSDs started (guesses included; early-terminated ones count)
};

class PrunedPatchSearch {
 public:
  // Computes the cell sums once. Throws std::invalid_argument for an image
  // smaller than one patch, a negative count, or missing pixels.
  explicit PrunedPatchSearch(const MouthDbView& db);

  // `query`: RGBA8, the database's width x height. `guess`, if given, is read
  // as guess->at(n) for queries[n] where n < guess->size(); any content is
  // allowed (it only seeds the bound). `stats`, if given, is added to.
  std::vector<NnfEntry> search(const uint8_t* query, const std::vector<PatchPos>& queries,
                               const std::vector<NnfEntry>* guess = nullptr, PrunedStats* stats = nullptr) const;

  // Bytes of the precomputed bound table.
  size_t bound_bytes() const;

 private:
  MouthDbView db_;
  Grid grid_;
  int cells_x_ = 0, cells_y_ = 0;
  int npad_ = 0;              // count rounded up to a multiple of 16
  std::vector<int16_t> sums_;  // [(cy * cells_x + cx) * 3 + ch][npad]
};

}  // namespace im
