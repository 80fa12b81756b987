// The argument checks shared by the mouth crop/paste references
// (mouth_warp.cpp) and their Vulkan twins' host functions (mouth_warp_vk.cpp):
// the same InputError for the same bad sizes. `what` names the caller.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "composite/mouth_align.h"
#include "core/error.h"
#include "core/image.h"

namespace im::composite::detail {

inline std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

inline void check_db_size(const MouthAlign& a, const std::string& what) {
  if (a.db_width <= 0 || a.db_height <= 0)
    throw InputError(what + ": the mouth database size must be positive, got " + size_text(a.db_width, a.db_height));
}

// A non-empty image whose pixel buffer matches its size.
inline void check_image(const Rgba8Image& img, const std::string& what, const std::string& name) {
  if (img.width <= 0 || img.height <= 0 || img.px.size() != size_t(img.width) * size_t(img.height) * 4)
    throw InputError(what + ": the " + name + " is empty or its pixels do not match its size (" +
                     size_text(img.width, img.height) + ", " + std::to_string(img.px.size()) + " bytes)");
}

inline void check_crop(const Rgba8Image& frame, const MouthAlign& a, const std::string& what) {
  check_db_size(a, what);
  check_image(frame, what, "frame");
}

inline void check_crop_mask(const std::vector<uint8_t>& mask, int w, int h, const MouthAlign& a,
                            const std::string& what) {
  check_db_size(a, what);
  if (w < 0 || h < 0 || mask.size() != size_t(w) * size_t(h))
    throw InputError(what + ": the mask has " + std::to_string(mask.size()) + " bytes, expected " + size_text(w, h));
}

inline void check_paste(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                        const MouthAlign& a, const std::string& what) {
  check_db_size(a, what);
  check_image(raster, what, "raster");
  const int dw = a.db_width, dh = a.db_height;
  if (db_image.width != dw || db_image.height != dh || db_image.px.size() != size_t(dw) * size_t(dh) * 4)
    throw InputError(what + ": the database image is " + size_text(db_image.width, db_image.height) +
                     ", expected the mouth database's size " + size_text(dw, dh));
  if (db_mask.size() != size_t(dw) * size_t(dh))
    throw InputError(what + ": the database mask has " + std::to_string(db_mask.size()) +
                     " bytes, expected the mouth database's size " + size_text(dw, dh));
}

}  // namespace im::composite::detail
