// Synthetic tongue set database (issue 3): for each of the 149 combinations
// a sequence of frontal RGBA tongue images (tongue separated by alpha, soft
// edge) in three parts, transit in (3-5 frames), peak (2-4 frames for each
// pattern whose tongue is visible: C, A, B) and transit out (3-5 frames).
//
// The images are drawn so that the pose rules of paper 5.2.4 read them the
// way the phonetics says:
//  - depth: the mean Rec.601 luma of the tongue pixels (alpha > 127). Every
//    frame is rendered, then its diffuse gain is solved so that this mean
//    hits the pose's target: the tongue at rest behind the teeth (the C/D
//    ends, the end of a B fade) about 56-60, A(e) ~110, A(te) ~118,
//    A(re) ~96 (curled: the darker underside faces the camera), A(je) ~102
//    (the body high and wide), A(θe) ~134 (tip between the teeth: the
//    brightest). B patterns start at their consonant's pose and fade toward
//    the rest pose; transit frames interpolate (smoothstep) between poses.
//  - height: the brightest tongue pixel is the tip (a wet highlight sits on
//    it, the surface texture fades out around it): high for te / re, mid
//    for θe, low-mid for e and je, low at rest.
// Deterministic: only synth/rng.h; the same seed gives the same bytes for
// any number of threads.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "synth/speaker.h"
#include "tonguedb/tongue_db.h"

namespace im::synth {

constexpr int kTongueWidth = 128;
constexpr int kTongueHeight = 96;

// Called after each combination is finished with (done, 149); calls are
// serialised but may come from worker threads.
using TongueProgress = std::function<void(int done, int total)>;

// All 149 sets in phon::all_combinations() order, files named by
// tongue_default_file() (c000/in-00.png ...), dir empty. threads <= 0: the
// hardware's (at most 8).
TongueDb make_tongue_db(uint64_t seed, const Speaker& sp, int threads = 0, const TongueProgress& progress = {});

// Only the given combinations (indices into phon::all_combinations(), in the
// given order): each set's images are byte-identical to that set in
// make_tongue_db's output (for tests and previews). progress counts these
// sets. Throws std::out_of_range for an index outside 0..148.
TongueDb make_tongue_sets(uint64_t seed, const Speaker& sp, const std::vector<int>& combinations, int threads = 0,
                          const TongueProgress& progress = {});

}  // namespace im::synth
