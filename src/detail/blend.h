// Overlap blending (method.md): each output pixel is the weighted mean of the
// selected patches covering it, weight w(x) w(y), w = 1,2,3,3,2,1 over the
// patch's 6 pixels. Pixels covered by no searched patch keep the input value.
#pragma once
#include <vector>

#include "core/image.h"
#include "detail/grid.h"
#include "mouthdb/mouth_db.h"

namespace im {

constexpr int kBlendWeight[6] = {1, 2, 3, 3, 2, 1};

// CPU reference. Per channel R, G, B: out = floor((sum w*v + W/2) / W) with
// W = sum of weights (integer arithmetic, exact); alpha is kept from `input`.
// `covered` (optional) receives width*height bytes, 1 where a patch covers.
// `shift` (DetailOptions::shift_patches): each patch's values move by the
// mean of its query patch in `input` minus its own mean, per channel (Sq, Sc
// the 36 pixels' sums): out = floor((sum w (36 v + Sq - Sc) + 18 W) / (36 W))
// clamped to [0, 255] (integers, exact).
Rgba8Image blend_patches_cpu(const Rgba8Image& input, const MouthDbView& db,
                             const std::vector<NnfEntry>& nnf, std::vector<uint8_t>* covered = nullptr,
                             bool shift = false);

}  // namespace im
