#include "pipeline/frame_chain.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "composite/mouth_warp.h"
#include "composite/mouth_warp_check.h"
#include "composite/mouth_warp_vk.h"
#include "detail/grid.h"
#include "detail/patch_bounds.h"
#include "pack/pack.h"
#include "detail/patch_search_vk.h"
#include "detail/poisson.h"
#include "detail/poisson_vk.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im::pipeline {

struct FrameChain::Impl {
  vk::Context& ctx;
  int W, H;
  // Only while the path constructor runs (filled inside `search`'s
  // construction, so declared before it).
  PatchBounds bounds;
  VkPatchSearch search;
  VkPoisson poisson;
  composite::VkMouthWarp warp;
  vk::Recorder rec;
  // Kept and grown between frames: the raster's colour, the crop mask, the
  // crop, the NNF, the blend, the Poisson's result, the pasted frame and alpha.
  vk::Buffer raster, crop_mask, crop, nnf, blended, detailed, out, alpha;

  SearchPolicy policy;

  Impl(vk::Context& c, const MouthDb& db, SearchMode mode)
      : ctx(c), W(db.width), H(db.height), search(c, im::view(db)), poisson(c), warp(c), rec(c, 64),
        policy(mode) {
    rec.keep_history(true);
    if (mode != SearchMode::Exhaustive) use_bounds([&] { return patch_bounds_of(db); }, mode);
  }
  // Beyond the tables' limits (more than 65,535 images, or than the device's
  // texel buffers hold) auto searches by brute force; pruned, asked for
  // explicitly, reports why.
  template <class F>
  void use_bounds(F&& make, SearchMode mode) {
    try {
      search.use_bounds(make());
    } catch (const std::invalid_argument&) {  // a limit; a lost device or no memory is not (detail.cpp)
      if (mode == SearchMode::Pruned) throw;
    } catch (const PruneLimitError&) {
      if (mode == SearchMode::Pruned) throw;
    }
  }
  // Streamed: the bound tables from the pack when it has them, else built
  // from the images as they pass (the host never holds the database whole).
  Impl(vk::Context& c, const MouthDb& head, const std::filesystem::path& path, SearchMode mode)
      : ctx(c), W(head.width), H(head.height),
        search(c, head.width, head.height, head.count(),
               [&](const VkPatchSearch::ImageSink& sink) {
                 std::unique_ptr<PatchBoundsBuilder> builder;
                 const PackExtra extra = peek_pack_extra(path);
                 const bool packed = extra.kind == kPackExtraPatchBounds && extra.version == kPatchBoundsVersion &&
                                     extra.bytes == PatchBounds::bytes_for(head.width, head.height, head.count());
                 const bool want = mode != SearchMode::Exhaustive &&
                                   (mode == SearchMode::Pruned || head.count() <= kPatchBoundsMaxImages);
                 if (want && !packed)
                   builder = std::make_unique<PatchBoundsBuilder>(head.width, head.height, head.count());
                 MouthDb streamed = stream_mouth_db(path, 64, [&](int first, const MouthDbView& images) {
                   if (builder) builder->add(first, images);
                   sink(first, images);
                 });
                 if (builder) bounds = builder->finish();
                 else if (want) bounds = patch_bounds_of(streamed);
               }),
        poisson(c), warp(c), rec(c, 64), policy(mode) {
    rec.keep_history(true);
    if (mode != SearchMode::Exhaustive) use_bounds([&]() -> const PatchBounds& { return bounds; }, mode);
    bounds = PatchBounds();
  }

  void fit(vk::Buffer& b, size_t bytes, VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT) {
    bytes = std::max<size_t>(bytes, 16);
    if (b && b.size() >= bytes) return;
    b.reset();
    b = vk::Buffer(ctx, bytes, usage);
  }
  // Into `b` now when it is host-visible (nothing pending reads it: every
  // frame ends with a submit), else staged through the recorder.
  void upload(const vk::Buffer& b, const void* src, size_t bytes) {
    if (b.mapped())
      std::memcpy(b.mapped(), src, bytes);
    else
      rec.upload(b, src, bytes);
  }
};

FrameChain::FrameChain(vk::Context& ctx, const MouthDb& db, SearchMode search)
    : impl_(std::make_unique<Impl>(ctx, db, search)) {}
FrameChain::FrameChain(vk::Context& ctx, const std::filesystem::path& db, SearchMode search)
    : impl_(std::make_unique<Impl>(ctx, load_mouth_db_manifest(db), db, search)) {}
FrameChain::~FrameChain() = default;
int FrameChain::width() const { return impl_->W; }
int FrameChain::height() const { return impl_->H; }

FrameChain::Result FrameChain::run(const Rgba8Image& raster, const std::vector<uint8_t>& mask,
                                   const composite::MouthAlign& a, const DetailOptions& opt) {
  Impl& m = *impl_;
  composite::detail::check_crop(raster, a, "FrameChain::run");
  if (a.db_width != m.W || a.db_height != m.H)
    throw std::invalid_argument("FrameChain::run: the alignment's database size " +
                                composite::detail::size_text(a.db_width, a.db_height) + " is not the database's " +
                                composite::detail::size_text(m.W, m.H));
  const int w = raster.width, h = raster.height;
  Result res;
  // On the host, from the mask alone: the crop mask, the queries, covered, Omega.
  const std::vector<uint8_t> cmask = composite::crop_mask_ref(mask, w, h, a);
  // Where the paste can change the frame: elsewhere paste_ref gives the
  // raster's bytes with alpha 0. Empty when the crop mask has no pixel > 127
  // (nothing to detail), and then so is the answer, with no device work.
  const composite::PixelBox box = composite::paste_footprint(cmask, a, w, h);
  if (box.empty()) {
    res.frame = raster;
    res.alpha.assign(size_t(w) * size_t(h), 0);
    return res;
  }
  const Grid g = Grid::for_size(m.W, m.H);
  const std::vector<PatchPos> queries = searched_patches(g, cmask.data());
  res.detail.searched = queries.size();
  // The patches' coverage and Omega; poisson_agree grows Omega where the
  // crop and the blend disagree, so those two are read back after the blend
  // (one more submit) and Omega made there by the Detailer's own rule
  // (detail/detail.h detail_region).
  const bool agree = opt.seamless && opt.poisson_agree >= 0;
  std::vector<uint8_t> covered, omega;
  if (opt.seamless) {
    covered.assign(size_t(m.W) * m.H, 0);
    for (const PatchPos& q : queries)
      for (int y = kStride * q.row; y < kStride * q.row + kPatch; ++y)
        std::fill_n(covered.begin() + std::ptrdiff_t(size_t(y) * m.W + size_t(kStride * q.col)), kPatch, uint8_t(1));
    if (!agree) omega = seamless_region_band(m.W, m.H, cmask, covered, opt.poisson_band);
  }

  using Warp = composite::VkMouthWarp;
  m.fit(m.raster, Warp::image_bytes(w, h));
  m.fit(m.crop_mask, Warp::mask_bytes(m.W, m.H));
  m.fit(m.crop, Warp::image_bytes(m.W, m.H), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  m.fit(m.nnf, std::max<size_t>(queries.size(), 1) * 16);
  m.fit(m.blended, Warp::image_bytes(m.W, m.H));
  m.fit(m.detailed, Warp::image_bytes(m.W, m.H));
  m.fit(m.out, Warp::image_bytes(box.w, box.h));
  m.fit(m.alpha, Warp::mask_bytes(box.w, box.h));

  vk::Recorder& r = m.rec;
  r.clear_history();
  const int submits0 = r.submits(), downloads0 = r.downloads();
  std::vector<uint8_t> box_px, box_alpha;  // the paste's region, read back
  std::vector<uint32_t> counts;            // the pruned search's, per query (dense, evaluated)
  try {
    m.upload(m.raster, raster.px.data(), raster.px.size());
    {
      std::vector<uint8_t> padded(Warp::mask_bytes(m.W, m.H), 0);  // the layout's padding bytes are 0
      std::copy(cmask.begin(), cmask.end(), padded.begin());
      m.upload(m.crop_mask, padded.data(), padded.size());
    }
    r.timestamp("crop");
    m.warp.record_crop(r, m.raster, w, h, m.crop, a);
    m.search.set_mean_removed(opt.mean_removed_search);
    if (m.search.bound_bytes() > 0) m.search.set_exhaustive(!m.policy.prune_next());
    m.search.record_search(r, m.crop, queries, m.nnf);
    m.search.record_read_counts(r, counts, queries.size());
    m.search.record_blend(r, m.crop, queries, m.nnf, m.blended, opt.shift_patches);
    const vk::Buffer* detailed = &m.blended;
    if (agree) {
      Rgba8Image crop(m.W, m.H), blended(m.W, m.H);
      r.read_back(m.crop, crop.px.data(), crop.px.size());
      r.read_back(m.blended, blended.px.data(), blended.px.size());
      r.submit();
      omega = detail_region(crop, blended, cmask, covered, opt);
    }
    if (opt.seamless) {
      VkPoissonStats ps;
      VkPoissonOptions po;
      po.luma = opt.luma_poisson;
      m.poisson.solve_device(r, m.crop, m.blended, m.W, m.H, omega, m.detailed, po, &ps);
      detailed = &m.detailed;
      res.detail.poisson_iterations = ps.cycles;
      res.detail.poisson_error_estimate = ps.error_estimate;
      res.detail.poisson_unknowns = ps.unknowns;
      if (!ps.converged)
        throw std::runtime_error("Poisson solve did not converge (error estimate " + std::to_string(ps.error_estimate) +
                                 " levels after " + std::to_string(ps.cycles) + " V-cycles)");
    }
    r.timestamp("paste");
    m.warp.record_paste_region(r, m.raster, w, h, *detailed, m.crop_mask, m.out, m.alpha, a, box);
    r.timestamp("download");
    box_px.resize(size_t(box.w) * size_t(box.h) * 4);
    box_alpha.resize(size_t(box.w) * size_t(box.h));
    r.read_back(m.out, box_px.data(), box_px.size());
    r.read_back(m.alpha, box_alpha.data(), box_alpha.size());
    r.submit();
  } catch (...) {
    // Nothing recorded may stay for the next frame (it may name buffers that
    // fit() replaces): submit what there is, then report the first error.
    try {
      r.submit();
    } catch (...) {
    }
    throw;
  }

  // The frame: the raster with the region pasted in.
  res.frame = raster;
  res.alpha.assign(size_t(w) * size_t(h), 0);
  for (int y = 0; y < box.h; ++y) {
    const size_t row = size_t(box.y + y) * size_t(w) + size_t(box.x);
    std::memcpy(res.frame.px.data() + row * 4, box_px.data() + size_t(y) * box.w * 4, size_t(box.w) * 4);
    std::memcpy(res.alpha.data() + row, box_alpha.data() + size_t(y) * box.w, size_t(box.w));
  }
  res.submits = r.submits() - submits0;
  res.downloads = r.downloads() - downloads0;
  DetailStats& d = res.detail;
  d.pruned = !counts.empty();
  d.counts = m.search.counts(counts, queries);
  m.policy.observe(d.pruned, queries.size(), d.counts.dense_queries);
  d.search_gpu_ms = r.history_ms("search") + r.history_ms("reduce");
  d.blend_gpu_ms = r.history_ms("blend");
  d.poisson_gpu_ms = r.history_ms("poisson");
  d.gpu_ms = d.search_gpu_ms + d.blend_gpu_ms + d.poisson_gpu_ms;
  res.crop_gpu_ms = r.history_ms("crop");
  res.paste_gpu_ms = r.history_ms("paste");
  for (const auto& s : r.history()) res.gpu_ms += s.ms;
  return res;
}

}  // namespace im::pipeline
