#include "detail/patch_search_vk.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <future>
#include <tuple>
#include <stdexcept>

#include "patch_search_config.h"
#include "vk/check.h"
#include "vk/compute.h"
#include "vk/context.h"
#include "vk/recorder.h"

namespace im {

namespace {
struct SearchPC {
  PS_PC_FIELDS
};
static_assert(sizeof(SearchPC) == 64);
struct ReducePC {
  int n_queries, slots_total, use_flags, pad1;
};
struct PrunePC {
  int width, height, cols, rows, n_images, n_queries, pitch, image_stride, has_prev, max_window, dense_q10, chunk_size;
};
struct FieldPC {
  int n_queries, cols, pad0, pad1;
};
struct GatherPC {
  int width, height, n_queries, chunk_first_image, chunk_images, pitch, image_stride, pad0;
};
struct BlendPC {
  int width, height, cols, rows, shift;
};
struct RunGpu {
  int col0, row;
  int q[PS_RUN];
};
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

struct VkPatchSearch::Impl {
  vk::Context& ctx;
  int W, H, N, cols, rows, per_slot;
  int pitch, image_stride;  // device layout in words (patch_search_config.h)
  int norm_pitch, norm_stride;  // |d|^2 table layout in floats
  struct Chunk {
    int first, count, first_slot, slots;
    vk::Buffer images, norms;
    vk::BufferView images_view4, images_view, norms_view;  // 4-pixel texels, 1-pixel texels, |d|^2
  };
  std::vector<Chunk> chunks;
  int slots_total = 0;
  double upload_ms = 0;
  // The norms kernel is made first (the upload needs it); the others are
  // compiled on a second thread while the database is copied in, because on
  // lavapipe pipeline creation is a JIT compile of about half a second.
  std::unique_ptr<vk::Kernel> norms_k, search_k, reduce_k, gather_k, blend_k;
  std::unique_ptr<vk::Kernel> mean_k;  // patch_search_mean.comp, made on first use
  bool mean_removed = false;
  // The pruned search (use_bounds).
  struct Pruning {
    vk::Buffer order, cells, field, flags;
    vk::BufferView order_view, cells_view;
    std::unique_ptr<vk::Kernel> prune_k, field_k;
    int dense_q10 = 0;
    bool has_prev = false;
    size_t bytes = 0;
  };
  std::unique_ptr<Pruning> pr;
  bool exhaustive = false;
  bool last_pruned = false;  // whether the last recorded search pruned
  vk::Buffer no_flags;  // bound where the flags are unused

  // The search kernels' layout (patch_search.comp and patch_search_mean.comp).
  static std::unique_ptr<vk::Kernel> search_kernel(vk::Context& c, const char* name) {
    return std::make_unique<vk::Kernel>(
        c, name,
        std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                                      VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                      VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
        uint32_t(sizeof(SearchPC)));
  }

  Impl(vk::Context& c, int w, int h, int n, const std::function<void(const ImageSink&)>& produce, int ips)
      : ctx(c), W(w), H(h), N(n), per_slot(ips) {
    std::future<void> others = std::async(std::launch::async, [this, &c] {
      search_k = search_kernel(c, "patch_search.comp");
      reduce_k = std::make_unique<vk::Kernel>(
          c, "patch_reduce.comp",
          std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
          uint32_t(sizeof(ReducePC)));
      gather_k = std::make_unique<vk::Kernel>(
          c, "blend_gather.comp",
          std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
          uint32_t(sizeof(GatherPC)));
      blend_k = std::make_unique<vk::Kernel>(
          c, "blend.comp",
          std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
          uint32_t(sizeof(BlendPC)));
    });
    try {
      upload(c, produce);
    } catch (...) {
      others.wait();  // never leave the thread writing into a dying object
      throw;
    }
    others.get();  // rethrows a pipeline-creation failure
  }

  void upload(vk::Context& c, const std::function<void(const ImageSink&)>& produce) {
    norms_k = std::make_unique<vk::Kernel>(
        c, "patch_norms.comp",
        std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
        uint32_t(sizeof(SearchPC)));
    Grid g = Grid::for_size(W, H);
    cols = g.cols;
    rows = g.rows;
    if (cols <= 0 || rows <= 0) throw std::invalid_argument("VkPatchSearch: image smaller than one patch");
    if (N <= 0) throw std::invalid_argument("VkPatchSearch: empty database");
    if (N >= (1 << 27)) throw std::invalid_argument("VkPatchSearch: too many images");
    if (per_slot < 1 || per_slot > 1024) throw std::invalid_argument("VkPatchSearch: images_per_slot out of range");
    const auto& lim = ctx.props().limits;
    const size_t cells = size_t(cols) * rows;
    // Room on the right for the window of the last run of a row (patch_search_config.h).
    pitch = (PS_MARGIN + W + 3 * PS_RUN + 8 + 3) / 4 * 4;
    image_stride = pitch * H;
    size_t by_texels = lim.maxTexelBufferElements / size_t(image_stride);
    norm_pitch = (PS_NORM_MARGIN + cols + 12 + 3) / 4 * 4;  // room for the cells of the last run of a row
    norm_stride = norm_pitch * rows;
    size_t by_norms = lim.maxStorageBufferRange / (size_t(norm_stride) * 4);
    size_t by_dispatch = lim.maxComputeWorkGroupCount[1];  // norms kernel: one image per y
    size_t chunk_max = std::min({by_texels, by_norms, by_dispatch, size_t(1) << 20});
    // Keep a chunk a multiple of images_per_slot so slots never straddle chunks.
    chunk_max = chunk_max / size_t(per_slot) * size_t(per_slot);
    if (chunk_max == 0) throw vk::VulkanError("Vulkan: one database image does not fit a texel buffer view");

    auto t0 = Clock::now();
    // Every chunk's buffers first; then the images as they come, re-laid at
    // the padded pitch with zero margins, straight into mapped memory
    // (unified memory, lavapipe) or through a batch-sized upload.
    for (int first = 0; first < N; first += int(chunk_max)) {
      Chunk ch;
      ch.first = first;
      ch.count = std::min<int>(int(chunk_max), N - first);
      ch.first_slot = slots_total;
      ch.slots = (ch.count + per_slot - 1) / per_slot;
      slots_total += ch.slots;
      size_t bytes = size_t(ch.count) * size_t(image_stride) * 4;
      ch.images = vk::Buffer(ctx, bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      size_t norm_bytes = size_t(ch.count) * size_t(norm_stride) * 4;
      ch.norms = vk::Buffer(ctx, norm_bytes,
                            VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      ch.images_view = vk::BufferView(ctx, ch.images, VK_FORMAT_R32_UINT, 0, bytes);
      ch.images_view4 = vk::BufferView(ctx, ch.images, VK_FORMAT_R32G32B32A32_UINT, 0, bytes);
      ch.norms_view = vk::BufferView(ctx, ch.norms, VK_FORMAT_R32G32B32A32_SFLOAT, 0, norm_bytes);
      chunks.push_back(std::move(ch));
    }
    // One pass in address order: each row's left margin, its pixels, its
    // right padding (the margins must read as zero). Writing every byte
    // once matters: a separate memset of the fresh mapping first cost as
    // much again as the copy (page faults + a second pass over 500 MB).
    const size_t right = size_t(pitch - PS_MARGIN - W) * 4, stride_bytes = size_t(image_stride) * 4;
    auto relay = [&](const uint8_t* im, uint8_t* d) {
      for (int y = 0; y < H; ++y, d += size_t(pitch) * 4) {
        std::memset(d, 0, size_t(PS_MARGIN) * 4);
        std::memcpy(d + size_t(PS_MARGIN) * 4, im + size_t(y) * W * 4, size_t(W) * 4);
        std::memset(d + size_t(PS_MARGIN + W) * 4, 0, right);
      }
    };
    int next = 0;  // images must come in order, each once
    std::vector<uint8_t> staging;
    produce([&](int first, const MouthDbView& b) {
      if (first != next || b.count < 0 || first + b.count > N || b.width != W || b.height != H)
        throw std::invalid_argument("VkPatchSearch: database images out of order or of another size");
      for (int i = 0; i < b.count;) {
        const int g = first + i;
        Chunk& ch = *std::find_if(chunks.begin(), chunks.end(), [&](const Chunk& c2) { return g < c2.first + c2.count; });
        const int n = std::min(b.count - i, ch.first + ch.count - g);
        uint8_t* dst = static_cast<uint8_t*>(ch.images.mapped());
        if (dst) {
          for (int k = 0; k < n; ++k) relay(b.image(i + k), dst + size_t(g - ch.first + k) * stride_bytes);
        } else {
          staging.resize(size_t(n) * stride_bytes);
          for (int k = 0; k < n; ++k) relay(b.image(i + k), staging.data() + size_t(k) * stride_bytes);
          vk::Recorder rec(ctx, 0);
          rec.upload(ch.images, staging.data(), staging.size(), size_t(g - ch.first) * stride_bytes);
          rec.submit();
        }
        i += n;
      }
      next = first + b.count;
    });
    if (next != N) throw std::invalid_argument("VkPatchSearch: the database delivered fewer images than it has");
    staging = {};
    for (Chunk& ch : chunks) {
      vk::Recorder rec(ctx);
      SearchPC pc{};
      fill_pc(pc, ch);
      rec.fill(ch.norms, 0);  // margins of the table are read (for skipped candidates): keep them defined
      rec.dispatch(*norms_k, {vk::Binding::texel(ch.images_view), vk::Binding::buffer_of(ch.norms)}, &pc, sizeof pc,
                   uint32_t((cells + PS_LOCAL_1D - 1) / PS_LOCAL_1D), uint32_t(ch.count));
      rec.submit();
    }
    upload_ms = ms_since(t0);
  }

  void fill_pc(SearchPC& pc, const Chunk& ch) const {
    pc.width = W;
    pc.height = H;
    pc.cols = cols;
    pc.rows = rows;
    pc.chunk_images = ch.count;
    pc.chunk_first_image = ch.first;
    pc.images_per_slot = per_slot;
    pc.slots_total = slots_total;  // final once the constructor has made every chunk
    pc.chunk_first_slot = ch.first_slot;
    pc.pitch = pitch;
    pc.image_stride = image_stride;
    pc.norm_pitch = norm_pitch;
    pc.norm_stride = norm_stride;
  }

  // Runs of PS_RUN adjacent columns of one row share a fetched window; they
  // start at col0 = PS_RUN_PHASE (mod 4) so every window is 4-word aligned.
  // `uq`: unique positions in row-major order.
  std::vector<RunGpu> make_runs(const std::vector<PatchPos>& uq) const {
    static_assert(PS_RUN % 4 == 0, "window alignment needs PS_RUN to be a multiple of 4");
    std::vector<RunGpu> runs;
    for (size_t i = 0; i < uq.size();) {
      RunGpu r{};
      r.row = uq[i].row;
      // The greatest col0 <= the first uncovered column with col0 = 2 (mod 4):
      // alignment needs only that, so a run wastes at most 3 slots at its start.
      r.col0 = uq[i].col - (((uq[i].col - PS_RUN_PHASE) % 4) + 4) % 4;
      for (int k = 0; k < PS_RUN; ++k) r.q[k] = -1;
      while (i < uq.size() && uq[i].row == r.row && uq[i].col < r.col0 + PS_RUN) {
        r.q[uq[i].col - r.col0] = int(i);
        ++i;
      }
      runs.push_back(r);
    }
    if (runs.size() > ctx.props().limits.maxComputeWorkGroupCount[0])
      throw vk::VulkanError("Vulkan: too many query runs for one dispatch");
    return runs;
  }

  // Records the search of the unique, row-major positions `uq` (uploaded as
  // `runs` into runs_b and `qpos` into qpos_b) of the query image behind
  // `qview` (R32_UINT): per chunk the search into `partial`, then the
  // reduction into `result` (ivec4 per position: image, src_col, src_row, cost).
  void record_search(vk::Recorder& rec, const vk::BufferView& qview, size_t n_uq, size_t n_runs,
                     const vk::Buffer& runs_b, const vk::Buffer& qpos_b, const vk::Buffer& partial,
                     const vk::Buffer& result, bool host_fill = false) {
    const bool prune = pr && !exhaustive && !mean_removed;
    if (mean_removed && !mean_k)
      mean_k = search_kernel(ctx, "patch_search_mean.comp");
    if (!no_flags) no_flags = vk::Buffer(ctx, 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    if (prune) {
      fit(pr->flags, n_uq * 8);
      rec.timestamp("prune");
      PrunePC ppc{W, H, cols, rows, N, int(n_uq), pitch, image_stride, pr->has_prev ? 1 : 0,
                  PS_PRUNE_MAX_WINDOW, pr->dense_q10, chunks[0].count};
      std::vector<vk::Binding> b;
      for (int k = 0; k < PS_PRUNE_MAX_CHUNKS; ++k)
        b.push_back(vk::Binding::texel(chunks[size_t(k) < chunks.size() ? size_t(k) : 0].images_view));
      b.insert(b.end(), {vk::Binding::texel(pr->order_view), vk::Binding::texel(pr->cells_view),
                         vk::Binding::texel(qview), vk::Binding::buffer_of(qpos_b), vk::Binding::buffer_of(pr->field),
                         vk::Binding::buffer_of(result), vk::Binding::buffer_of(pr->flags)});
      rec.dispatch(*pr->prune_k, b, &ppc, sizeof ppc, uint32_t((n_uq + PS_LOCAL_1D - 1) / PS_LOCAL_1D));
    }
    const vk::Buffer& flags = prune ? pr->flags : no_flags;
    set(rec, partial, 0xffffffffu, n_uq * size_t(slots_total) * 8, host_fill);
    rec.timestamp("search");
    for (const Chunk& ch : chunks) {
      SearchPC pc{};
      fill_pc(pc, ch);
      pc.n_runs = int(n_runs);
      pc.run_offset = 0;
      pc.use_flags = prune ? 1 : 0;
      rec.dispatch(mean_removed ? *mean_k : *search_k,
                   {vk::Binding::texel(ch.images_view4), vk::Binding::texel(ch.norms_view), vk::Binding::texel(qview),
                    vk::Binding::buffer_of(runs_b), vk::Binding::buffer_of(partial), vk::Binding::buffer_of(flags)},
                   &pc, sizeof pc, uint32_t(n_runs), uint32_t((ch.slots + PS_LOCAL_X - 1) / PS_LOCAL_X));
    }
    rec.timestamp("reduce");
    ReducePC rpc{int(n_uq), slots_total, prune ? 1 : 0, 0};
    rec.dispatch(*reduce_k,
                 {vk::Binding::buffer_of(partial), vk::Binding::buffer_of(qpos_b), vk::Binding::buffer_of(result),
                  vk::Binding::buffer_of(flags)},
                 &rpc, sizeof rpc, uint32_t((n_uq + PS_LOCAL_1D - 1) / PS_LOCAL_1D));
    last_pruned = prune;
    if (pr) {
      // The field the next call's guesses read: this call's answers (also
      // after a brute-force call, so that a later pruned one starts close).
      rec.fill(pr->field, 0);
      FieldPC fpc{int(n_uq), cols, 0, 0};
      rec.dispatch(*pr->field_k,
                   {vk::Binding::buffer_of(qpos_b), vk::Binding::buffer_of(result), vk::Binding::buffer_of(pr->field)},
                   &fpc, sizeof fpc, uint32_t((n_uq + PS_LOCAL_1D - 1) / PS_LOCAL_1D));
      pr->has_prev = true;
    }
  }

  void use_bounds(const PatchBounds& b, double dense_fraction) {
    if (b.count() != N || b.grid().width != W || b.grid().height != H)
      throw std::invalid_argument("VkPatchSearch::use_bounds: the bound table is not this database's");
    if (chunks.size() > PS_PRUNE_MAX_CHUNKS)
      throw PruneLimitError("Vulkan: the pruned search reads at most " + std::to_string(PS_PRUNE_MAX_CHUNKS) +
                            " database chunks; this database has " + std::to_string(chunks.size()));
    const auto& lim = ctx.props().limits;
    const size_t order_bytes = PatchBounds::order_bytes_for(W, H, N), cell_bytes = PatchBounds::cell_bytes_for(W, H, N);
    if (order_bytes / 4 > lim.maxTexelBufferElements || cell_bytes / 4 > lim.maxTexelBufferElements)
      throw PruneLimitError("Vulkan: the bound table exceeds maxTexelBufferElements (" +
                            std::to_string(lim.maxTexelBufferElements) + ")");
    auto p = std::make_unique<Pruning>();
    if (pr) {  // a new table (or fraction): the kernels stay
      p->prune_k = std::move(pr->prune_k);
      p->field_k = std::move(pr->field_k);
    }
    if (!p->prune_k) p->prune_k = std::make_unique<vk::Kernel>(
        ctx, "patch_prune.comp",
        std::vector<VkDescriptorType>{
            VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
            VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
            VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
            VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
            VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
        uint32_t(sizeof(PrunePC)));
    if (!p->field_k) p->field_k = std::make_unique<vk::Kernel>(
        ctx, "patch_field.comp",
        std::vector<VkDescriptorType>{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                      VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
        uint32_t(sizeof(FieldPC)));
    p->order = vk::Buffer(ctx, order_bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    p->cells = vk::Buffer(ctx, cell_bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    {
      vk::Recorder rec(ctx, 0);
      for (auto [buf, src, bytes] : {std::tuple{&p->order, static_cast<const void*>(b.order()), order_bytes},
                                     std::tuple{&p->cells, static_cast<const void*>(b.cells()), cell_bytes}}) {
        if (buf->mapped())
          std::memcpy(buf->mapped(), src, bytes);
        else
          rec.upload(*buf, src, bytes);
      }
      rec.submit();
    }
    p->order_view = vk::BufferView(ctx, p->order, VK_FORMAT_R32_UINT, 0, order_bytes);
    p->cells_view = vk::BufferView(ctx, p->cells, VK_FORMAT_R32_UINT, 0, cell_bytes);
    p->field = vk::Buffer(ctx, size_t(cols) * size_t(rows) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    p->dense_q10 = int(std::clamp(dense_fraction, 0.0, 1.0) * 1024.0 + 0.5);
    p->bytes = order_bytes + cell_bytes;
    pr = std::move(p);
  }

  // Records the blend of `n` selected patches (`sel`: ivec4 image, src_col,
  // src_row, unused per query; `cell_b`: per grid cell the query index or -1)
  // into `in_b` -> `out_b`, `cov_b`.
  void record_blend(vk::Recorder& rec, size_t n, const vk::Buffer& in_b, const vk::Buffer& cell_b,
                    const vk::Buffer& sel_b, const vk::Buffer& patches_b, const vk::Buffer& out_b,
                    const vk::Buffer& cov_b, bool host_fill = false, bool shift = false) const {
    set(rec, patches_b, 0u, std::max<size_t>(n, 1) * 36 * 4, host_fill);
    rec.timestamp("blend");
    if (n > 0) {
      uint32_t gx = uint32_t(std::min<size_t>(n, 65535)), gy = uint32_t((n + 65534) / 65535);
      for (const Chunk& ch : chunks) {
        GatherPC pc{W, H, int(n), ch.first, ch.count, pitch, image_stride, 0};
        rec.dispatch(*gather_k,
                     {vk::Binding::texel(ch.images_view), vk::Binding::buffer_of(sel_b),
                      vk::Binding::buffer_of(patches_b)},
                     &pc, sizeof pc, gx, gy);
      }
    }
    BlendPC bpc{W, H, cols, rows, shift ? 1 : 0};
    rec.dispatch(*blend_k,
                 {vk::Binding::buffer_of(in_b), vk::Binding::buffer_of(cell_b), vk::Binding::buffer_of(patches_b),
                  vk::Binding::buffer_of(out_b), vk::Binding::buffer_of(cov_b)},
                 &bpc, sizeof bpc, uint32_t((W + 7) / 8), uint32_t((H + 7) / 8));
  }

  // `bytes` of `b` set to the word `v`: with host_fill and a host-visible
  // buffer written now (the record_* scratch: nothing recorded before uses
  // it; no fill command, which llvmpipe runs by mapping the buffer), else a
  // fill.
  static void set(vk::Recorder& rec, const vk::Buffer& b, uint32_t v, size_t bytes, bool host_fill) {
    if (host_fill && b.mapped())
      std::fill_n(static_cast<uint32_t*>(b.mapped()), bytes / 4, v);
    else
      rec.fill(b, v, 0, bytes);
  }
  // Into the record_* scratch `b` now when host-visible, else staged.
  static void put(vk::Recorder& rec, const vk::Buffer& b, const void* src, size_t bytes) {
    if (b.mapped())
      std::memcpy(b.mapped(), src, bytes);
    else
      rec.upload(b, src, bytes);
  }

  // Scratch of the record_* entry points, kept and grown between frames.
  struct Scratch {
    vk::Buffer runs, qpos, partial, cell, patches, cov;
    vk::BufferView frame_view;
  } scratch;
  void fit(vk::Buffer& b, size_t bytes) {
    bytes = std::max<size_t>(bytes, 16);
    if (!b || b.size() < bytes) {
      const size_t grown = std::max(bytes, b.size() * 3 / 2);
      b.reset();
      b = vk::Buffer(ctx, grown, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    }
  }
};

VkPatchSearch::VkPatchSearch(vk::Context& ctx, const MouthDbView& db, int images_per_slot)
    : impl_(std::make_unique<Impl>(ctx, db.width, db.height, db.count,
                                   [&db](const ImageSink& sink) { sink(0, db); }, images_per_slot)) {}
VkPatchSearch::VkPatchSearch(vk::Context& ctx, int width, int height, int count,
                             const std::function<void(const ImageSink&)>& produce, int images_per_slot)
    : impl_(std::make_unique<Impl>(ctx, width, height, count, produce, images_per_slot)) {}
VkPatchSearch::~VkPatchSearch() = default;
int VkPatchSearch::chunks() const { return int(impl_->chunks.size()); }
double VkPatchSearch::upload_ms() const { return impl_->upload_ms; }

std::vector<NnfEntry> VkPatchSearch::search(const uint8_t* query, const std::vector<PatchPos>& queries,
                                            VkSearchTiming* timing) {
  Impl& m = *impl_;
  auto t0 = Clock::now();
  std::vector<NnfEntry> out(queries.size());
  if (queries.empty()) {
    if (timing) *timing = {};
    return out;
  }
  // Unique query positions in row-major order; duplicates share one result.
  std::vector<PatchPos> uq;
  uq.reserve(queries.size());
  for (const PatchPos& p : queries) {
    if (p.col < 0 || p.col >= m.cols || p.row < 0 || p.row >= m.rows)
      throw std::invalid_argument("VkPatchSearch: query patch outside the grid");
    uq.push_back(p);
  }
  auto less = [](const PatchPos& a, const PatchPos& b) { return a.row != b.row ? a.row < b.row : a.col < b.col; };
  std::sort(uq.begin(), uq.end(), less);
  uq.erase(std::unique(uq.begin(), uq.end(), [](const PatchPos& a, const PatchPos& b) {
             return a.row == b.row && a.col == b.col;
           }), uq.end());
  const std::vector<RunGpu> runs = m.make_runs(uq);
  std::vector<int32_t> qpos(uq.size() * 2);
  for (size_t i = 0; i < uq.size(); ++i) {
    qpos[2 * i] = uq[i].col;
    qpos[2 * i + 1] = uq[i].row;
  }
  size_t img_bytes = size_t(m.W) * m.H * 4;
  vk::Buffer qimg(m.ctx, img_bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  vk::BufferView qview(m.ctx, qimg, VK_FORMAT_R32_UINT, 0, img_bytes);
  vk::Buffer runs_b(m.ctx, runs.size() * sizeof(RunGpu), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer qpos_b(m.ctx, qpos.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  size_t partial_bytes = uq.size() * size_t(m.slots_total) * 8;
  vk::Buffer partial(m.ctx, partial_bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer result(m.ctx, uq.size() * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);

  vk::Recorder rec(m.ctx);
  rec.upload(qimg, query, img_bytes);
  rec.upload(runs_b, runs.data(), runs.size() * sizeof(RunGpu));
  rec.upload(qpos_b, qpos.data(), qpos.size() * 4);
  const bool pruned = m.pr && !m.exhaustive && !m.mean_removed;
  m.record_search(rec, qview, uq.size(), runs.size(), runs_b, qpos_b, partial, result);
  std::vector<int32_t> res(uq.size() * 4);
  rec.download(result, res.data(), res.size() * 4);
  std::vector<uint32_t> flags(pruned ? uq.size() * 2 : 0);
  if (pruned) rec.download(m.pr->flags, flags.data(), flags.size() * 4);
  rec.submit();
  if (timing) {
    timing->pruned = pruned;
    timing->counts = pruned ? counts(flags, uq) : PrunedStats{};
  }
  for (size_t i = 0; i < queries.size(); ++i) {
    size_t j = size_t(std::lower_bound(uq.begin(), uq.end(), queries[i], less) - uq.begin());
    out[i] = {queries[i].col, queries[i].row, res[4 * j], res[4 * j + 1], res[4 * j + 2], uint32_t(res[4 * j + 3])};
  }
  if (timing) {
    timing->gpu_ms = rec.gpu_ms_total();
    timing->wall_ms = ms_since(t0);
  }
  return out;
}

void VkPatchSearch::use_bounds(const PatchBounds& bounds, double dense_fraction) {
  impl_->use_bounds(bounds, dense_fraction);
}
bool VkPatchSearch::pruning() const { return impl_->pr && !impl_->exhaustive && !impl_->mean_removed; }
void VkPatchSearch::set_exhaustive(bool exhaustive) { impl_->exhaustive = exhaustive; }
void VkPatchSearch::set_mean_removed(bool mean_removed) { impl_->mean_removed = mean_removed; }
void VkPatchSearch::forget_previous() {
  if (impl_->pr) impl_->pr->has_prev = false;
}
size_t VkPatchSearch::bound_bytes() const { return impl_->pr ? impl_->pr->bytes : 0; }

PrunedStats VkPatchSearch::counts(const std::vector<uint32_t>& flags, const std::vector<PatchPos>& queries) const {
  const Grid g = Grid::for_size(impl_->W, impl_->H);
  PrunedStats s;
  for (size_t i = 0; i < flags.size() / 2 && i < queries.size(); ++i) {
    s.candidates += window_candidates(g, queries[i], impl_->N);
    s.dense_queries += flags[2 * i];
    s.evaluated += flags[2 * i + 1];
    ++s.queries;
  }
  return s;
}

bool VkPatchSearch::record_read_counts(vk::Recorder& rec, std::vector<uint32_t>& flags, size_t n_queries) {
  Impl& m = *impl_;
  if (!m.pr || !m.last_pruned || n_queries == 0) {
    flags.clear();
    return false;
  }
  flags.resize(n_queries * 2);
  rec.read_back(m.pr->flags, flags.data(), flags.size() * 4);
  return true;
}

Rgba8Image VkPatchSearch::blend(const Rgba8Image& input, const std::vector<NnfEntry>& nnf,
                                std::vector<uint8_t>* covered, double* gpu_ms, bool shift) {
  Impl& m = *impl_;
  if (input.width != m.W || input.height != m.H)
    throw std::invalid_argument("VkPatchSearch::blend: input size differs from the database's");
  std::vector<int32_t> cell(size_t(m.cols) * m.rows, -1);
  std::vector<int32_t> sel(std::max<size_t>(nnf.size(), 1) * 4, 0);
  for (size_t i = 0; i < nnf.size(); ++i) {
    const NnfEntry& e = nnf[i];
    if (e.col < 0 || e.col >= m.cols || e.row < 0 || e.row >= m.rows || e.image < 0 || e.image >= m.N ||
        e.src_col < 0 || e.src_col >= m.cols || e.src_row < 0 || e.src_row >= m.rows)
      throw std::invalid_argument("VkPatchSearch::blend: NNF entry outside the grid or database");
    cell[size_t(e.row) * m.cols + e.col] = int32_t(i);
    sel[4 * i] = e.image;
    sel[4 * i + 1] = e.src_col;
    sel[4 * i + 2] = e.src_row;
  }
  size_t px = size_t(m.W) * m.H;
  vk::Buffer in_b(m.ctx, px * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer cell_b(m.ctx, cell.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer sel_b(m.ctx, sel.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer patches_b(m.ctx, std::max<size_t>(nnf.size(), 1) * 36 * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer out_b(m.ctx, px * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer cov_b(m.ctx, px * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Recorder rec(m.ctx);
  rec.upload(in_b, input.px.data(), px * 4);
  rec.upload(cell_b, cell.data(), cell.size() * 4);
  rec.upload(sel_b, sel.data(), sel.size() * 4);
  m.record_blend(rec, nnf.size(), in_b, cell_b, sel_b, patches_b, out_b, cov_b, false, shift);
  Rgba8Image out(m.W, m.H);
  rec.download(out_b, out.px.data(), px * 4);
  std::vector<uint32_t> cov;
  if (covered) {
    cov.resize(px);
    rec.download(cov_b, cov.data(), px * 4);
  }
  rec.submit();
  if (covered) {
    covered->resize(px);
    for (size_t i = 0; i < px; ++i) (*covered)[i] = uint8_t(cov[i]);
  }
  if (gpu_ms) *gpu_ms = rec.gpu_ms_total();
  return out;
}

namespace {
void check_device_queries(const std::vector<PatchPos>& queries, int cols, int rows, const char* what) {
  for (size_t i = 0; i < queries.size(); ++i) {
    const PatchPos& p = queries[i];
    if (p.col < 0 || p.col >= cols || p.row < 0 || p.row >= rows)
      throw std::invalid_argument(std::string("VkPatchSearch::") + what + ": query patch outside the grid");
    if (i > 0) {
      const PatchPos& q = queries[i - 1];
      if (!(q.row < p.row || (q.row == p.row && q.col < p.col)))
        throw std::invalid_argument(std::string("VkPatchSearch::") + what +
                                    ": queries must be unique and in row-major order");
    }
  }
}

void check_device_buffer(const vk::Buffer& b, size_t need, const char* what, const char* name) {
  if (!b || b.size() < need)
    throw std::invalid_argument(std::string("VkPatchSearch::") + what + ": the " + name + " buffer has " +
                                std::to_string(b ? b.size() : 0) + " bytes, needs " + std::to_string(need));
}
}  // namespace

void VkPatchSearch::record_search(vk::Recorder& rec, const vk::Buffer& frame, const std::vector<PatchPos>& queries,
                                  const vk::Buffer& nnf) {
  Impl& m = *impl_;
  check_device_queries(queries, m.cols, m.rows, "record_search");
  const size_t img_bytes = size_t(m.W) * m.H * 4;
  check_device_buffer(frame, img_bytes, "record_search", "frame");
  check_device_buffer(nnf, std::max<size_t>(queries.size(), 1) * 16, "record_search", "nnf");
  if (queries.empty()) return;
  const std::vector<RunGpu> runs = m.make_runs(queries);
  std::vector<int32_t> qpos(queries.size() * 2);
  for (size_t i = 0; i < queries.size(); ++i) {
    qpos[2 * i] = queries[i].col;
    qpos[2 * i + 1] = queries[i].row;
  }
  Impl::Scratch& s = m.scratch;
  s.frame_view = vk::BufferView(m.ctx, frame, VK_FORMAT_R32_UINT, 0, img_bytes);  // a fresh one: `frame` may be new
  m.fit(s.runs, runs.size() * sizeof(RunGpu));
  m.fit(s.qpos, qpos.size() * 4);
  m.fit(s.partial, queries.size() * size_t(m.slots_total) * 8);
  Impl::put(rec, s.runs, runs.data(), runs.size() * sizeof(RunGpu));
  Impl::put(rec, s.qpos, qpos.data(), qpos.size() * 4);
  m.record_search(rec, s.frame_view, queries.size(), runs.size(), s.runs, s.qpos, s.partial, nnf, true);
}

void VkPatchSearch::record_blend(vk::Recorder& rec, const vk::Buffer& frame, const std::vector<PatchPos>& queries,
                                 const vk::Buffer& nnf, const vk::Buffer& out, bool shift) {
  Impl& m = *impl_;
  check_device_queries(queries, m.cols, m.rows, "record_blend");
  const size_t px = size_t(m.W) * m.H;
  check_device_buffer(frame, px * 4, "record_blend", "frame");
  check_device_buffer(out, px * 4, "record_blend", "output");
  check_device_buffer(nnf, std::max<size_t>(queries.size(), 1) * 16, "record_blend", "nnf");
  if (out.handle() == frame.handle()) throw std::invalid_argument("VkPatchSearch::record_blend: out is the frame");
  std::vector<int32_t> cell(size_t(m.cols) * m.rows, -1);
  for (size_t i = 0; i < queries.size(); ++i) cell[size_t(queries[i].row) * m.cols + queries[i].col] = int32_t(i);
  Impl::Scratch& s = m.scratch;
  m.fit(s.cell, cell.size() * 4);
  m.fit(s.patches, std::max<size_t>(queries.size(), 1) * 36 * 4);
  m.fit(s.cov, px * 4);
  Impl::put(rec, s.cell, cell.data(), cell.size() * 4);
  m.record_blend(rec, queries.size(), frame, s.cell, nnf, s.patches, out, s.cov, true, shift);
}

}  // namespace im
