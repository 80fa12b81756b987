// The synthetic speaker's teeth photo (method.md "Inputs" 2, "Teeth (paper
// 5.1)"): a frontal, photo-like image of the speaker's face with the lips
// parted wide and both rows of teeth showing, plus the 68 face landmarks that
// match what is drawn and the ground truth of the incisor tips.
//
// Coordinates are continuous pixel coordinates: origin at the top-left corner
// of the image, x to the right, y down; pixel (i, j) covers [i, i+1) x [j, j+1),
// so its centre is (i + 0.5, j + 0.5). Landmarks are in the iBUG 300-W / dlib
// 68-point order, "left" meaning the image's left (the subject's right):
//   0-16 jaw (0 at the image-left temple, 8 the chin), 17-21 image-left brow
//   (outer to inner), 22-26 image-right brow (inner to outer), 27-30 nose
//   bridge (top to tip), 31-35 nostril base (left to right, 33 the centre),
//   36-41 image-left eye (36 outer corner, 37-38 upper lid, 39 inner corner,
//   40-41 lower lid), 42-47 image-right eye (42 inner corner, 43-44 upper lid,
//   45 outer corner, 46-47 lower lid), 48-59 outer lip (48 left corner, 51
//   top centre, 54 right corner, 57 bottom centre), 60-67 inner lip, the
//   contour of the opening around the teeth (60 left corner, 62 top centre,
//   64 right corner, 66 bottom centre).
// Everything is deterministic in the seed (synth/rng.h only).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "synth/speaker.h"

namespace im::synth {

struct TeethPhoto {
  Rgba8Image image;                           // opaque RGBA
  std::vector<std::array<float, 2>> points;   // 68, iBUG/dlib order (see above)
  std::array<float, 2> upper_tip{};           // upper central incisors' incisal edge at the midline
  std::array<float, 2> lower_tip{};           // lower central incisors' incisal edge at the midline
  float split_y = 0;                          // y of the middle of the dark gap between the rows (midline)
};

// A photo of `width` x `height` pixels (the face is laid out for 600x800 and
// scaled to fit; at least 120x160). At 600x800 the mouth is about 225 px wide,
// the opening about 85 px high, the gap between the incisors 5-8 px.
TeethPhoto make_teeth_photo(uint64_t seed, const Speaker& sp, int width = 600, int height = 800);

// The landmarks sidecar (src/formats/teeth.h documents the format):
// {"format": "innermouth-teeth-landmarks", "version": 1, "image": image_file,
//  "width": W, "height": H, "scheme": "ibug68", "points": [[x, y], ...68],
//  "upper_incisor_tip": [x, y], "lower_incisor_tip": [x, y], "split_y": y}
// (the last three are optional ground truth; loaders ignore them).
std::string teeth_landmarks_json(const TeethPhoto& photo, const std::string& image_file);

}  // namespace im::synth
