// The crop of a frame's mouth into the mouth database's frame and the paste
// back, specified to the bit: plain C++ references of the Vulkan kernels in
// composite/mouth_warp_vk.h (shaders/mouth_crop.comp, mouth_paste.comp),
// which compute the same bytes. (composite/mouth_align.h's OpenCV
// crop_to_db / paste_from_db are the older, loosely specified versions.)
//
// Conventions (as mouth_align.h): pixel (x, y) covers [x, x + 1) x [y, y + 1),
// its centre is (x + 0.5, y + 0.5); MouthAlign::to_db maps frame pixel
// coordinates to database pixel coordinates, to_frame the other way.
//
// Mapping a pixel centre. For an output pixel (x, y) and the matrix M
// (glm column-major, M[col][row]) the source point p is computed in float
// (IEEE single, round to nearest, no fused multiply-add), in exactly this
// order:
//   cx = float(x) + 0.5f,  cy = float(y) + 0.5f
//   p.x = (M[0][0] * cx + M[1][0] * cy) + M[2][0]
//   p.y = (M[0][1] * cx + M[1][1] * cy) + M[2][1]
// (each * and + rounded separately: M[0][0]*cx, then M[1][0]*cy, their sum,
// then + M[2][0]). The sample position in pixel-index coordinates is
// s = p - 0.5f (one float subtraction per coordinate). mouth_warp.cpp is
// compiled with -ffp-contract=off so the compiler cannot fuse these; the
// shaders mark them `precise`. The matrix must be finite (and its products
// with pixel centres not denormal, which a GPU may flush to zero; similarity
// matrices of real alignments are far from that).
//
// The filter: bilinear with 8-bit fixed-point weights (steps of 1/256 of a
// pixel). Per coordinate, in float then integers:
//   s' = min(max(s, -2), float(size) + 1)  (changes no result: beyond it both
//                                           taps are outside the image)
//   i0 = int(floor(s')),  f = s' - floor(s'),  v = f * 256 (exact)
//   fi = int(v), plus 1 when v - float(int(v)) >= 0.5 (round half up, exact,
//   no rounding-mode dependence), clamped to 0..256.
// f is exact for s' >= -1; for s' in (-1, 0) it is s' + 1 rounded to float
// and can round up to 1.0 (s' within 2^-25 below 0): then fi = 256 and the
// weight moves to the next tap, as it should.
// Taps (i0, j0), (i0+1, j0), (i0, j0+1), (i0+1, j0+1) with weights
//   w00 = (256-fx)(256-fy), w10 = fx(256-fy), w01 = (256-fx)fy, w11 = fx fy
// (they sum to 65536), and per channel
//   value = (w00 c00 + w10 c10 + w01 c01 + w11 c11 + 32768) >> 16,
// unsigned 32-bit, so value is in 0..255. Colour taps outside the image are
// the nearest edge pixel (border replicate: the index clamped to
// 0..size-1); mask taps outside the database image count as 0.
#pragma once
#include <cstdint>
#include <vector>

#include "composite/mouth_align.h"
#include "core/image.h"

namespace im::composite {

// The frame's colour (all 4 channels) resampled into the database's frame:
// a.db_width x a.db_height pixels. Output pixel (x, y) samples the frame at
// s = to_frame * (x + 0.5, y + 0.5, 1) - 0.5 with the filter above, border
// replicated. With scale 1, no roll and an integer offset (to_frame a pure
// integer translation) every output pixel is a frame pixel, byte for byte.
// Throws InputError when the frame is empty or its pixel buffer does not
// match its size, or the database size is not positive.
Rgba8Image crop_ref(const Rgba8Image& frame, const MouthAlign& a);

// A frame mask (w * h bytes) in the database's frame, nearest neighbour:
// output pixel (x, y) takes the frame pixel containing
// p = to_frame * (x + 0.5, y + 0.5, 1), i.e. (floor(p.x), floor(p.y)); 0 when
// p is outside [0, w) x [0, h); else 255 where that mask byte is > 127 and 0
// otherwise. a.db_width * a.db_height bytes. Throws InputError when
// mask.size() != w * h (w, h >= 0; an empty mask gives all zeros) or the
// database size is not positive.
std::vector<uint8_t> crop_mask_ref(const std::vector<uint8_t>& mask, int w, int h, const MouthAlign& a);

struct PasteResult {
  Rgba8Image frame;            // the raster with the database image pasted in
  std::vector<uint8_t> alpha;  // width * height bytes, 0..255: the paste mask (0 = the raster's pixel)
};

// The way back: `db_image` (the database's frame, e.g. what Detailization
// made of crop_ref's output) pasted into `raster` (the frame) under a soft
// version of `db_mask`. For every frame pixel (x, y):
//   q = to_db * (x + 0.5, y + 0.5, 1) - 0.5   (as above, then - 0.5f)
//   alpha  = the filter at q over m = (db_mask > 127 ? 255 : 0), taps
//            outside the database image counted as 0 (not replicated),
//            so alpha is in 0..255;
//   colour = the filter at q over db_image (border replicated);
//   out.c  = (raster.c * (255 - alpha) + colour.c * alpha + 127) / 255
//            for c = R, G, B (unsigned 32-bit, integer division); this is
//            raster.c + round(alpha * (colour.c - raster.c) / 255) exactly
//            (raster.c * 255 / 255 is exact, the numerator is >= 0 and a
//            quotient by 255 is never a tie), so it lies between raster.c
//            and colour.c;
//   out.a  = raster.a.
// Where alpha == 0 the output pixel is the raster's, byte for byte; where
// alpha == 255 it is colour (with the raster's alpha).
//
// The soft edge: alpha ramps from 255 at the centres of the masked
// database pixels on the mask's edge to 0 at the centres of the unmasked
// pixels next to them: over one database pixel, i.e. 1 / a.scale frame
// pixels. Those unmasked pixels are the Poisson solve's one-pixel boundary
// ring (outside Omega the solve keeps the crop's own values, f = f*;
// detail/poisson.h), so the ramp is no wider than that ring: the blend runs
// from the seamless solution to the raster's own resampled pixels.
//
// The footprint: a frame pixel can differ from the raster (alpha > 0) only
// if its q lies within 1 database pixel (Chebyshev distance < 1, in
// pixel-index coordinates) of a masked database pixel, i.e. its centre is
// within sqrt(2) / a.scale frame pixels of the centre of a masked database
// pixel mapped into the frame.
//
// Throws InputError when the raster is empty or its pixel buffer does not
// match its size, or db_image / db_mask are not a.db_width x a.db_height.
PasteResult paste_ref(const Rgba8Image& raster, const Rgba8Image& db_image, const std::vector<uint8_t>& db_mask,
                      const MouthAlign& a);

// A rectangle of frame pixels: x0 <= x < x0 + w, y0 <= y < y0 + h.
struct PixelBox {
  int x = 0, y = 0, w = 0, h = 0;
  bool empty() const { return w <= 0 || h <= 0; }
};

// A box of the width x height frame outside which paste_ref with this
// `db_mask` (a.db_width * a.db_height bytes) gives alpha 0 and the raster's
// bytes, for any raster and database image: the pixels whose q (see
// paste_ref) has a filter tap on the bounding box of the masked database
// pixels, i.e. q in [mx0 - 1, mx1 + 1) x [my0 - 1, my1 + 1), found by mapping
// that rectangle's corners back with to_frame, with a margin of 2 frame
// pixels for the float rounding of q and of to_frame against to_db; clipped
// to the frame. Empty when no mask byte is > 127 (or the box misses the
// frame). Throws InputError when db_mask is not the database's size.
PixelBox paste_footprint(const std::vector<uint8_t>& db_mask, const MouthAlign& a, int width, int height);

}  // namespace im::composite
