// The mouth database's frame meets a rendered or filmed frame: the 2-D
// similarity that puts a mouth seen in a frame where the database's images
// have theirs (mouthdb/mouth_db.h MouthFrame: the rest mouth's centre and
// half width, from the manifest), the crop into that frame and the paste
// back. Used by every stage that hands a frame's mouth to Detailization
// (preview, render) and by nothing below them.
//
// Pixel convention: pixel (x, y) covers [x, x + 1) x [y, y + 1); its centre is
// (x + 0.5, y + 0.5). Matrices are homogeneous 3x3, column-major as glm.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"
#include "mouthdb/mouth_db.h"

namespace im::composite {

// A 2-D similarity between frame pixels and mouth-database pixels.
struct MouthAlign {
  int db_width = 241, db_height = 201;
  glm::mat3 to_db{1}, to_frame{1};
  glm::vec2 centre_px{0};  // the mouth centre in the frame
  float scale = 1;         // database pixels per frame pixel
  float roll_rad = 0;      // image rotation undone
};

// The similarity for a mouth whose centre projects to `centre_px`, whose rest
// half width spans `half_width_px` frame pixels at that depth and whose head
// is rolled by `roll_rad` in the image (the head's up axis, projected, makes
// this angle with the image's up, clockwise positive): the centre goes to
// frame.mouth_centre, the half width becomes frame.mouth_half_width and the
// roll is undone:
//   to_db = T(mouth_centre) S(scale) R(-roll) T(-centre_px),
//   scale = mouth_half_width / max(1e-6, half_width_px).
MouthAlign align_mouth(glm::vec2 centre_px, float half_width_px, float roll_rad, const MouthFrame& frame,
                       int db_width, int db_height);

// The frame's colour (or any RGBA image of the frame's size) resampled into
// the mouth database's frame (bilinear, border replicated), and a mask
// (nearest, zero outside).
Rgba8Image crop_to_db(const Rgba8Image& frame, const MouthAlign& a);
std::vector<uint8_t> crop_mask_to_db(const std::vector<uint8_t>& mask, int width, int height, const MouthAlign& a);

// The way back: `db_image` (in the mouth database's frame, e.g. what
// Detailization made of crop_to_db's output) resampled into the frame
// (bilinear, through to_db) and written over `frame` where `db_mask`
// (resampled by nearest neighbour) is above 127; elsewhere the frame is
// unchanged. Throws InputError when the sizes are not the database's.
Rgba8Image paste_from_db(const Rgba8Image& frame, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                         const MouthAlign& a);

}  // namespace im::composite
