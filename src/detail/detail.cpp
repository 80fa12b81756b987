#include "detail/detail.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "detail/blend.h"
#include "detail/patch_bounds.h"
#include "detail/patch_search.h"
#include "detail/patch_search_pruned.h"
#include "detail/patch_search_vk.h"
#include "detail/poisson.h"
#include "detail/poisson_vk.h"

namespace im {
namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

struct Detailer::Impl {
  Backend backend;
  int W, H;
  MouthDbView view;  // the caller's database; the CPU blend reads it (Backend::Cpu)
  std::unique_ptr<VkPatchSearch> gpu;
  std::unique_ptr<CpuPatchSearch> cpu;          // exhaustive mode
  std::unique_ptr<PrunedPatchSearch> pruned;    // auto, pruned (CPU)
  std::unique_ptr<VkPoisson> poisson;
  SearchPolicy policy;
  std::vector<NnfEntry> previous;  // the last frame's field (CPU; Vulkan keeps its own on the device)
};

Detailer::Detailer(vk::Context* ctx, const MouthDb& db, Backend backend, SearchMode search)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.backend = backend;
  m.W = db.width;
  m.H = db.height;
  m.policy = SearchPolicy(search);
  if (backend == Backend::Vulkan) {
    if (!ctx) throw std::invalid_argument("Detailer: Vulkan backend needs a context");
    m.gpu = std::make_unique<VkPatchSearch>(*ctx, im::view(db));
    if (search != SearchMode::Exhaustive) {
      try {
        m.gpu->use_bounds(patch_bounds_of(db));
      } catch (const std::invalid_argument&) {
        // Beyond the tables' limits (more than 65,535 images, or than the
        // device's texel buffers hold): auto searches by brute force;
        // pruned, asked for explicitly, reports why. Anything else (a lost
        // device, no memory) ends the run: it is not a limit.
        if (search == SearchMode::Pruned) throw;
      } catch (const PruneLimitError&) {
        if (search == SearchMode::Pruned) throw;
      }
    }
    m.poisson = std::make_unique<VkPoisson>(*ctx);
  } else {
    m.view = im::view(db);
    if (search != SearchMode::Exhaustive) {
      try {
        m.pruned = std::make_unique<PrunedPatchSearch>(m.view, patch_bounds_of(db));
      } catch (const std::invalid_argument&) {
        if (search == SearchMode::Pruned) throw;  // auto: brute force (see above)
      }
    }
    if (!m.pruned) m.cpu = std::make_unique<CpuPatchSearch>(m.view);
  }
}

DetailOptions paper_detail_options() { return DetailOptions{}; }

DetailOptions keep_teeth_options() {
  DetailOptions o;
  o.shift_patches = true;
  o.luma_poisson = true;
  o.poisson_band = 2;
  o.poisson_agree = 12;
  return o;
}

std::vector<uint8_t> detail_region(const Rgba8Image& frame, const Rgba8Image& guide, const std::vector<uint8_t>& mask,
                                   const std::vector<uint8_t>& covered, const DetailOptions& opt) {
  std::vector<uint8_t> omega = seamless_region_band(frame.width, frame.height, mask, covered, opt.poisson_band);
  if (opt.poisson_agree >= 0) omega = seamless_region_agree(frame, guide, omega, covered, opt.poisson_agree);
  return omega;
}

Detailer::~Detailer() = default;
int Detailer::width() const { return impl_->W; }
int Detailer::height() const { return impl_->H; }

Rgba8Image Detailer::run(const Rgba8Image& frame, const std::vector<uint8_t>& mask, const DetailOptions& opt,
                         std::vector<NnfEntry>* nnf_out, DetailStats* stats) {
  Impl& m = *impl_;
  if (frame.width != m.W || frame.height != m.H || mask.size() != size_t(m.W) * m.H)
    throw std::invalid_argument("Detailer::run: frame or mask size differs from the database's");
  DetailStats st;
  Grid g = Grid::for_size(m.W, m.H);
  std::vector<PatchPos> queries = searched_patches(g, mask.data());
  st.searched = queries.size();

  auto t = Clock::now();
  std::vector<NnfEntry> nnf;
  const bool prune = m.policy.prune_next();
  if (m.gpu) {
    VkSearchTiming vt;
    m.gpu->set_mean_removed(opt.mean_removed_search);
    if (m.gpu->bound_bytes() > 0) m.gpu->set_exhaustive(!prune);
    nnf = m.gpu->search(frame.px.data(), queries, &vt);
    st.search_gpu_ms = vt.gpu_ms;
    st.gpu_ms += vt.gpu_ms;
    st.pruned = vt.pruned;
    st.counts = vt.counts;
  } else if (opt.mean_removed_search) {
    nnf = patch_search_mean_removed(m.view, frame.px.data(), queries);
  } else if (m.pruned && prune) {
    nnf = m.pruned->search(frame.px.data(), queries, m.previous.empty() ? nullptr : &m.previous, &st.counts);
    st.pruned = true;
  } else if (m.pruned) {
    nnf = m.pruned->search_exhaustive(frame.px.data(), queries);
  } else {
    nnf = m.cpu->search(frame.px.data(), queries);
  }
  m.policy.observe(st.pruned, queries.size(), st.counts.dense_queries);
  if (m.pruned) m.previous = nnf;
  st.search_ms = ms_since(t);

  t = Clock::now();
  std::vector<uint8_t> covered;
  Rgba8Image blended;
  if (m.gpu) {
    double ms = 0;
    blended = m.gpu->blend(frame, nnf, &covered, &ms, opt.shift_patches);
    st.blend_gpu_ms = ms;
    st.gpu_ms += ms;
  } else {
    blended = blend_patches_cpu(frame, m.view, nnf, &covered, opt.shift_patches);
  }
  st.blend_ms = ms_since(t);

  Rgba8Image out = std::move(blended);
  if (opt.seamless) {
    t = Clock::now();
    const std::vector<uint8_t> omega = detail_region(frame, out, mask, covered, opt);
    if (m.poisson) {
      VkPoissonStats ps;
      VkPoissonOptions po;
      po.luma = opt.luma_poisson;
      out = m.poisson->solve(frame, out, omega, po, &ps);
      st.gpu_ms += ps.gpu_ms;
      st.poisson_gpu_ms = ps.gpu_ms;
      st.poisson_iterations = ps.cycles;
      st.poisson_error_estimate = ps.error_estimate;
      st.poisson_unknowns = ps.unknowns;
      if (!ps.converged)
        throw std::runtime_error("Poisson solve did not converge (error estimate " + std::to_string(ps.error_estimate) +
                                 " levels after " + std::to_string(ps.cycles) + " V-cycles)");
    } else {
      st.poisson_unknowns = int(std::count_if(omega.begin(), omega.end(), [](uint8_t v) { return v != 0; }));
      const PoissonSolution sol = poisson_solve_reference(frame, out, omega);
      out = opt.luma_poisson ? poisson_luma_to_image(sol, frame, out, omega) : poisson_to_image(sol, frame);
    }
    st.poisson_ms = ms_since(t);
  }
  if (nnf_out) *nnf_out = std::move(nnf);
  if (stats) *stats = st;
  return out;
}

}  // namespace im
