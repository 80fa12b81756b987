// seamless_compare: our Poisson seamless transition (src/detail/poisson.h)
// against OpenCV's cv::seamlessClone (NORMAL_CLONE) on real photos, and the
// float Jacobi baseline's iteration counts. See docs/seamless.md.
//
// Built by CMake as build/seamless_compare (tools/setup.sh builds it).
//
// Usage (all coordinates in pixels):
//   seamless_compare --frame PHOTO --frame-xy X,Y --guide PHOTO --guide-xy X,Y
//                    [--size W,H] [--guide-gain G] [--guide-bias B]
//                    [--ellipse CX,CY,RX,RY | --mask PNG] [--jacobi] [--out DIR]
// The frame f* is PHOTO cropped at (X, Y) to W x H (default 241 x 201); the
// guide g is the other photo cropped the same way, each channel mapped to
// G * v + B (clamped). The mask is an ellipse in crop coordinates (default
// 120,100,75,35: 151 x 71 px) or a grey PNG of W x H (> 127 inside).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "detail/poisson.h"

using namespace im;

namespace {

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "seamless_compare: %s\n", msg.c_str());
  std::exit(2);
}

std::vector<double> parse_list(const std::string& s, size_t n, const char* opt) {
  std::vector<double> v;
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t e = s.find(',', pos);
    const std::string tok = s.substr(pos, e == std::string::npos ? std::string::npos : e - pos);
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end) die(std::string(opt) + ": expected " + std::to_string(n) + " comma-separated numbers");
    v.push_back(d);
    if (e == std::string::npos) break;
    pos = e + 1;
  }
  if (v.size() != n) die(std::string(opt) + ": expected " + std::to_string(n) + " comma-separated numbers");
  return v;
}

// BGR crop of a photo.
cv::Mat crop(const std::string& path, int x, int y, int w, int h) {
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) die(path + ": cannot read the image");
  if (x < 0 || y < 0 || x + w > m.cols || y + h > m.rows)
    die(path + ": crop " + std::to_string(w) + "x" + std::to_string(h) + " at " + std::to_string(x) + "," +
        std::to_string(y) + " leaves the " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + " image");
  return m(cv::Rect(x, y, w, h)).clone();
}

Rgba8Image to_rgba(const cv::Mat& bgr) {
  Rgba8Image img(bgr.cols, bgr.rows);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
      uint8_t* p = img.at(x, y);
      p[0] = v[2], p[1] = v[1], p[2] = v[0], p[3] = 255;
    }
  return img;
}

cv::Mat to_bgr(const Rgba8Image& img) {
  cv::Mat m(img.height, img.width, CV_8UC3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  return m;
}

PoissonSolution from_bgr(const cv::Mat& bgr) {
  PoissonSolution s;
  s.width = bgr.cols;
  s.height = bgr.rows;
  s.rgb.resize(size_t(bgr.cols) * bgr.rows * 3);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
      double* o = s.rgb.data() + (size_t(y) * bgr.cols + x) * 3;
      o[0] = v[2], o[1] = v[1], o[2] = v[0];
    }
  return s;
}

std::vector<uint8_t> mat_to_bytes(const cv::Mat& m) {
  std::vector<uint8_t> v(size_t(m.cols) * m.rows);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) v[size_t(y) * m.cols + x] = m.at<uint8_t>(y, x);
  return v;
}

std::vector<uint8_t> binary(const cv::Mat& m) {  // > 127 -> 1
  std::vector<uint8_t> v = mat_to_bytes(m);
  for (auto& b : v) b = b > 127 ? 1 : 0;
  return v;
}

size_t count(const std::vector<uint8_t>& m) {
  size_t n = 0;
  for (uint8_t b : m) n += b != 0;
  return n;
}

// cv::seamlessClone placing src's masked region at the same place in dst:
// seamlessClone puts the box boundingRect(mask with its 1-px outer ring
// cleared) at (p.x - width/2, p.y - height/2), so p = box.tl + size/2.
cv::Point same_place_centre(const cv::Mat& mask255, cv::Rect* box_out) {
  cv::Mat m = mask255.clone();
  cv::rectangle(m, cv::Rect(0, 0, m.cols, m.rows), cv::Scalar(0), 1);
  const cv::Rect box = cv::boundingRect(m);
  if (box_out) *box_out = box;
  return {box.x + box.width / 2, box.y + box.height / 2};
}

// OpenCV 4.x NORMAL_CLONE's equation, re-solved here in double precision with
// a sparse Cholesky: on the bounding box's interior, laplace(f) = div(v) with
// v = m * grad(src masked) + (1 - m) * grad(dst), m = the mask eroded by a
// 3x3 kernel 3 times (divided by 255), forward-difference gradients and
// backward-difference divergence; f = dst on the box's 1-px ring. Returns the
// whole image (dst outside the box). Used to check that our reading of
// OpenCV's behaviour explains its output.
PoissonSolution emulate_opencv_normal_clone(const cv::Mat& src, const cv::Mat& dst, const cv::Mat& mask255,
                                            bool only_eroded_mask = false) {
  cv::Rect box;
  same_place_centre(mask255, &box);
  cv::Mat m = mask255.clone();
  cv::rectangle(m, cv::Rect(0, 0, m.cols, m.rows), cv::Scalar(0), 1);
  // OpenCV erodes maskROI = mask(box), a view: cv::erode then reads the real
  // pixels around the box (no BORDER_ISOLATED), i.e. it erodes the whole mask.
  cv::Mat ero_full;
  cv::erode(m, ero_full, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1), 3);
  const cv::Mat mroi = ero_full(box).clone();
  cv::Mat sroi = cv::Mat::zeros(box.size(), src.type());
  src(box).copyTo(sroi, m(box));
  cv::Mat droi = dst(box);
  const int bw = box.width, bh = box.height;
  PoissonSolution out = from_bgr(dst);
  const int nx = bw - 2, ny = bh - 2;
  if (nx <= 0 || ny <= 0) return out;
  auto at = [](const cv::Mat& im, int x, int y, int c) { return double(im.at<cv::Vec3b>(y, x)[2 - c]); };
  // v_x(x, y) for the edge (x, y)-(x+1, y), v_y for (x, y)-(x, y+1); box coordinates.
  auto vx = [&](int x, int y, int c) {
    const double a = mroi.at<uint8_t>(y, x) / 255.0;
    return a * (at(sroi, x + 1, y, c) - at(sroi, x, y, c)) + (1 - a) * (at(droi, x + 1, y, c) - at(droi, x, y, c));
  };
  auto vy = [&](int x, int y, int c) {
    const double a = mroi.at<uint8_t>(y, x) / 255.0;
    return a * (at(sroi, x, y + 1, c) - at(sroi, x, y, c)) + (1 - a) * (at(droi, x, y + 1, c) - at(droi, x, y, c));
  };
  // Unknowns: the box's interior (OpenCV), or only its pixels where the eroded
  // mask is nonzero (f = dst fixed elsewhere) to separate the effects.
  std::vector<int> idv(size_t(bw) * bh, -1);
  int nu = 0;
  for (int y = 1; y <= ny; ++y)
    for (int x = 1; x <= nx; ++x)
      if (!only_eroded_mask || mroi.at<uint8_t>(y, x)) idv[size_t(y) * bw + x] = nu++;
  auto id = [&](int x, int y) { return idv[size_t(y) * bw + x]; };
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(nu, 3);
  for (int y = 1; y <= ny; ++y)
    for (int x = 1; x <= nx; ++x) {
      const int i = id(x, y);
      if (i < 0) continue;
      trip.emplace_back(i, i, 4.0);
      const int qx[4] = {x - 1, x + 1, x, x}, qy[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        const int j = id(qx[k], qy[k]);  // the ring and fixed pixels have no id
        if (j < 0)
          for (int c = 0; c < 3; ++c) b(i, c) += at(droi, qx[k], qy[k], c);
        else
          trip.emplace_back(i, j, -1.0);
      }
      // 4 f - sum f_q = -div v = -(vx(x) - vx(x-1) + vy(y) - vy(y-1))
      for (int c = 0; c < 3; ++c) b(i, c) -= vx(x, y, c) - vx(x - 1, y, c) + vy(x, y, c) - vy(x, y - 1, c);
    }
  if (nu == 0) return out;
  Eigen::SparseMatrix<double> A(nu, nu);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
  const Eigen::MatrixXd f = ldlt.solve(b);
  for (int y = 1; y <= ny; ++y)
    for (int x = 1; x <= nx; ++x)
      if (id(x, y) >= 0)
        for (int c = 0; c < 3; ++c)
          out.rgb[(size_t(y + box.y) * dst.cols + (x + box.x)) * 3 + c] = f(id(x, y), c);
  return out;
}

// Truncation toward zero after clamping, as OpenCV's Cloning::solve does.
PoissonSolution truncate_like_opencv(PoissonSolution s) {
  for (double& v : s.rgb) v = std::floor(std::clamp(v, 0.0, 255.0));
  return s;
}

PoissonSolution rounded(const PoissonSolution& s, const Rgba8Image& frame) {
  return from_bgr(to_bgr(poisson_to_image(s, frame)));
}

void report(const char* what, const PoissonSolution& a, const PoissonSolution& b, const std::vector<uint8_t>& region) {
  const PoissonDiff d = poisson_compare(a, b, region);
  std::printf("  %-64s mean %7.3f  max %7.3f  (%zu px)\n", what, d.mean_abs, d.max_abs, count(region));
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string frame_path, guide_path, mask_path, out_dir;
  std::vector<double> fxy, gxy, size = {241, 201}, ell = {120, 100, 75, 35};
  double gain = 1.0, bias = 0.0;
  bool jacobi = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) die(a + ": missing value");
      return argv[++i];
    };
    if (a == "--frame") frame_path = next();
    else if (a == "--frame-xy") fxy = parse_list(next(), 2, "--frame-xy");
    else if (a == "--guide") guide_path = next();
    else if (a == "--guide-xy") gxy = parse_list(next(), 2, "--guide-xy");
    else if (a == "--size") size = parse_list(next(), 2, "--size");
    else if (a == "--guide-gain") gain = parse_list(next(), 1, "--guide-gain")[0];
    else if (a == "--guide-bias") bias = parse_list(next(), 1, "--guide-bias")[0];
    else if (a == "--ellipse") ell = parse_list(next(), 4, "--ellipse");
    else if (a == "--mask") mask_path = next();
    else if (a == "--jacobi") jacobi = true;
    else if (a == "--out") out_dir = next();
    else die("unknown option " + a + " (see the comment at the top of tools/seamless_compare.cpp)");
  }
  if (frame_path.empty() || guide_path.empty() || fxy.empty() || gxy.empty())
    die("--frame, --frame-xy, --guide and --guide-xy are required");
  const int W = int(size[0]), H = int(size[1]);
  const cv::Mat fbgr = crop(frame_path, int(fxy[0]), int(fxy[1]), W, H);
  cv::Mat gbgr = crop(guide_path, int(gxy[0]), int(gxy[1]), W, H);
  gbgr.convertTo(gbgr, CV_8UC3, gain, bias);  // saturating

  cv::Mat mask255(H, W, CV_8U, cv::Scalar(0));
  if (!mask_path.empty()) {
    cv::Mat m = cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
    if (m.empty() || m.cols != W || m.rows != H) die(mask_path + ": expected a " + std::to_string(W) + "x" + std::to_string(H) + " grey image");
    mask255 = m > 127;
  } else {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double u = (x - ell[0]) / ell[2], v = (y - ell[1]) / ell[3];
        if (u * u + v * v <= 1.0) mask255.at<uint8_t>(y, x) = 255;
      }
  }

  const Rgba8Image frame = to_rgba(fbgr), guide = to_rgba(gbgr);
  const std::vector<uint8_t> all_covered(size_t(W) * H, 1);
  const std::vector<uint8_t> omega = seamless_region(W, H, mat_to_bytes(mask255), all_covered);
  std::printf("frame %s at %g,%g; guide %s at %g,%g (gain %g, bias %g); %dx%d; Omega %zu px\n",
              frame_path.c_str(), fxy[0], fxy[1], guide_path.c_str(), gxy[0], gxy[1], gain, bias, W, H,
              count(omega));

  double t0 = now_s();
  const PoissonSolution ours = poisson_solve_reference(frame, guide, omega);
  const double t_ref = now_s() - t0;
  std::printf("reference solve: %.1f ms, residual max %.3g\n", t_ref * 1e3,
              poisson_residual_max(frame, guide, omega, ours));
  const PoissonSolution ours8 = rounded(ours, frame);

  // --- OpenCV -------------------------------------------------------------
  cv::Rect box;
  const cv::Point p = same_place_centre(mask255, &box);
  cv::Mat cv_out;
  t0 = now_s();
  cv::seamlessClone(gbgr, fbgr, mask255, p, cv_out, cv::NORMAL_CLONE);
  const double t_cv = now_s() - t0;
  const PoissonSolution cvs = from_bgr(cv_out);
  std::printf("OpenCV %s\n", cv::getVersionString().c_str());
  std::printf("cv::seamlessClone NORMAL_CLONE: %.1f ms, p = (%d,%d), box x %d..%d y %d..%d\n", t_cv * 1e3, p.x, p.y,
              box.x, box.x + box.width - 1, box.y, box.y + box.height - 1);

  cv::Mat ero;  // OpenCV's effective region: the mask eroded 3 times by 3x3
  cv::erode(mask255, ero, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1), 3);
  const std::vector<uint8_t> omega_ero = binary(ero);
  std::vector<uint8_t> ring(size_t(W) * H, 0), box_out(size_t(W) * H, 0), outside_box(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t q = size_t(y) * W + x;
      const bool in_box = box.contains(cv::Point(x, y));
      ring[q] = omega[q] && !omega_ero[q];
      box_out[q] = in_box && !omega[q];
      outside_box[q] = !in_box;
    }
  const PoissonSolution frame_s = from_bgr(fbgr);

  std::printf("ours (reference, double) vs cv::seamlessClone, same mask:\n");
  report("inside Omega", ours, cvs, omega);
  report("inside Omega, ours rounded to 8 bit", ours8, cvs, omega);
  report("inside OpenCV's eroded mask", ours, cvs, omega_ero);
  report("on the 3-px ring Omega minus eroded mask", ours, cvs, ring);
  report("cv output vs frame, in the box outside Omega (ours: 0 there)", cvs, frame_s, box_out);
  report("cv output vs frame, outside the box", cvs, frame_s, outside_box);

  const std::vector<uint8_t> omega_ero_in = seamless_region(W, H, mat_to_bytes(ero), all_covered);
  const PoissonSolution ours_ero = poisson_solve_reference(frame, guide, omega_ero_in);
  std::printf("ours with Omega = OpenCV's eroded mask (%zu px) vs cv::seamlessClone:\n", count(omega_ero_in));
  report("inside the eroded mask", ours_ero, cvs, omega_ero_in);
  report("inside Omega", ours_ero, cvs, omega);

  cv::Mat dil;  // give OpenCV a mask grown by 3 px so that its erosion is about our Omega
  cv::dilate(mask255, dil, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1), 3);
  cv::Mat cv_dil_out;
  const cv::Point pd = same_place_centre(dil, nullptr);
  cv::seamlessClone(gbgr, fbgr, dil, pd, cv_dil_out, cv::NORMAL_CLONE);
  const PoissonSolution cvd = from_bgr(cv_dil_out);
  cv::Mat dil_ero;
  cv::erode(dil, dil_ero, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1), 3);
  std::printf("cv::seamlessClone with the mask dilated by 3 (its eroded mask == Omega: %s) vs ours:\n",
              binary(dil_ero) == binary(mask255) ? "yes" : "no");
  report("inside Omega", ours, cvd, omega);

  {
    // The placement pitfall: p is not the box's centre pixel. For an even box
    // side, (x + (w - 1) / 2) is one pixel left of x + w / 2 and the clone
    // lands shifted by one pixel.
    const cv::Point naive(box.x + (box.width - 1) / 2, box.y + (box.height - 1) / 2);
    cv::Mat cv_naive;
    cv::seamlessClone(gbgr, fbgr, mask255, naive, cv_naive, cv::NORMAL_CLONE);
    std::printf("placement: p = box.tl + size/2 = (%d,%d); box centre pixel (%d,%d)%s\n", p.x, p.y, naive.x, naive.y,
                naive == p ? " (the same: odd box sides)" : "");
    if (naive != p) report("inside Omega: cv with p = centre pixel vs cv with p = tl + size/2", from_bgr(cv_naive), cvs, omega);
  }

  t0 = now_s();
  const PoissonSolution emu = emulate_opencv_normal_clone(gbgr, fbgr, mask255);
  const double t_emu = now_s() - t0;
  const PoissonSolution emu8 = truncate_like_opencv(emu);
  std::vector<uint8_t> everywhere(size_t(W) * H, 1);
  std::printf("OpenCV's equation re-solved in double (%.1f ms) vs cv::seamlessClone:\n", t_emu * 1e3);
  report("whole image, emulation truncated like OpenCV", emu8, cvs, everywhere);
  report("whole image, emulation in double (not clamped to 0..255)", emu, cvs, everywhere);
  report("inside Omega: emulation (double) vs ours", emu, ours, omega);
  // Separate the two remaining effects with the dilated mask (eroded == Omega):
  const PoissonSolution emu_d = emulate_opencv_normal_clone(gbgr, fbgr, dil);
  const PoissonSolution emu_dd = emulate_opencv_normal_clone(gbgr, fbgr, dil, true);
  std::printf("effects with the dilated mask (OpenCV's region == Omega), all in double:\n");
  report("emulation (box solve) truncated vs cv::seamlessClone, whole image", truncate_like_opencv(emu_d), cvd, everywhere);
  report("OpenCV's edge rule, f = f* outside Omega, vs ours: edge rule", emu_dd, ours, omega);
  report("box solve vs f = f* outside Omega: the box's free pixels", emu_d, emu_dd, omega);
  std::vector<uint8_t> not_omega(size_t(W) * H);
  for (size_t q = 0; q < not_omega.size(); ++q) not_omega[q] = !omega[q];
  report("cv output (dilated mask) vs frame, everywhere outside Omega", cvd, frame_s, not_omega);

  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path d(out_dir);
    cv::imwrite((d / "frame.png").string(), fbgr);
    cv::imwrite((d / "guide.png").string(), gbgr);
    cv::imwrite((d / "mask.png").string(), mask255);
    cv::imwrite((d / "ours.png").string(), to_bgr(poisson_to_image(ours, frame)));
    cv::imwrite((d / "opencv.png").string(), cv_out);
    cv::Mat paste = fbgr.clone();
    gbgr.copyTo(paste, mask255);
    cv::imwrite((d / "paste.png").string(), paste);
    cv::Mat diff;
    cv::absdiff(to_bgr(poisson_to_image(ours, frame)), cv_out, diff);
    cv::imwrite((d / "absdiff_x8.png").string(), diff * 8);
  }

  if (jacobi) {
    std::printf("float Jacobi (poisson_solve_jacobi_cpu) vs the reference, inside Omega:\n");
    auto err = [&](int iters, JacobiStart st) {
      return poisson_compare(poisson_solve_jacobi_cpu(frame, guide, omega, iters, 0.0, nullptr, st), ours, omega);
    };
    const char* names[3] = {"kGuide", "kFrame", "kBoundaryMean"};
    const JacobiStart starts[3] = {JacobiStart::kGuide, JacobiStart::kFrame, JacobiStart::kBoundaryMean};
    for (int s = 0; s < 3; ++s) {
      // Smallest iteration count with mean <= 0.5 and max <= 2 (both errors
      // are non-increasing in the iteration count for Jacobi on this matrix).
      auto ok = [&](int k) {
        const PoissonDiff d = err(k, starts[s]);
        return d.mean_abs <= 0.5 && d.max_abs <= 2.0;
      };
      int hi = 1;
      while (!ok(hi) && hi < (1 << 20)) hi *= 2;
      int lo = hi / 2;  // ok(lo) false (or lo == 0)
      while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        (ok(mid) ? hi : lo) = mid;
      }
      const PoissonDiff d0 = err(0, starts[s]), dk = err(hi, starts[s]);
      std::printf("  start %-13s: initial error mean %.2f max %.2f; %d iterations to mean %.3f max %.3f\n",
                  names[s], d0.mean_abs, d0.max_abs, hi, dk.mean_abs, dk.max_abs);
      for (int k : {100, 500, 1000, 2000, 5000, 10000}) {
        const PoissonDiff d = err(k, starts[s]);
        std::printf("      %6d iterations: mean %8.4f  max %8.4f\n", k, d.mean_abs, d.max_abs);
      }
    }
    std::printf("  stopping rule max|update| < tol (start kGuide / kFrame / kBoundaryMean): iterations, mean, max\n");
    for (double tol : {1e-2, 3e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5}) {
      std::printf("    tol %-6g:", tol);
      for (int s = 0; s < 3; ++s) {
        int it = 0;
        t0 = now_s();
        const PoissonSolution j = poisson_solve_jacobi_cpu(frame, guide, omega, 200000, tol, &it, starts[s]);
        const double t = now_s() - t0;
        const PoissonDiff d = poisson_compare(j, ours, omega);
        std::printf("  %6d it %6.3f %6.3f (%4.0f ms)", it, d.mean_abs, d.max_abs, t * 1e3);
      }
      std::printf("\n");
    }
  }
  return 0;
}
