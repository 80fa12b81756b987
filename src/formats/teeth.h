// Loaders for the teeth photo with its landmarks (method.md "Inputs" 2) and
// the inner mouth wall texture ("Inputs" 6).
//
// Teeth landmarks sidecar (JSON, UTF-8, at most 4 MiB):
//   {"format": "innermouth-teeth-landmarks",  required, exactly this string
//    "version": 1,                            required, the integer 1
//    "image": "teeth.png",                    optional; when present, its file
//                                             name (last path component) must
//                                             equal the given image's file name
//                                             (directories are not compared, so
//                                             the sidecar may be moved with it)
//    "width": 600, "height": 800,             required, must equal the image's size
//    "scheme": "ibug68",                      required, exactly this string
//    "points": [[x, y], ... 68 pairs]}        required: finite numbers in the
//                                             iBUG 300-W / dlib 68-point order,
//                                             pixel coordinates with the origin at
//                                             the image's top-left corner (pixel
//                                             (i, j) has its centre at (i+0.5, j+0.5)),
//                                             each within [0, width] x [0, height];
//                                             the eye of points 36-41 must lie left
//                                             of the eye of points 42-47, their
//                                             centres at least 4 px apart.
// Other keys are ignored; the synthetic speaker (synth/teeth_photo.h) also
// writes "upper_incisor_tip", "lower_incisor_tip" ([x, y]) and "split_y" as
// ground truth, optional and unused by the loader.
//
// Every problem is one line "FILE: FIELD: what was expected" (InputError).
#pragma once
#include <array>
#include <filesystem>
#include <vector>

#include "core/image.h"
#include "core/problems.h"

namespace im {

constexpr int kMinTeethImageSide = 32;
constexpr int kMinWallSide = 16;
// The wall is tiled over the inner mouth: 4096 a side is ample, and bounds
// its decode (64 MB of RGBA) before any pixel is read.
constexpr int kMaxWallSide = 4096;
constexpr int kTeethLandmarkCount = 68;

struct TeethInput {
  Rgba8Image image;
  std::vector<std::array<float, 2>> points;  // 68 (iBUG order), or empty when no landmarks file was given
  std::filesystem::path image_path;
};

// Reads the teeth photo and, when `landmarks` is not empty, its landmarks
// sidecar. An empty `landmarks` leaves points empty (the caller detects them).
// Throws InputError on the first problem.
TeethInput load_teeth(const std::filesystem::path& image, const std::filesystem::path& landmarks);

// Same checks, every problem recorded in `problems` (kCollectAll mode; in
// kThrowFirst mode the first one throws). Returns true when there was none.
// The same landmark file for any face image (a frame of `restore`): the 68
// points, checked against `img`'s size; `image` names the image in messages.
std::vector<std::array<float, 2>> load_face_landmarks(const std::filesystem::path& landmarks,
                                                      const std::filesystem::path& image, const Rgba8Image& img);

bool check_teeth(const std::filesystem::path& image, const std::filesystem::path& landmarks, Problems& problems);

// Reads the wall texture: any image read_image accepts, at least 16x16.
// Alpha is ignored (set to 255). Throws InputError.
Rgba8Image load_wall(const std::filesystem::path& path);
bool check_wall(const std::filesystem::path& path, Problems& problems);

}  // namespace im
