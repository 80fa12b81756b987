// The synthetic mouth database (issue 3; method.md "Inputs" item 5 and "Mouth
// database on disk"; paper 3.3): N frontal mouth images of 241x201 over K
// subjects saying /a i u e o/ and /te re je θe fa va/. Each (subject, label)
// is a short "video": its images are the frames of one utterance, the mouth
// opening from nearly closed to the label's peak and closing again, with a
// pixel or two of camera jitter, so no two frames are the same.
//
// The images are drawn procedurally, at 1x with analytic anti-aliasing (every
// edge is a signed distance turned into coverage), so the whole default
// database renders in a few seconds. Everything comes from the seed through
// synth/rng.h: the same arguments give the same bytes on every run, on any
// number of threads.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mouthdb/mouth_db.h"

namespace im::synth {

constexpr int kMouthImageWidth = 241;
constexpr int kMouthImageHeight = 201;
constexpr int kMouthDbDefaultCount = 2213;   // paper 3.3
constexpr int kMouthDbDefaultSubjects = 7;   // paper 3.3
constexpr int kMouthDbMaxSubjects = 64;

// {"a","i","u","e","o","te","re","je","θe","fa","va"} (θ in UTF-8): the
// manifest's "label" strings, in this order.
std::vector<std::string> mouth_labels();

struct MouthImageInfo {
  std::string subject;      // "s1" .. "sK"
  std::string label;        // one of mouth_labels()
  int frame_in_utterance;   // 0-based frame within its (subject, label) video
};

// What each of the n images shows, in file order: images are grouped by
// subject, then label, then frame. Every (subject, label) pair gets n / (K*11)
// or one more frame, and the pairs given the extra frame are spread so the
// counts per subject and per label differ by at most one. When n < K*11 some
// pairs get no image. The plan does not depend on the seed (it is taken for
// symmetry with the renderer and so a future plan may use it).
// Throws UsageError unless n >= 1 and 1 <= subjects <= 64.
std::vector<MouthImageInfo> plan_mouth_db(uint64_t seed, int n, int subjects);

// Renders image `index` (0 <= index < n) of the database (seed, n, subjects)
// into rgba (241*201*4 bytes, alpha 255). Independent of every other image,
// so callers may render in any order and on any thread.
// Throws UsageError on bad arguments (as plan_mouth_db, or a bad index).
void render_mouth_image(uint64_t seed, int n, int subjects, int index, uint8_t* rgba);

// The whole database in memory: width 241, height 201, entries "000000.png"
// ... with subject and label, rgba filled; dir is left empty. threads = 0
// uses the hardware concurrency. progress (if set) is called from the calling
// thread with the number of images done, at least once at the end.
// The bytes do not depend on the thread count.
MouthDb make_mouth_db(uint64_t seed, int n, int subjects, int threads = 0,
                      const std::function<void(int done, int total)>& progress = {});

}  // namespace im::synth
