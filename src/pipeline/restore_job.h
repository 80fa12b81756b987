// `innermouth restore` as a library call (issue 13 point 1): the method on
// real footage, posed from landmarks instead of a glTF rig. Per frame:
//   - landmarks: dlib's 68-point predictor on the largest face, or the
//     user's iBUG-68 file (the teeth-landmarks format, docs/formats.md); on
//     a video, dlib's points smoothed over time (exponential, alpha 0.5 for
//     each point, reset when the face jumps by more than a quarter of the
//     eye distance);
//   - the head pose from them (model/face_pose.h: solvePnP against a generic
//     3D face, pinhole camera of focal max(W, H) px at the image centre) and
//     the jaw angle;
//   - the inner-mouth region: the inner-lip polygon (points 60-67); nothing
//     outside it is ever changed;
//   - the teeth of the teeth photo (issue 5's extraction and ten-layer
//     model, in eye units) placed from that photo's own pose and moved by
//     the frame's skull and jaw, the tongue on its schedule when a timing is
//     given (none otherwise), the wall, rasterised on Vulkan with the
//     frame's camera and composited into the polygon (the dark of the
//     cavity where nothing is drawn);
//   - the crop into the mouth database's frame (centre: the mean of 60-67,
//     half width: half of |p64 - p60|, roll: the eye line's), Multi-view
//     Detailization, the Poisson transition and the paste back of `render`.
// A frame where no face is found or the mouth is shut (an inner-lip polygon
// under `min_mouth_pixels`) is passed through unchanged and listed.
//
// Outputs: OUT/frames/NNNN.png (every frame, restored or passed through),
// OUT/mask/NNNN.png (the inner-lip polygon where restored), OUT/raster/
// NNNN.png (the composite before Detailization), OUT/restore.json (the run:
// inputs, options, per frame its status, landmarks source, pose, jaw, stage
// times; the flicker score of a sequence) and, with `video`, an MP4 at the
// input's frame rate with the input video's audio (or `audio`).
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "detail/detail.h"
#include "detail/search_policy.h"
#include "formats/teeth.h"
#include "model/face_pose.h"
#include "model/teeth_model.h"
#include "mouthdb/mouth_db.h"
#include "phonetics/planner.h"
#include "pipeline/progress.h"
#include "teeth/teeth.h"
#include "tonguedb/schedule.h"
#include "tonguedb/tongue_db.h"

namespace im {
namespace vk {
class Context;
}
}  // namespace im

namespace im::pipeline {

// A teeth photo made ready for restore: extracted, modelled and placed.
struct RestoreTeeth {
  uint64_t id = 0;  // unique in the process: what Restorer caches the drawing under (never the address)
  std::filesystem::path photo;
  teeth::TeethExtraction extraction;
  model::TeethModel model;
  model::TeethPlacement place;
};
// `landmarks` empty: dlib's detector. InputError naming the photo.
std::unique_ptr<RestoreTeeth> load_restore_teeth(const std::filesystem::path& photo,
                                                 const std::filesystem::path& landmarks);
// The same from a photo already in memory (eval resamples it first).
std::unique_ptr<RestoreTeeth> load_restore_teeth(const TeethInput& in);

// The tongue's schedule of a syllable file over at least `frames` frames
// (30 fps): a timing that goes on past them is planned whole (to one second
// after its last syllable starts), the frames showing its beginning.
phon::Plan plan_timing(const std::filesystem::path& syllables, int frames, const TongueDb& db);

// The inner-lip polygon (points 60-67) filled: 255 inside, width * height bytes.
std::vector<uint8_t> inner_lip_mask(const std::vector<glm::vec2>& lm, int width, int height, int* pixels = nullptr);

struct RestoreOptions {
  bool detail = true;
  // Detailization's options (detail/detail.h), when `detail`; the paper's by
  // default: on real photos its transition scores best (Table 6, docs/quality.md).
  DetailOptions chain = paper_detail_options();
  int min_mouth_pixels = 30;  // a shut mouth: passed through
};

// One frame's restoration.
struct RestoredFrame {
  bool restored = false;
  std::string reason;               // why not, when not restored
  Rgba8Image out;                   // the finished frame (the input where not restored)
  Rgba8Image raster;                // the composite before Detailization (empty where not restored)
  std::vector<uint8_t> mask;        // the inner-lip polygon (empty where not restored)
  int mask_pixels = 0;
  model::FacePose pose;
  double jaw = 0;
  nlohmann::ordered_json stats;     // stage times and figures
};

// Restores frames one at a time: the Vulkan raster, and the crop ->
// Detailization -> paste chain on the device (or the CPU references).
class Restorer {
 public:
  // `mouth_db`: a directory or pack (required when frames are detailed).
  Restorer(vk::Context& ctx, const TongueDb& tongue_db, const Rgba8Image& wall,
           const std::filesystem::path& mouth_db, bool cpu, SearchMode search, bool need_detail = true);
  ~Restorer();
  Restorer(const Restorer&) = delete;
  Restorer& operator=(const Restorer&) = delete;

  // `lm`: the frame's 68 landmarks (pixel centres at +0.5). `guess`: the
  // previous frame's pose (video) or null. The teeth's textures stay in the
  // renderer under teeth.id; `teeth` must live through the call only.
  RestoredFrame restore(const Rgba8Image& frame, const std::vector<glm::vec2>& lm, const RestoreTeeth& teeth,
                        const TongueFrame& tongue, const RestoreOptions& opt, const model::FacePose* guess = nullptr);

  const MouthDb& mouth_db_manifest() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct RestoreJob {
  std::filesystem::path input;      // an image, a directory of images, or a video (.mp4 .mov .mkv .avi .webm .m4v)
  std::filesystem::path landmarks;  // empty: dlib; a file (one image) or a directory of <image stem>.json
  std::filesystem::path teeth, teeth_landmarks;
  // The timing (optional): a syllable file, a TextGrid, or text (with `audio`, aligned to it).
  std::filesystem::path syllables, textgrid;
  std::string text;
  std::filesystem::path audio;
  std::filesystem::path tongue_db, mouth_db, wall;
  std::filesystem::path out;
  std::string frames;               // core/frame_range.h syntax; empty: all
  std::filesystem::path video;      // empty: no MP4
  RestoreOptions options;
  bool cpu = false;
  SearchMode search = SearchMode::Auto;
  std::string device;
  bool force = false;               // replace OUT when it holds a restore.json
};

struct RestoreSummary {
  int frames = 0, restored = 0, passed = 0;
  double seconds = 0;
  double flicker = -1;  // the sequence's flicker score (-1: fewer than two restored consecutive frames)
};

// Throws UsageError (bad options), InputError (a bad input, naming it).
RestoreSummary run_restore(const RestoreJob& job, const Say& say = {});

}  // namespace im::pipeline
