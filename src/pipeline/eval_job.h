// `innermouth eval` (issue 13 point 2): the paper's objective evaluation
// (section 8.2, Table 6) on any protocol of real photos. For every target
// photo the inner mouth (the inner-lip polygon, landmarks 60-67) is cut out
// and restored (pipeline/restore_job.h) by
//   (1) the full method: the person's own teeth photo, the tongue on its
//       schedule (the target's timing when the protocol gives one, else no
//       tongue, as restore does), Detailization and the Poisson transition;
//   (2) the same with someone else's teeth photo;
//   (3) the same with a still tongue: one tongue image on every target, the
//       tongue database's image of median mean luminance (a typical tongue,
//       chosen from the database alone);
//   (4) (1) without Detailization (the teeth and tongue only embedded);
// and, as a baseline a user might pick instead, OpenCV's inpaint (Telea,
// radius 3) of the same region. Score: equation (4), PSNR over the region on
// luminance, Y = 0.299 R + 0.587 G + 0.114 B of the 8-bit sRGB values
// (Rec. 601 weights, not rounded), 255 the peak.
//
// Protocol (JSON; paths relative to the protocol's folder):
//   {"format": "innermouth-eval-protocol", "version": 1,
//    "mouth_db": DIR|PACK, "tongue_db": DIR|PACK, "wall": PNG,
//    "upscale": 1,            // optional: photos resampled by this (cubic) first
//    "people": [{"name": "...", "subject": "...",
//                "teeth": PHOTO, "teeth_landmarks": JSON (optional),
//                "other_teeth": PHOTO, "other_teeth_landmarks": JSON (optional),
//                "targets": [{"image": PHOTO, "landmarks": JSON (optional),
//                             "syllables": FILE (optional), "frame": N}]}]}
// Refused (InputError naming the protocol and the field): a teeth photo that
// is one of the person's targets (same file or same bytes), and a mouth
// database holding an image of the person (an entry whose subject equals
// the person's subject or name, compared without case).
//
// Outputs in OUT: eval.json (per target and approach the PSNR, per approach
// the mean and spread, the gaps between approaches with their spread over
// targets, the paper's figures beside them), table.png (the same as a
// picture), sheet-<approach>.png (per target: real | cut | restored, the
// mouth region enlarged), and restored/<approach>/<person>-<k>.png.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "detail/search_policy.h"
#include "pipeline/progress.h"
#include "pipeline/restore_job.h"

namespace im::pipeline {

struct EvalJob {
  std::filesystem::path protocol;
  std::filesystem::path out;
  bool cpu = false;
  SearchMode search = SearchMode::Auto;
  std::string device;
  int max_targets = 0;  // per person, 0: all (a quick look)
  // Detailization's variants for approaches (1)-(3) (docs/detail.md); (4)
  // has none. Default: the paper's.
  RestoreOptions restore;
  bool force = false;
};

struct EvalSummary {
  int targets = 0, skipped = 0;
  double mean_psnr[5] = {0, 0, 0, 0, 0};  // full, other teeth, still tongue, no detail, Telea
};

EvalSummary run_eval(const EvalJob& job, const Say& say = {});

// Equation (4) over the pixels where mask > 127 (Rec. 601 luminance of
// 8-bit sRGB); +inf when the images agree there, NaN for an empty mask.
double masked_luma_psnr(const Rgba8Image& a, const Rgba8Image& b, const std::vector<uint8_t>& mask);

}  // namespace im::pipeline
