// poisson: the seamless transition of the 241x201 mouth region, Vulkan
// multigrid vs cv::seamlessClone (NORMAL_CLONE) on the same region, mask and
// guide, and the double-precision CPU reference for accuracy.
//
// Frame: Tom_Cruise_avp_2014_4.jpg at (150, 485); guide: the mouth of
// bald_guys.jpg at (1470, 222) (real photos from libdlib19.1); Omega: the
// ellipse (x-120)^2/75^2 + (y-100)^2/35^2 <= 1 (8,225 px), as docs/seamless.md.
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "bench.h"
#include "core/image.h"
#include "detail/poisson.h"
#include "detail/poisson_vk.h"
#include "vk/context.h"

namespace im::bench {
namespace {

const char* kFaces = "/usr/share/doc/libdlib19.1/examples/faces/";

Rgba8Image crop(const Rgba8Image& src, int x0, int y0, int w, int h) {
  Rgba8Image out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int sx = std::clamp(x0 + x, 0, src.width - 1), sy = std::clamp(y0 + y, 0, src.height - 1);
      std::copy(src.at(sx, sy), src.at(sx, sy) + 4, out.at(x, y));
    }
  return out;
}

cv::Mat to_bgr(const Rgba8Image& im) {
  cv::Mat rgba(im.height, im.width, CV_8UC4, const_cast<uint8_t*>(im.px.data())), bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

}  // namespace

void bench_poisson(const Options& opt, nlohmann::json& results) {
  const int W = 241, H = 201;
  Rgba8Image frame = crop(read_image(std::string(kFaces) + "Tom_Cruise_avp_2014_4.jpg"), 150, 485, W, H);
  Rgba8Image guide = crop(read_image(std::string(kFaces) + "bald_guys.jpg"), 1470, 222, W, H);
  std::vector<uint8_t> mask(size_t(W) * H, 0), covered(size_t(W) * H, 1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double dx = (x - 120) / 75.0, dy = (y - 100) / 35.0;
      if (dx * dx + dy * dy <= 1) mask[size_t(y) * W + x] = 255;
    }
  std::vector<uint8_t> omega = seamless_region(W, H, mask, covered);
  size_t n_omega = 0;
  for (uint8_t b : omega) n_omega += b != 0;

  vk::ContextOptions co;
  co.device = opt.device;
  vk::Context ctx(co);
  VkPoisson solver(ctx);
  std::printf("poisson: 241x201 region of a real photo, Omega %zu px, guide from another photo\n"
              "  Vulkan device: %s\n", n_omega, ctx.device_name().c_str());

  // Accuracy of what is timed, against the double-precision reference.
  auto t0 = Clock::now();
  PoissonSolution ref = poisson_solve_reference(frame, guide, omega);
  double ref_ms = ms_since(t0);
  VkPoissonStats st;
  PoissonSolution gpu = solver.solve_float(frame, guide, omega, {}, &st);  // also the warm-up
  PoissonDiff diff = poisson_compare(gpu, ref, omega);

  cv::Mat fbgr = to_bgr(frame), gbgr = to_bgr(guide);
  cv::Mat mask255(H, W, CV_8U, mask.data());
  // The point that puts the mask's bounding box back in place (docs/seamless.md).
  cv::Mat m2 = mask255.clone();
  cv::rectangle(m2, cv::Rect(0, 0, W, H), cv::Scalar(0), 1);
  cv::Rect box = cv::boundingRect(m2);
  cv::Point p(box.x + box.width / 2, box.y + box.height / 2);
  cv::Mat cv_out;
  cv::seamlessClone(gbgr, fbgr, mask255, p, cv_out, cv::NORMAL_CLONE);  // warm-up

  std::vector<double> vk_wall, vk_gpu, cv_ms;
  int cycles = 0;
  for (int r = 0; r < std::max(opt.reps, 5); ++r) {
    auto t = Clock::now();
    Rgba8Image out = solver.solve(frame, guide, omega, {}, &st);
    vk_wall.push_back(ms_since(t));
    vk_gpu.push_back(st.gpu_ms);
    cycles = st.cycles;
    if (!st.converged) throw std::runtime_error("poisson: the Vulkan solve did not converge");
    t = Clock::now();
    cv::seamlessClone(gbgr, fbgr, mask255, p, cv_out, cv::NORMAL_CLONE);
    cv_ms.push_back(ms_since(t));
  }
  nlohmann::json rv = {{"bench", "poisson"},          {"impl", "vulkan"},
                       {"device", ctx.device_name()}, {"width", W},
                       {"height", H},                 {"omega_pixels", n_omega},
                       {"ms", median(vk_wall)},       {"wall_ms", median(vk_wall)},
                       {"gpu_ms", median(vk_gpu)},    {"v_cycles", cycles},
                       {"error_estimate_levels", st.error_estimate},
                       {"vs_reference_mean_levels", diff.mean_abs},
                       {"vs_reference_max_levels", diff.max_abs}};
  nlohmann::json rc = {{"bench", "poisson"}, {"impl", "opencv"}, {"device", "CPU (cv::seamlessClone NORMAL_CLONE)"},
                       {"width", W},         {"height", H},      {"omega_pixels", n_omega},
                       {"ms", median(cv_ms)}};
  nlohmann::json rr = {{"bench", "poisson"}, {"impl", "cpu"}, {"device", "CPU reference (Eigen LDLT, double)"},
                       {"width", W},         {"height", H},   {"omega_pixels", n_omega},
                       {"ms", ref_ms}};
  std::printf("  vulkan  %7.2f ms wall (GPU %.2f ms), %d V-cycles, estimated error %.3f levels; "
              "vs reference mean %.4f max %.4f levels\n",
              median(vk_wall), median(vk_gpu), cycles, st.error_estimate, diff.mean_abs, diff.max_abs);
  std::printf("  opencv  %7.2f ms (seamlessClone, same region and mask)   ratio opencv/vulkan %.2f\n", median(cv_ms),
              median(cv_ms) / median(vk_wall));
  std::printf("  cpu     %7.2f ms (double-precision reference, one run)\n", ref_ms);
  results.push_back(rv);
  results.push_back(rc);
  results.push_back(rr);
}

}  // namespace im::bench
