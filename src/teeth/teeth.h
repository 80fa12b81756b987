// Teeth extraction from one frontal photo (paper 5.1.1, method.md "Teeth"):
// face landmarks (dlib's 68-point shape predictor, or the user's landmark
// file), eye-distance normalisation, mean shift (OpenCV
// pyrMeanShiftFiltering) to separate the upper from the lower teeth, and the
// centre tips of the upper and lower incisors.
//
// Conventions: photo pixel coordinates, origin at the image's top-left
// corner, pixel (i, j) has its centre at (i + 0.5, j + 0.5) (as the teeth
// landmark sidecar, formats/teeth.h). Image right is the subject's left
// (+X of the animation), image down is -Y.
#pragma once
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "formats/teeth.h"

namespace im::teeth {

// One row of teeth as cut from the photo.
struct TeethRow {
  bool found = false;
  // The row's texture: the photo's pixels inside `rect`, alpha 255 on tooth
  // pixels and 0 elsewhere (lips, gums, the dark gap, the other row).
  Rgba8Image texture;
  // The texture's rectangle in photo pixels: [x0, x1) x [y0, y1), integers.
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  // The centre tip of the incisors (photo pixels): for the upper row the
  // lowest tooth point near the mouth's centre line, for the lower row the
  // highest.
  glm::vec2 tip{0};
  int tooth_pixels = 0;
};

struct TeethExtraction {
  int width = 0, height = 0;                 // the photo's size
  std::vector<glm::vec2> landmarks;          // 68 iBUG points (photo pixels)
  bool landmarks_detected = false;           // true: from dlib; false: from the file
  glm::vec2 eye_right{0}, eye_left{0};       // centres of points 36-41 and 42-47
  float eye_distance_px = 0;                 // |eye_left - eye_right|; 1 eye unit
  // The split between the rows: for each column x of the mouth box, the row
  // y (photo pixels) of the boundary; split_y is its value at the centre line.
  int split_x0 = 0;                          // column of split[0]
  std::vector<float> split;
  float split_y = 0;
  float centre_x = 0;                        // the mouth's centre line (photo x)
  TeethRow upper, lower;
};

struct ExtractOptions {
  // dlib's model; used only when no landmarks are given.
  std::filesystem::path predictor = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
};

// Landmarks of the largest frontal face dlib finds (HOG detector + the
// 68-point predictor). Throws InputError "FILE: landmarks: no face found
// ..." when there is none, and for a missing or unreadable predictor.
std::vector<glm::vec2> detect_face_landmarks(const Rgba8Image& image, const std::filesystem::path& image_path,
                                             const std::filesystem::path& predictor);

// The same, or nullopt when dlib finds no face (a missing or unreadable
// predictor still throws).
std::optional<std::vector<glm::vec2>> find_face_landmarks(const Rgba8Image& image,
                                                          const std::filesystem::path& image_path,
                                                          const std::filesystem::path& predictor);

// The whole extraction. `in.points` empty: the landmarks are detected.
// Throws InputError "FILE: teeth: ..." when no teeth can be found (no upper
// row: never guessed). A missing lower row is not an error: lower.found is
// false (the real photo of issue 5 shows only the upper teeth).
TeethExtraction extract_teeth(const TeethInput& in, const ExtractOptions& opt = {});

// The debug overlay: the photo with the 68 landmarks, the eye centres, the
// mouth box, the split line and both tips drawn on it.
Rgba8Image draw_overlay(const Rgba8Image& photo, const TeethExtraction& ex);

}  // namespace im::teeth
