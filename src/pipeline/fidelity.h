// Fidelity of the synthesis to the speaker's teeth (issue 14 point 1):
// per frame, over the tooth pixels (raster object ids 2 and 3, the upper and
// lower rows, inside the inner-mouth mask), the mean CIE L*a*b* of the output
// against that of the raster (the speaker's teeth photo as the raster pass
// drew it) and of the teeth photo itself; and a seam score: the mean
// gradient magnitude of luminance over the mask's boundary band in the
// output, over the same in the raster.
//
// Conventions:
// - Lab: OpenCV's 8-bit sRGB conversion (D65), rescaled to L* in [0, 100] and
//   a*, b* centred on 0; a set's colour is the mean of its pixels' Lab.
// - Delta E: CIE 1976, the Euclidean distance of two mean Labs.
// - The frame's pixels, full size (the user's view; the figures were
//   taken in the database frame, which only resamples them).
// - Boundary band: the pixels with a 4-neighbour on the other side of the
//   mask (> 127), dilated by one pixel (3x3): about 4 px wide. Gradient: the
//   central differences of Rec. 601 luminance, magnitude sqrt(gx^2 + gy^2),
//   0 on the frame's border.
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "detail/detail.h"
#include "detail/grid.h"
#include "mouthdb/mouth_db.h"
#include "teeth/teeth.h"

namespace im::pipeline {

struct LabMean {
  double L = 0, a = 0, b = 0;
  int64_t pixels = 0;
};
// The mean Lab of `img` where `select` > 127 (width * height bytes), or of
// every pixel whose alpha >= 128 when `select` is null.
LabMean mean_lab(const Rgba8Image& img, const std::vector<uint8_t>* select);
double delta_e76(const LabMean& x, const LabMean& y);

// The mean luminance gradient magnitude over the mask's boundary band, and
// the band's size.
struct Seam {
  double gradient = 0;
  int64_t pixels = 0;
};
Seam seam_gradient(const Rgba8Image& img, const std::vector<uint8_t>& mask);

struct Fidelity {
  LabMean output, raster;     // over the tooth pixels
  double de_raster = 0;       // Delta E76, output against raster
  double dl_raster = 0, da_raster = 0, db_raster = 0;  // output minus raster
  double de_photo = -1, da_photo = 0;  // against the teeth photo (when given: photo.pixels > 0)
  Seam seam_output, seam_raster;
  double seam_ratio = 0;      // seam_output / seam_raster (0 when the raster's is 0)
};
// `ids`: the raster's object ids (preview/scene.h: 2, 3 the teeth rows);
// `mask`: the inner-mouth mask; `photo`: the teeth photo's mean Lab.
Fidelity fidelity(const Rgba8Image& raster, const Rgba8Image& output, const std::vector<uint32_t>& ids,
                  const std::vector<uint8_t>& mask, const LabMean& photo);

// The tooth pixels of a frame with object ids (preview/scene.h: 2 and 3,
// the two rows) inside the mask (> 127): 255 there, else 0. `ids` one value
// a pixel (uint8_t or uint32_t).
template <class Id>
std::vector<uint8_t> tooth_pixels(const std::vector<Id>& ids, const std::vector<uint8_t>& mask) {
  std::vector<uint8_t> t(ids.size(), 0);
  for (size_t i = 0; i < ids.size() && i < mask.size(); ++i) t[i] = (ids[i] == 2 || ids[i] == 3) && mask[i] > 127 ? 255 : 0;
  return t;
}

// The same over a given selection of tooth pixels (`teeth` > 127).
Fidelity fidelity_over(const Rgba8Image& raster, const Rgba8Image& output, const std::vector<uint8_t>& teeth,
                       const std::vector<uint8_t>& mask, const LabMean& photo = {});

// Tooth pixels of a frame without object ids (a real photo): the mask's
// pixels whose L* >= 55 and chroma sqrt(a*^2 + b*^2) <= 25 (bright and
// unsaturated: not lips, gums, tongue or the dark cavity).
std::vector<uint8_t> bright_teeth(const Rgba8Image& img, const std::vector<uint8_t>& mask);

// The teeth photo's mean Lab over its extracted tooth pixels (both rows'
// textures, alpha >= 128).
LabMean teeth_photo_lab(const teeth::TeethExtraction& ex);

// Where the colour goes (issue 14 point 2), in the database's frame, over
// the tooth pixels (`ids` 2 or 3 inside the mask):
// - raster: the query (the raster's crop) itself;
// - choice: each pixel taken from ONE selected patch, the one whose centre is
//   nearest (ties: the first in the field's order), shifted as the blend
//   shifts it (DetailOptions::shift_patches): what the patch choice alone
//   gives, before any blending;
// - blend: blend_patches_cpu (the Detailization output without Poisson);
// - output: the caller's final image (`output`).
// choice - raster is the patch choice's share, blend - choice the blend's,
// output - blend the Poisson step's.
// The boundary: the pixels q outside Omega (the region the Detailer solves
// on, detail/poisson.h seamless_region_band) with a 4-neighbour inside it,
// each given the class of its inside neighbours (tooth before tongue before
// wall; "other" when none is one of those, e.g. a grown band's face pixels).
// Per class: the mean Lab of the frame f* and of the guide g over its q (the
// mismatch h_q = f*_q - g_q the Poisson step spreads), and the class's own
// part of the Poisson step on the teeth: the solve (CPU reference) with only
// this class's boundary mismatch kept (the others' q set to g), its teeth's
// mean Lab minus the blend's. The solve is linear in the boundary values, so
// the parts add up to the whole step (up to Lab's non-linearity and 8-bit
// rounding).
struct BoundaryPart {
  int64_t pixels = 0;
  LabMean frame, guide;        // over the class's boundary pixels q
  double teeth_dl = 0, teeth_da = 0, teeth_db = 0;  // its part of the Poisson step on the teeth
};
struct ColourBreakdown {
  LabMean raster, choice, blend, output;  // over the tooth pixels
  // The whole Poisson step as the CPU reference makes it (all classes), on the teeth.
  double poisson_dl = 0, poisson_da = 0, poisson_db = 0;
  static constexpr const char* kClassNames[4] = {"tooth", "tongue", "wall", "other"};
  BoundaryPart boundary[4];
};
// `query`, `mask` (> 127 inside), `ids` (object ids, preview/scene.h, one
// byte a pixel), `nnf` (the frame's field) and `output`: the database's
// size. With opt.seamless false the boundary parts are left empty.
ColourBreakdown colour_breakdown(const Rgba8Image& query, const std::vector<uint8_t>& mask,
                                 const std::vector<uint8_t>& ids, const MouthDbView& db,
                                 const std::vector<NnfEntry>& nnf, const Rgba8Image& output, const DetailOptions& opt);

}  // namespace im::pipeline
