// The pruned search's bound table (patch_bounds.h).
#include "detail/patch_bounds.h"

#include "core/parallel.h"

#include <algorithm>
#include <stdexcept>

namespace im {

namespace {

void check_size(int width, int height, int count) {
  if (width < kPatch || height < kPatch)
    throw std::invalid_argument("patch bounds: image " + std::to_string(width) + "x" + std::to_string(height) +
                                " is smaller than one 6x6 patch");
  if (count < 0) throw std::invalid_argument("patch bounds: negative image count");
  if (count > kPatchBoundsMaxImages)
    throw std::invalid_argument("patch bounds: " + std::to_string(count) + " images; at most " +
                                std::to_string(kPatchBoundsMaxImages) + " are supported");
}

void check_db(const MouthDbView& db) {
  if (db.width < kPatch || db.height < kPatch)
    throw std::invalid_argument("patch bounds: image " + std::to_string(db.width) + "x" + std::to_string(db.height) +
                                " is smaller than one 6x6 patch");
  if (db.count < 0) throw std::invalid_argument("patch bounds: negative image count");
  if (db.count > kPatchBoundsMaxImages)
    throw std::invalid_argument("patch bounds: " + std::to_string(db.count) + " images; at most " +
                                std::to_string(kPatchBoundsMaxImages) + " are supported");
  if (db.count > 0 && db.rgba == nullptr) throw std::invalid_argument("patch bounds: no image data");
}

bool entry_less(const PatchBoundEntry& a, const PatchBoundEntry& b) {
  return a.t != b.t ? a.t < b.t : a.image < b.image;
}

// The 3x3 cell sums of one image: [cy][cx][ch] (at most 9 * 255: int16).
void cell_sums(const uint8_t* img, int width, int cells_x, int cells_y, int16_t* out) {
  for (int cy = 0; cy < cells_y; ++cy)
    for (int cx = 0; cx < cells_x; ++cx) {
      int32_t s[3] = {0, 0, 0};
      for (int dy = 0; dy < kStride; ++dy) {
        const uint8_t* p = img + (size_t(kStride * cy + dy) * size_t(width) + size_t(kStride * cx)) * 4;
        for (int dx = 0; dx < kStride; ++dx, p += 4) s[0] += p[0], s[1] += p[1], s[2] += p[2];
      }
      int16_t* o = out + (size_t(cy) * size_t(cells_x) + size_t(cx)) * 3;
      o[0] = int16_t(s[0]), o[1] = int16_t(s[1]), o[2] = int16_t(s[2]);
    }
}

}  // namespace

size_t PatchBounds::order_bytes_for(int width, int height, int count) {
  const Grid g = Grid::for_size(width, height);
  return size_t(g.cols) * size_t(g.rows) * size_t(std::max(0, count)) * sizeof(PatchBoundEntry);
}

size_t PatchBounds::cell_bytes_for(int width, int height, int count) {
  const Grid g = Grid::for_size(width, height);
  return size_t(g.cols + 1) * size_t(g.rows + 1) * size_t(std::max(0, count)) * sizeof(uint32_t);
}

PatchBounds PatchBounds::compute(const MouthDbView& db, int threads) {
  check_db(db);
  PatchBoundsBuilder builder(db.width, db.height, db.count, threads);
  builder.add(0, db);
  return builder.finish();
}

PatchBoundsBuilder::PatchBoundsBuilder(int width, int height, int count, int threads) : threads_(threads) {
  check_size(width, height, count);
  b_.grid_ = Grid::for_size(width, height);
  b_.count_ = count;
  const size_t ob = PatchBounds::order_bytes_for(width, height, count);
  b_.own_.resize(ob + PatchBounds::cell_bytes_for(width, height, count));
  b_.order_ = reinterpret_cast<const PatchBoundEntry*>(b_.own_.data());
  b_.cells_ = reinterpret_cast<const uint32_t*>(b_.own_.data() + ob);
  totals_.resize(size_t(b_.grid_.cols + 1) * size_t(b_.grid_.rows + 1) * size_t(count));
  seen_.assign(size_t(count), 0);
}

void PatchBoundsBuilder::add(int first, const MouthDbView& images) {
  const Grid& g = b_.grid_;
  const int N = b_.count_, cx = g.cols + 1, cy = g.rows + 1;
  if (images.width != g.width || images.height != g.height || first < 0 || images.count < 0 ||
      first + images.count > N || (images.count > 0 && images.rgba == nullptr))
    throw std::invalid_argument("patch bounds: images out of range or of another size");
  auto* cells = reinterpret_cast<uint32_t*>(b_.own_.data() + PatchBounds::order_bytes_for(g.width, g.height, N));
  // Packed cell sums and exact totals, [cell][image], image by image.
  parallel_for(images.count, threads_, [&](int k) {
    const int i = first + k;
    std::vector<int16_t> mine(size_t(cx) * size_t(cy) * 3);
    cell_sums(images.image(k), g.width, cx, cy, mine.data());
    for (size_t c = 0; c < size_t(cx) * size_t(cy); ++c) {
      const uint32_t sr = uint32_t(mine[c * 3]), sg = uint32_t(mine[c * 3 + 1]), sb = uint32_t(mine[c * 3 + 2]);
      cells[c * size_t(N) + size_t(i)] = (sr >> 2) | (sg >> 2) << 10 | (sb >> 2) << 20;
      totals_[c * size_t(N) + size_t(i)] = uint16_t(sr + sg + sb);
    }
    seen_[size_t(i)] = 1;
  });
}

PatchBounds PatchBoundsBuilder::finish() {
  const Grid& g = b_.grid_;
  const int N = b_.count_, cx = g.cols + 1;
  if (std::find(seen_.begin(), seen_.end(), uint8_t(0)) != seen_.end())
    throw std::invalid_argument("patch bounds: not every image was added");
  auto* order = reinterpret_cast<PatchBoundEntry*>(b_.own_.data());
  parallel_for(g.rows, threads_, [&](int r) {
    std::vector<int32_t> t(static_cast<size_t>(N));
    for (int c = 0; c < g.cols; ++c) {
      std::fill(t.begin(), t.end(), 0);
      for (int k = 0; k < 4; ++k) {
        const uint16_t* s = totals_.data() + (size_t(r + k / 2) * size_t(cx) + size_t(c + k % 2)) * size_t(N);
        for (int i = 0; i < N; ++i) t[size_t(i)] += s[i];
      }
      PatchBoundEntry* e = order + (size_t(r) * size_t(g.cols) + size_t(c)) * size_t(N);
      for (int i = 0; i < N; ++i) e[i] = PatchBoundEntry{uint16_t(t[size_t(i)]), uint16_t(i)};
      std::sort(e, e + N, entry_less);
    }
  });
  totals_ = {};
  return std::move(b_);
}

PatchBounds patch_bounds_of(const MouthDb& db, int threads) {
  if (db.bounds != nullptr && db.bounds_version == kPatchBoundsVersion &&
      db.bounds_bytes == PatchBounds::bytes_for(db.width, db.height, db.count()))
    return PatchBounds::wrap(db.width, db.height, db.count(), db.bounds, db.mapping);
  if (db.data() == nullptr && db.count() > 0)
    throw std::invalid_argument("patch bounds: " + db.dir.string() +
                                ": no images in memory and no usable bound tables in the pack");
  return PatchBounds::compute(view(db), threads);
}

PatchBounds PatchBounds::wrap(int width, int height, int count, const void* blob, std::shared_ptr<const void> keep) {
  if (width < kPatch || height < kPatch || count < 0 || count > kPatchBoundsMaxImages || (count > 0 && !blob))
    throw std::invalid_argument("patch bounds: cannot wrap a table of " + std::to_string(count) + " images of " +
                                std::to_string(width) + "x" + std::to_string(height));
  PatchBounds b;
  b.grid_ = Grid::for_size(width, height);
  b.count_ = count;
  b.order_ = static_cast<const PatchBoundEntry*>(blob);
  b.cells_ = reinterpret_cast<const uint32_t*>(static_cast<const uint8_t*>(blob) + order_bytes_for(width, height, count));
  b.keep_ = std::move(keep);
  return b;
}

PatchBounds PatchBounds::clone() const {
  PatchBounds b;
  b.grid_ = grid_;
  b.count_ = count_;
  const uint8_t* src = static_cast<const uint8_t*>(blob());
  b.own_.assign(src, src + bytes());
  b.order_ = reinterpret_cast<const PatchBoundEntry*>(b.own_.data());
  b.cells_ = reinterpret_cast<const uint32_t*>(b.own_.data() + order_bytes_for(grid_.width, grid_.height, count_));
  return b;
}

std::string PatchBounds::verify(const MouthDbView& db) const {
  if (db.width != grid_.width || db.height != grid_.height || db.count != count_)
    return "the table is for " + std::to_string(count_) + " images of " + std::to_string(grid_.width) + "x" +
           std::to_string(grid_.height) + ", the database has " + std::to_string(db.count) + " of " +
           std::to_string(db.width) + "x" + std::to_string(db.height);
  const PatchBounds want = compute(db);
  for (int r = 0; r < grid_.rows; ++r)
    for (int c = 0; c < grid_.cols; ++c)
      for (int k = 0; k < count_; ++k) {
        const PatchBoundEntry a = at(c, r)[k], w = want.at(c, r)[k];
        if (a.t != w.t || a.image != w.image)
          return "order table: position (" + std::to_string(c) + ", " + std::to_string(r) + ") entry " +
                 std::to_string(k) + " is (t " + std::to_string(a.t) + ", image " + std::to_string(a.image) +
                 "), want (t " + std::to_string(w.t) + ", image " + std::to_string(w.image) + ")";
      }
  const size_t n = cell_bytes_for(db.width, db.height, count_) / sizeof(uint32_t);
  for (size_t k = 0; k < n; ++k)
    if (cells_[k] != want.cells_[k])
      return "cell table: value " + std::to_string(k) + " is " + std::to_string(cells_[k]) + ", want " +
             std::to_string(want.cells_[k]);
  return {};
}

}  // namespace im
