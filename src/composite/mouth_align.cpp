#include "composite/mouth_align.h"

#include <algorithm>
#define GLM_ENABLE_EXPERIMENTAL  // glm/gtx: the 2-D translate, rotate and scale
#include <glm/gtx/matrix_transform_2d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"

namespace im::composite {

namespace {

// OpenCV's warpAffine maps integer pixel indices; ours are pixel centres at
// +0.5: M_cv = T(-0.5) * M * T(+0.5).
cv::Mat cv_affine(const glm::mat3& m) {
  const glm::mat3 c = glm::translate(glm::mat3(1.0f), glm::vec2(-0.5f)) * m *
                      glm::translate(glm::mat3(1.0f), glm::vec2(0.5f));
  cv::Mat a(2, 3, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) a.at<double>(r, k) = double(c[k][r]);
  return a;
}

}  // namespace

MouthAlign align_mouth(glm::vec2 centre_px, float half_width_px, float roll_rad, const MouthFrame& frame,
                       int db_width, int db_height) {
  MouthAlign a;
  a.db_width = db_width;
  a.db_height = db_height;
  a.centre_px = centre_px;
  a.scale = frame.half_width / std::max(1e-6f, half_width_px);
  a.roll_rad = roll_rad;
  glm::mat3 m = glm::translate(glm::mat3(1.0f), glm::vec2(frame.centre_x, frame.centre_y));
  m = glm::scale(m, glm::vec2(a.scale));
  m = glm::rotate(m, -a.roll_rad);
  a.to_db = glm::translate(m, -centre_px);
  a.to_frame = glm::inverse(a.to_db);
  return a;
}

Rgba8Image crop_to_db(const Rgba8Image& frame, const MouthAlign& a) {
  Rgba8Image out(a.db_width, a.db_height);
  cv::Mat src(frame.height, frame.width, CV_8UC4, const_cast<uint8_t*>(frame.px.data()));
  cv::Mat dst(a.db_height, a.db_width, CV_8UC4, out.px.data());
  cv::warpAffine(src, dst, cv_affine(a.to_frame), dst.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return out;
}

std::vector<uint8_t> crop_mask_to_db(const std::vector<uint8_t>& mask, int width, int height, const MouthAlign& a) {
  std::vector<uint8_t> out(size_t(a.db_width) * a.db_height);
  cv::Mat src(height, width, CV_8UC1, const_cast<uint8_t*>(mask.data()));
  cv::Mat dst(a.db_height, a.db_width, CV_8UC1, out.data());
  cv::warpAffine(src, dst, cv_affine(a.to_frame), dst.size(), cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

Rgba8Image paste_from_db(const Rgba8Image& frame, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                         const MouthAlign& a) {
  if (db_image.width != a.db_width || db_image.height != a.db_height ||
      db_mask.size() != size_t(a.db_width) * a.db_height)
    throw InputError("paste_from_db: the image and mask must be the mouth database's size (" +
                     std::to_string(a.db_width) + "x" + std::to_string(a.db_height) + ")");
  Rgba8Image back(frame.width, frame.height);
  std::vector<uint8_t> m(size_t(frame.width) * frame.height);
  cv::Mat src(a.db_height, a.db_width, CV_8UC4, const_cast<uint8_t*>(db_image.px.data()));
  cv::Mat dst(frame.height, frame.width, CV_8UC4, back.px.data());
  cv::warpAffine(src, dst, cv_affine(a.to_db), dst.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  cv::Mat msrc(a.db_height, a.db_width, CV_8UC1, const_cast<uint8_t*>(db_mask.data()));
  cv::Mat mdst(frame.height, frame.width, CV_8UC1, m.data());
  cv::warpAffine(msrc, mdst, cv_affine(a.to_db), mdst.size(), cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  Rgba8Image out = frame;
  for (size_t i = 0; i < m.size(); ++i)
    if (m[i] > 127) std::copy(back.px.begin() + i * 4, back.px.begin() + i * 4 + 4, out.px.begin() + i * 4);
  return out;
}

}  // namespace im::composite
