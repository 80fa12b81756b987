// Teeth extraction from one frontal photo (paper 5.1.1; method.md "Teeth").
//
// 1. Landmarks: the user's 68 iBUG points, else dlib (dlib_landmarks.cpp).
//    One eye unit D = the distance between the eye centres (36-41, 42-47);
//    every length below is a fraction of D, so the parameters do not depend on
//    the photo's resolution.
// 2. The mouth box: the outer lip points 48-59 plus a margin of 0.05 D. The
//    search mask: the inner-lip polygon 60-67, dilated by 0.025 D (dlib's
//    inner-lip points sit a little inside the real opening), clipped to the
//    outer-lip polygon.
// 3. Mean shift (cv::pyrMeanShiftFiltering, spatial radius sp = 0.02 D, at
//    least 3 px; colour radius sr = 18; one pyramid level) flattens the
//    texture of each tooth, of the gap and of the lips into near-constant
//    regions. Classification in CIE Lab of the filtered crop, relative to the
//    lips (the ring between the outer and the inner lip contour) and to the
//    opening's own statistics: a tooth pixel is clearly less red than the
//    lips (a* below the lips' median by at least 40% of the spread between
//    the lips and the least red tenth of the opening, at least 6 levels) and
//    bright (L* above the lips' median and above the midpoint between the
//    opening's darkest tenth and its brightest twentieth of such pixels).
//    A 3x3 opening and the removal of specks smaller than (0.03 D)^2 clean
//    it up.
// 4. The split: per column, the longest non-tooth run with teeth above and
//    below (the dark gap between the rows); a robust quadratic in x (the
//    rows follow the smile curve) through those gap centres gives split[]. No
//    such gap on enough columns (only one row visible): the split lies just
//    below the visible row (its per-column lower edge, fitted the same way,
//    plus 0.01 D).
// 5. Rows: tooth pixels above / below the split, connected components of at
//    least (0.03 D)^2 pixels. The tips: the incisors' centre line is the
//    darkest column (the seam between the central incisors) within 0.07 D of
//    the mouth's centre line when there is a clear seam, else the centre line;
//    the tip is the median over the columns within 0.04 D of it of the row's
//    sub-pixel incisal edge (coverage summed over a short vertical window of
//    the unfiltered L*). The upper row is required (InputError otherwise);
//    a lower row with fewer than 8% of the upper row's pixels is "not found".
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "teeth/teeth.h"

namespace im::teeth {
namespace {

constexpr int kShift = 4;  // fixed-point bits for cv::fillPoly

std::string file_name(const TeethInput& in) {
  return in.image_path.empty() ? std::string("teeth photo") : in.image_path.string();
}

// Continuous photo coordinates -> fixed-point crop pixel indices (pixel (i, j)
// has its centre at (i + 0.5, j + 0.5)).
cv::Point fixed(glm::vec2 p, int ox, int oy) {
  return {int(std::lround((p.x - 0.5f - float(ox)) * float(1 << kShift))),
          int(std::lround((p.y - 0.5f - float(oy)) * float(1 << kShift)))};
}

cv::Mat poly_mask(const std::vector<glm::vec2>& pts, int first, int last, int ox, int oy, int w, int h) {
  std::vector<cv::Point> poly;
  for (int i = first; i <= last; ++i) poly.push_back(fixed(pts[size_t(i)], ox, oy));
  cv::Mat m = cv::Mat::zeros(h, w, CV_8U);
  std::vector<std::vector<cv::Point>> polys{poly};
  cv::fillPoly(m, polys, cv::Scalar(255), cv::LINE_8, kShift);
  cv::polylines(m, polys, true, cv::Scalar(255), 1, cv::LINE_8, kShift);
  return m;
}

cv::Mat disk(int r) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)); }

// q-quantile (0..1) of the values; 0 for none.
float quantile(std::vector<float> v, float q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(std::lround(q * float(v.size() - 1))));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

// Robust quadratic y(x) = c0 + c1 t + c2 t^2, t = (x - xc) / s, fitted by
// least squares with repeated rejection of residuals above max(1.5, 2.5 MAD).
// Returns false when fewer than 5 points remain; `lo`, `hi`: the x range of
// the points kept.
bool fit_quadratic(const std::vector<float>& xs, const std::vector<float>& ys, float xc, float s, double c[3],
                   float* lo = nullptr, float* hi = nullptr) {
  std::vector<char> use(xs.size(), 1);
  for (int it = 0; it < 5; ++it) {
    double A[3][4] = {};
    int n = 0;
    for (size_t i = 0; i < xs.size(); ++i) {
      if (!use[i]) continue;
      const double t = (xs[i] - xc) / s, f[3] = {1, t, t * t};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) A[r][k] += f[r] * f[k];
        A[r][3] += f[r] * ys[i];
      }
      ++n;
    }
    if (n < 5) return false;
    for (int r = 0; r < 3; ++r) A[r][r] += 1e-9;  // a column set too narrow for t^2 stays solvable
    for (int p = 0; p < 3; ++p) {                 // Gauss-Jordan, the matrix is SPD
      const double d = A[p][p];
      if (std::fabs(d) < 1e-12) return false;
      for (int k = p; k < 4; ++k) A[p][k] /= d;
      for (int r = 0; r < 3; ++r)
        if (r != p) {
          const double f = A[r][p];
          for (int k = p; k < 4; ++k) A[r][k] -= f * A[p][k];
        }
    }
    for (int r = 0; r < 3; ++r) c[r] = A[r][3];
    std::vector<float> res;
    for (size_t i = 0; i < xs.size(); ++i)
      if (use[i]) {
        const double t = (xs[i] - xc) / s;
        res.push_back(float(std::fabs(ys[i] - (c[0] + c[1] * t + c[2] * t * t))));
      }
    const float lim = std::max(1.5f, 2.5f * 1.4826f * quantile(res, 0.5f));
    bool changed = false;
    for (size_t i = 0; i < xs.size(); ++i) {
      const double t = (xs[i] - xc) / s;
      const bool ok = std::fabs(ys[i] - (c[0] + c[1] * t + c[2] * t * t)) <= lim;
      if (use[i] && !ok) {
        use[i] = 0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  if (lo && hi) {
    *lo = 1e30f, *hi = -1e30f;
    for (size_t i = 0; i < xs.size(); ++i)
      if (use[i]) *lo = std::min(*lo, xs[i]), *hi = std::max(*hi, xs[i]);
  }
  return true;
}

// Keeps the 8-connected components of `m` with at least `min_area` pixels.
cv::Mat keep_components(const cv::Mat& m, int min_area) {
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, cents, 8, CV_32S);
  cv::Mat out = cv::Mat::zeros(m.size(), CV_8U);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && l < n && stats.at<int>(l, cv::CC_STAT_AREA) >= min_area) out.at<uint8_t>(y, x) = 255;
    }
  return out;
}

struct Crop {
  int ox = 0, oy = 0, w = 0, h = 0;
};

// The sub-pixel incisal edge of a row in column x (crop coordinates):
// upper: the lower edge, lower: the upper edge; NaN when the column has no
// pixel of the row. Coverage of the unfiltered L* summed over a window.
float incisal_edge(const cv::Mat& row, const cv::Mat& L, int x, bool upper) {
  const int h = row.rows;
  int yl = -1;
  if (upper) {
    for (int y = h - 1; y >= 0; --y)
      if (row.at<uint8_t>(y, x)) { yl = y; break; }
  } else {
    for (int y = 0; y < h; ++y)
      if (row.at<uint8_t>(y, x)) { yl = y; break; }
  }
  if (yl < 0) return std::nanf("");
  const int dir = upper ? 1 : -1;  // from the tooth toward the gap
  auto Lat = [&](int y) { return float(L.at<uint8_t>(std::clamp(y, 0, h - 1), x)); };
  const float lt = 0.5f * (Lat(yl - 3 * dir) + Lat(yl - 4 * dir));
  float lg = Lat(yl + dir);
  for (int k = 2; k <= 4; ++k) lg = std::min(lg, Lat(yl + k * dir));
  // Pixel index of the boundary when the edge were exactly at the end of pixel yl.
  float edge = upper ? float(yl + 1) : float(yl);
  if (lt - lg < 12.0f) return edge;  // no contrast to refine with
  // Window yl-2 .. yl+3 (upper): coverage sum = tooth length in the window.
  float cov = 0;
  for (int k = -2; k <= 3; ++k) cov += std::clamp((Lat(yl + k * dir) - lg) / (lt - lg), 0.0f, 1.0f);
  const float start = upper ? float(yl - 2) : float(yl + 3);  // window's far end from the gap... edges:
  // upper: window covers [yl-2, yl+4) in y; the edge is start + cov.
  // lower: window covers (yl-3, yl+3] i.e. [yl-3, yl+3); the edge is (yl + 3) - cov.
  edge = upper ? start + cov : start - cov;
  return edge;
}

void debug_dump(const char* dir, const std::string& tag, const cv::Mat& m) {
  if (!dir) return;
  cv::imwrite(std::string(dir) + "/" + tag + ".png", m);
}

// The photo's size and its 68 landmarks (given, else detected); checks the
// photo is at least 8x8 and that given landmarks are 68.
TeethExtraction read_landmarks(const TeethInput& in, const ExtractOptions& opt, const std::string& name) {
  const Rgba8Image& img = in.image;
  if (img.empty() || img.width < 8 || img.height < 8)
    throw InputError(where(name, "teeth", "the photo is empty or too small"));
  TeethExtraction ex;
  ex.width = img.width;
  ex.height = img.height;
  if (!in.points.empty()) {
    if (int(in.points.size()) != kTeethLandmarkCount)
      throw InputError(where(name, "landmarks", "expected 68 points, got " + std::to_string(in.points.size())));
    for (const auto& p : in.points) ex.landmarks.emplace_back(p[0], p[1]);
  } else {
    ex.landmarks = detect_face_landmarks(img, in.image_path, opt.predictor);
    ex.landmarks_detected = true;
  }
  return ex;
}

// The eye centres, the eye unit D and the mouth's centre line; checks the
// eyes are at least 4 px apart.
void eye_unit(const std::string& name, TeethExtraction& ex) {
  const auto& P = ex.landmarks;
  for (int i = 36; i < 42; ++i) ex.eye_right += P[size_t(i)] / 6.0f;
  for (int i = 42; i < 48; ++i) ex.eye_left += P[size_t(i)] / 6.0f;
  ex.eye_distance_px = glm::length(ex.eye_left - ex.eye_right);
  const float D = ex.eye_distance_px;
  if (!(D >= 4.0f)) throw InputError(where(name, "landmarks", "the eye centres are less than 4 px apart"));
  ex.centre_x = 0.25f * (P[51].x + P[57].x + P[62].x + P[66].x);
}

// The mouth box: the lip points plus a margin of 0.05 D, within the photo;
// checks it is at least 8x8.
Crop mouth_box(const std::vector<glm::vec2>& P, float D, const Rgba8Image& img, const std::string& name) {
  float lx = 1e30f, ly = 1e30f, hx = -1e30f, hy = -1e30f;
  for (int i = 48; i < 68; ++i) {
    lx = std::min(lx, P[size_t(i)].x), hx = std::max(hx, P[size_t(i)].x);
    ly = std::min(ly, P[size_t(i)].y), hy = std::max(hy, P[size_t(i)].y);
  }
  const int margin = std::max(3, int(std::lround(0.05f * D)));
  Crop c;
  c.ox = std::clamp(int(std::floor(lx)) - margin, 0, img.width - 1);
  c.oy = std::clamp(int(std::floor(ly)) - margin, 0, img.height - 1);
  const int ex1 = std::clamp(int(std::ceil(hx)) + margin, c.ox + 1, img.width);
  const int ey1 = std::clamp(int(std::ceil(hy)) + margin, c.oy + 1, img.height);
  c.w = ex1 - c.ox;
  c.h = ey1 - c.oy;
  if (c.w < 8 || c.h < 8) throw InputError(where(name, "teeth", "the mouth is too small in the photo"));
  return c;
}

// The classification's thresholds in Lab (see the top of the file).
struct Thresholds {
  float L_lip, a_lip, a10, a_thr, L_dark, L_bright, L_thr;
};

// The candidates for the split: per tooth column its lower tooth edge (bx,
// by) and, where found, the centre of the gap between the rows (gx, gy).
struct SplitCandidates {
  std::vector<float> gx, gy, bx, by;
  int tooth_cols = 0;
};

// The steps after the mouth box, sharing the photo, the eye unit D, the box
// and the debug folder (IM_TEETH_DEBUG, null: none).
struct Extractor {
  const Rgba8Image& img;
  const std::string& name;
  const float D;
  const Crop c;
  const char* dbg;
  const float xc_crop;  // continuous crop x of the centre line
  cv::Mat Lr;           // unfiltered L* of the crop (set by filter)
  int min_area = 0;     // smallest tooth component kept (set by tooth_mask)

  // The crop as BGR (no checks).
  cv::Mat crop_bgr() const {
    cv::Mat bgr(c.h, c.w, CV_8UC3);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        const uint8_t* p = img.at(c.ox + x, c.oy + y);
        bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
      }
    return bgr;
  }

  // The search mask (inner lip dilated by 0.025 D within the outer lip) and
  // the lips' ring (no checks).
  void masks(const std::vector<glm::vec2>& P, cv::Mat& search, cv::Mat& lips) const {
    const cv::Mat outer = poly_mask(P, 48, 59, c.ox, c.oy, c.w, c.h);
    const cv::Mat inner = poly_mask(P, 60, 67, c.ox, c.oy, c.w, c.h);
    const int rd = std::max(2, int(std::lround(0.025f * D)));
    cv::Mat tmp;
    cv::dilate(inner, search, disk(rd));
    cv::bitwise_and(search, outer, search);
    cv::dilate(inner, tmp, disk(rd + 2));
    cv::erode(outer, lips, disk(2));
    cv::bitwise_and(lips, ~tmp, lips);
  }

  // Mean shift of the crop; its filtered L* and a* and the unfiltered L*
  // (into Lr) (no checks).
  int filter(const cv::Mat& bgr, cv::Mat& filt, cv::Mat& Lf, cv::Mat& af) {
    const int sp = std::max(3, int(std::lround(0.02f * D)));
    const double sr = 18.0;
    cv::Mat lab, lab_raw;
    cv::pyrMeanShiftFiltering(bgr, filt, sp, sr, 1);
    cv::cvtColor(filt, lab, cv::COLOR_BGR2Lab);
    cv::cvtColor(bgr, lab_raw, cv::COLOR_BGR2Lab);
    std::vector<cv::Mat> ch, ch_raw;
    cv::split(lab, ch);
    cv::split(lab_raw, ch_raw);
    Lf = ch[0];
    af = ch[1];
    Lr = ch_raw[0];
    return sp;
  }

  // The a* and L* thresholds from the lips and the opening; checks the
  // opening has at least 16 pixels (the mouth is not closed).
  Thresholds thresholds(const cv::Mat& search, const cv::Mat& lips, const cv::Mat& Lf, const cv::Mat& af) const {
    std::vector<float> lipL, lipA, inA, inL;
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        if (lips.at<uint8_t>(y, x)) lipL.push_back(Lf.at<uint8_t>(y, x)), lipA.push_back(af.at<uint8_t>(y, x));
        if (search.at<uint8_t>(y, x)) inA.push_back(af.at<uint8_t>(y, x)), inL.push_back(Lf.at<uint8_t>(y, x));
      }
    if (inA.size() < 16) throw InputError(where(name, "teeth", "no teeth found between the lips (the mouth is closed)"));
    Thresholds t;
    t.L_lip = lipL.empty() ? 128.0f : quantile(lipL, 0.5f);
    t.a_lip = lipA.empty() ? 150.0f : quantile(lipA, 0.5f);
    t.a10 = quantile(inA, 0.10f);
    t.a_thr = t.a_lip - std::max(6.0f, 0.4f * (t.a_lip - t.a10));
    std::vector<float> candL;
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x)
        if (search.at<uint8_t>(y, x) && float(af.at<uint8_t>(y, x)) <= t.a_thr) candL.push_back(Lf.at<uint8_t>(y, x));
    t.L_dark = quantile(inL, 0.10f), t.L_bright = quantile(candL, 0.95f);
    t.L_thr = std::max(t.L_lip + 4.0f, 0.5f * (t.L_dark + t.L_bright));
    return t;
  }

  // The tooth mask: searched pixels past both thresholds, opened 3x3, specks
  // under (0.03 D)^2 removed (into min_area) (no checks).
  cv::Mat tooth_mask(const cv::Mat& search, const cv::Mat& Lf, const cv::Mat& af, const Thresholds& t) {
    cv::Mat teeth = cv::Mat::zeros(c.h, c.w, CV_8U);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x)
        if (search.at<uint8_t>(y, x) && float(af.at<uint8_t>(y, x)) <= t.a_thr && float(Lf.at<uint8_t>(y, x)) >= t.L_thr)
          teeth.at<uint8_t>(y, x) = 255;
    cv::morphologyEx(teeth, teeth, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    min_area = std::max(6, int(std::lround(0.03f * D * 0.03f * D)));
    return keep_components(teeth, min_area);
  }

  // Checks the mask holds enough tooth pixels for a row (hints at a closer
  // photo when the face is small).
  void check_enough_teeth(const cv::Mat& teeth) const {
    const int total = cv::countNonZero(teeth);
    const int min_teeth = std::max(20, int(std::lround(0.08f * D * 0.04f * D)));
    if (total < min_teeth)
      throw InputError(where(name, "teeth",
                             "no teeth found between the lips (" + std::to_string(total) +
                                 " tooth-coloured pixels inside the inner lip contour, at least " +
                                 std::to_string(min_teeth) + " needed; the photo must show the teeth with the lips parted" +
                                 (D < 60.0f ? "; the face is small here (eye distance " + std::to_string(int(std::lround(D))) +
                                                  " px): a closer photo, about 150 px or more between the eyes, works best"
                                            : std::string()) +
                                 ")"));
  }

  // Mean shift and classification: the tooth mask of the crop; checks the
  // mouth is open and shows enough tooth pixels.
  cv::Mat classify(const std::vector<glm::vec2>& P) {
    const cv::Mat bgr = crop_bgr();
    cv::Mat search, lips, filt, Lf, af;
    masks(P, search, lips);
    const int sp = filter(bgr, filt, Lf, af);
    const Thresholds t = thresholds(search, lips, Lf, af);
    const cv::Mat teeth = tooth_mask(search, Lf, af, t);
    if (dbg) {
      std::fprintf(stderr, "teeth debug: D=%.1f sp=%d L_lip=%.0f a_lip=%.0f a10=%.0f a_thr=%.0f L_dark=%.0f L_bright=%.0f L_thr=%.0f\n",
                   D, sp, t.L_lip, t.a_lip, t.a10, t.a_thr, t.L_dark, t.L_bright, t.L_thr);
      debug_dump(dbg, "crop", bgr);
      debug_dump(dbg, "filtered", filt);
      debug_dump(dbg, "search", search);
      debug_dump(dbg, "lips", lips);
      debug_dump(dbg, "teeth", teeth);
    }
    check_enough_teeth(teeth);
    return teeth;
  }

  // Column x's gap between the rows: the start of its longest non-tooth run
  // inside [first, last] with at least 2 tooth pixels on each side, or -1
  // (its length into best_len) (no checks).
  int gap_in_column(const cv::Mat& teeth, int x, int first, int last, int& best_len) const {
    const int min_run = 2;
    int best_a = -1;
    best_len = 0;
    int y = first;
    while (y <= last) {
      if (teeth.at<uint8_t>(y, x)) { ++y; continue; }
      const int a = y;
      while (y <= last && !teeth.at<uint8_t>(y, x)) ++y;
      const int len = y - a;
      int above = 0, below = 0;
      for (int k = a - 1; k >= 0 && teeth.at<uint8_t>(k, x); --k) ++above;
      for (int k = y; k < c.h && teeth.at<uint8_t>(k, x); ++k) ++below;
      if (above >= min_run && below >= min_run && len > best_len) best_len = len, best_a = a;
    }
    return best_a;
  }

  // Column x's touching rows: the deepest valley of the unfiltered L* (3
  // columns averaged) inside [first + 2, last - 2], at least 15 levels below
  // the brightest tooth pixels on both sides, or -1 (no checks).
  int valley_in_column(int x, int first, int last) const {
    auto Lcol = [&](int yy) {
      float v = 0;
      int n = 0;
      for (int k = std::max(0, x - 1); k <= std::min(c.w - 1, x + 1); ++k) v += Lr.at<uint8_t>(yy, k), ++n;
      return v / float(n);
    };
    int vy = -1;
    float vbest = 0;
    for (int yy = first + 2; yy <= last - 2; ++yy) {
      const float v = Lcol(yy);
      float top = 0, bot = 0;
      for (int k = first; k < yy; ++k) top = std::max(top, Lcol(k));
      for (int k = yy + 1; k <= last; ++k) bot = std::max(bot, Lcol(k));
      const float contrast = std::min(top, bot) - v;
      if (contrast >= 15.0f && contrast > vbest) vbest = contrast, vy = yy;
    }
    return vy;
  }

  // Per tooth column its lower edge and its gap (a run in the mask, else a
  // valley of L*) (no checks).
  SplitCandidates split_candidates(const cv::Mat& teeth) const {
    SplitCandidates sc;
    for (int x = 0; x < c.w; ++x) {
      int first = -1, last = -1;
      for (int y = 0; y < c.h; ++y)
        if (teeth.at<uint8_t>(y, x)) {
          if (first < 0) first = y;
          last = y;
        }
      if (first < 0) continue;
      ++sc.tooth_cols;
      sc.bx.push_back(float(x) + 0.5f);
      sc.by.push_back(float(last + 1));
      int best_len = 0;
      const int best_a = gap_in_column(teeth, x, first, last, best_len);
      if (best_a >= 0) {
        sc.gx.push_back(float(x) + 0.5f);
        sc.gy.push_back(float(best_a) + 0.5f * float(best_len));
        continue;
      }
      // No gap in the mask: the rows may touch (a thin lower row right below
      // the upper edge).
      const int vy = valley_in_column(x, first, last);
      if (vy >= 0) {
        sc.gx.push_back(float(x) + 0.5f);
        sc.gy.push_back(float(vy) + 0.5f);
      }
    }
    if (dbg) {
      std::fprintf(stderr, "split candidates (%zu of %d tooth columns):", sc.gx.size(), sc.tooth_cols);
      for (size_t i = 0; i < sc.gx.size(); ++i) std::fprintf(stderr, " %.0f:%.1f", sc.gx[i], sc.gy[i]);
      std::fprintf(stderr, "\n");
    }
    return sc;
  }

  // The split: a robust quadratic through the gaps (two rows), else just
  // below the lower edges (one row), held at its end values outside the
  // columns that support it; checks the one-row fit has enough columns.
  void fit_split(const SplitCandidates& sc, TeethExtraction& ex) const {
    double q[3] = {0, 0, 0};
    const float s = std::max(1.0f, 0.25f * D);
    // The fit holds only over the columns that support it: outside their x
    // range the split stays at its end value (a lower row seen only in the
    // middle must not bend the split across the side teeth).
    float fit_lo = 0, fit_hi = float(c.w);
    bool two_rows = int(sc.gx.size()) >= std::max(5, sc.tooth_cols / 6) &&
                    fit_quadratic(sc.gx, sc.gy, xc_crop, s, q, &fit_lo, &fit_hi);
    if (!two_rows) {
      if (!fit_quadratic(sc.bx, sc.by, xc_crop, s, q, &fit_lo, &fit_hi))
        throw InputError(where(name, "teeth", "no teeth found between the lips (too few tooth columns)"));
      q[0] += 0.01 * D;
    }
    ex.split_x0 = c.ox;
    ex.split.resize(size_t(c.w));
    for (int x = 0; x < c.w; ++x) {
      const double t = (std::clamp(double(x) + 0.5, double(fit_lo), double(fit_hi)) - xc_crop) / s;
      ex.split[size_t(x)] = float(q[0] + q[1] * t + q[2] * t * t) + float(c.oy);
    }
    {
      const double t = (std::clamp(double(xc_crop), double(fit_lo), double(fit_hi)) - xc_crop) / s;
      ex.split_y = float(q[0] + q[1] * t + q[2] * t * t) + float(c.oy);
    }
  }

  // The tooth pixels above and below the split, specks removed (no checks).
  void split_rows(const cv::Mat& teeth, const TeethExtraction& ex, cv::Mat& up, cv::Mat& lo) const {
    up = cv::Mat::zeros(c.h, c.w, CV_8U), lo = cv::Mat::zeros(c.h, c.w, CV_8U);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x)
        if (teeth.at<uint8_t>(y, x)) {
          const float sy = ex.split[size_t(x)] - float(c.oy);
          (float(y) + 0.5f < sy ? up : lo).at<uint8_t>(y, x) = 255;
        }
    up = keep_components(up, min_area);
    lo = keep_components(lo, min_area);
    if (dbg) debug_dump(dbg, "upper", up), debug_dump(dbg, "lower", lo);
  }

  // The row's pixel count, rectangle and texture (alpha: the mask) (no checks).
  void row_texture(const cv::Mat& m, TeethRow& row) const {
    row.tooth_pixels = cv::countNonZero(m);
    if (row.tooth_pixels == 0) return;
    const cv::Rect r = cv::boundingRect(m);
    row.x0 = c.ox + r.x;
    row.y0 = c.oy + r.y;
    row.x1 = row.x0 + r.width;
    row.y1 = row.y0 + r.height;
    row.texture = Rgba8Image(r.width, r.height);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        const uint8_t* p = img.at(row.x0 + x, row.y0 + y);
        uint8_t* o = row.texture.at(x, y);
        o[0] = p[0], o[1] = p[1], o[2] = p[2];
        o[3] = m.at<uint8_t>(r.y + y, r.x + x) ? 255 : 0;
      }
  }

  // The incisors' centre line (crop x): the seam between the central
  // incisors, the darkest column within 0.07 D of the centre line when it is
  // clearly darker, else the centre line (no checks).
  float seam_x(const cv::Mat& m, bool upper) const {
    const int xa = std::max(0, int(std::floor(xc_crop - 0.07f * D))),
              xb = std::min(c.w - 1, int(std::ceil(xc_crop + 0.07f * D)));
    // Mean unfiltered L* per column over a band inside the row, 0.01 D to
    // 0.07 D from the median incisal edge of the columns around the centre
    // line (the same rows for every column, so a seam column that has no
    // tooth pixel at all still counts, as the darkest).
    std::vector<float> col_edges;
    for (int x = xa; x <= xb; ++x) {
      const float e = incisal_edge(m, Lr, x, upper);
      if (!std::isnan(e)) col_edges.push_back(e);
    }
    float tip_x = xc_crop;
    if (col_edges.size() < 5) return tip_x;
    const float e_ref = quantile(col_edges, 0.5f);
    const int off = std::max(1, int(std::lround(0.01f * D))), depth = std::max(3, int(std::lround(0.06f * D)));
    const int ya = upper ? int(std::floor(e_ref)) - off - depth : int(std::floor(e_ref)) + off;
    std::vector<float> bright;
    for (int x = xa; x <= xb; ++x) {
      double sum = 0;
      int n = 0;
      for (int y = std::max(0, ya); y < std::min(c.h, ya + depth); ++y) sum += Lr.at<uint8_t>(y, x), ++n;
      bright.push_back(n ? float(sum / n) : 0.0f);
    }
    const float med = quantile(bright, 0.5f);
    int best = -1;
    float bmin = 1e30f;
    for (size_t i = 1; i + 1 < bright.size(); ++i)
      if (bright[i] < bmin) bmin = bright[i], best = int(i);
    if (best >= 0 && bmin < med - 6.0f) {
      // The darkest column, refined by a parabola.
      const size_t i = size_t(best);
      float d = 0;
      if (i >= 1 && i + 1 < bright.size()) {
        const float l = bright[i - 1], r = bright[i + 1], m0 = bright[i], den = l - 2 * m0 + r;
        if (den > 1e-3f) d = std::clamp(0.5f * (l - r) / den, -0.5f, 0.5f);
      }
      tip_x = float(xa) + float(i) + 0.5f + d;
    }
    if (dbg) {
      std::fprintf(stderr, "seam: xc=%.2f med=%.1f bmin=%.1f -> tip_x=%.2f (photo %.2f)\n", xc_crop, med, bmin, tip_x,
                   tip_x + float(c.ox));
      for (size_t i = 0; i < bright.size(); ++i) std::fprintf(stderr, " %d:%.0f", int(xa + int(i) + c.ox), bright[i]);
      std::fprintf(stderr, "\n");
    }
    return tip_x;
  }

  // One row: texture, seam and tip (the median incisal edge within 0.04 D of
  // the seam); found only when at least 2 columns give an edge.
  void make_row(const cv::Mat& m, bool upper, TeethRow& row) const {
    row_texture(m, row);
    if (row.tooth_pixels == 0) return;
    const float tip_x = seam_x(m, upper);
    std::vector<float> edges;
    const float band = std::max(2.0f, 0.04f * D);
    for (int x = 0; x < c.w; ++x) {
      if (std::fabs(float(x) + 0.5f - tip_x) > band) continue;
      const float e = incisal_edge(m, Lr, x, upper);
      if (!std::isnan(e)) edges.push_back(e);
    }
    if (edges.size() < 2) return;
    row.found = true;
    row.tip = {tip_x + float(c.ox), quantile(edges, 0.5f) + float(c.oy)};
  }
};

}  // namespace

TeethExtraction extract_teeth(const TeethInput& in, const ExtractOptions& opt) {
  const std::string name = file_name(in);
  TeethExtraction ex = read_landmarks(in, opt, name);
  eye_unit(name, ex);
  const auto& P = ex.landmarks;
  const float D = ex.eye_distance_px;
  const Crop c = mouth_box(P, D, in.image, name);
  Extractor x{in.image, name, D, c, std::getenv("IM_TEETH_DEBUG"), ex.centre_x - float(c.ox)};
  const cv::Mat teeth = x.classify(P);
  x.fit_split(x.split_candidates(teeth), ex);
  cv::Mat up, lo;
  x.split_rows(teeth, ex, up, lo);
  x.make_row(up, true, ex.upper);
  x.make_row(lo, false, ex.lower);
  if (!ex.upper.found)
    throw InputError(where(name, "teeth",
                           "no teeth found between the lips (no upper incisors near the mouth's centre line)"));
  if (ex.lower.tooth_pixels < std::max(x.min_area, int(0.08f * float(ex.upper.tooth_pixels)))) ex.lower.found = false;
  return ex;
}

Rgba8Image draw_overlay(const Rgba8Image& photo, const TeethExtraction& ex) {
  cv::Mat m(photo.height, photo.width, CV_8UC4, const_cast<uint8_t*>(photo.px.data()));
  cv::Mat o = m.clone();  // RGBA order: colours below are (R, G, B, A)
  auto pt = [](glm::vec2 p) {
    return cv::Point(int(std::lround((p.x - 0.5f) * 16)), int(std::lround((p.y - 0.5f) * 16)));
  };
  const int sc = std::max(1, int(std::lround(std::max(photo.width, photo.height) / 600.0)));
  const cv::Scalar green(0, 255, 0, 255), yellow(255, 255, 0, 255), cyan(0, 255, 255, 255), magenta(255, 0, 255, 255),
      red(255, 0, 0, 255), blue(40, 80, 255, 255);
  for (const auto& p : ex.landmarks) cv::circle(o, pt(p), 2 * 16, green, cv::FILLED, cv::LINE_AA, 4);
  for (glm::vec2 e : {ex.eye_right, ex.eye_left}) cv::circle(o, pt(e), 5 * 16, yellow, sc, cv::LINE_AA, 4);
  if (ex.landmarks.size() >= 68) {
    float lx = 1e30f, ly = 1e30f, hx = -1e30f, hy = -1e30f;
    for (int i = 48; i < 68; ++i) {
      lx = std::min(lx, ex.landmarks[size_t(i)].x), hx = std::max(hx, ex.landmarks[size_t(i)].x);
      ly = std::min(ly, ex.landmarks[size_t(i)].y), hy = std::max(hy, ex.landmarks[size_t(i)].y);
    }
    cv::rectangle(o, cv::Point(int(lx), int(ly)), cv::Point(int(hx), int(hy)), cyan, sc);
  }
  std::vector<cv::Point> line;
  for (size_t i = 0; i < ex.split.size(); ++i)
    line.push_back(pt({float(ex.split_x0) + float(i) + 0.5f, ex.split[i]}));
  if (line.size() >= 2) cv::polylines(o, std::vector<std::vector<cv::Point>>{line}, false, magenta, sc, cv::LINE_AA, 4);
  auto cross = [&](glm::vec2 p, const cv::Scalar& col) {
    const float r = 6.0f * float(sc);
    cv::line(o, pt(p - glm::vec2(r, 0)), pt(p + glm::vec2(r, 0)), col, sc, cv::LINE_AA, 4);
    cv::line(o, pt(p - glm::vec2(0, r)), pt(p + glm::vec2(0, r)), col, sc, cv::LINE_AA, 4);
  };
  if (ex.upper.found) cross(ex.upper.tip, red);
  if (ex.lower.found) cross(ex.lower.tip, blue);
  Rgba8Image out(photo.width, photo.height);
  std::copy(o.data, o.data + out.px.size(), out.px.begin());
  return out;
}

}  // namespace im::teeth
