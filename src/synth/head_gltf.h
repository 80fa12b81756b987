// The synthetic speaker's talking head (issue 3): a deterministic glTF 2.0
// binary with a textured face mesh whose lips move, driven by the sentence's
// syllable timings. It stands in for the paper's "ready-made 3D speech
// animation" (method.md, Inputs 1): skinned jaw + head motion (joints `head`
// and `jaw`), lip morph targets, and the landmark vertex indices (ANS, chin,
// eye centres, inner lip contour) in the mesh's extras and as a sidecar JSON.
//
// Conventions of the asset: metres, +Y up, +Z toward the viewer, +X the
// subject's left (glTF). In the rest pose the lips are closed: the upper and
// lower inner-lip vertices coincide (except at the corners), so the opening
// has zero area; no triangles fill the mouth, so whatever is rendered behind
// the lips shows through when they part.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "synth/sentence.h"
#include "synth/speaker.h"

namespace im::synth {

struct HeadAsset {
  std::vector<uint8_t> glb;    // binary glTF, every buffer and the skin texture (PNG) embedded
  std::string landmarks_json;  // the object written in mesh.extras.innermouth_landmarks
};

// Morph targets of the generated mesh, in order (mesh.extras.targetNames).
inline constexpr std::array<const char*, 5> kHeadTargetNames = {"open", "wide", "round", "lip_tuck", "close"};

// The articulation of one frame, before it is written as channels: jaw
// rotation (degrees, positive opens) and the morph weights in
// kHeadTargetNames order.
struct MouthPose {
  double jaw_deg = 0;
  std::array<double, 5> weights{};
};

// The head's pose of one frame relative to its rest pose: rotation
// yaw (about +Y, positive turns the face toward +X), then pitch (about +X,
// positive nods down), then roll (about +Z), in degrees; translation in metres.
struct HeadPose {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  std::array<double, 3> translation{};
};

// Degrees the head is turned while most of the sentence is spoken: the
// paper's evaluation (Table 6) uses a face turned 33 degrees.
constexpr double kHeadTurnDeg = 33.0;

// Frame at which the last syllable ends: kSentenceEnd when it starts before
// that, else 10 frames after its start.
int sentence_end(const std::vector<TimedSyllable>& syllables);

// The mouth track: visemes of each syllable (vowel a: wide open, e: mid and
// spread, i: small and spread, o: mid and rounded, u: small and rounded;
// p/b/m closed, f/v lower lip tucked, other consonants neutral), blended by
// dominance functions (coarticulation), zero before the first syllable and
// from sentence_end on. Element f is frame f at `fps`; syllable frames are
// at kFps.
std::vector<MouthPose> mouth_track(uint64_t seed, const std::vector<TimedSyllable>& syllables, int frames, int fps);

// The head track: a turn to kHeadTurnDeg held while the mouth moves, slight
// nods, roll and sway.
std::vector<HeadPose> head_track(uint64_t seed, const std::vector<TimedSyllable>& syllables, int frames, int fps);

// The whole asset. Deterministic: the same arguments give the same bytes.
// `frames` samples at `fps` (LINEAR channels); syllable frames, like
// kSentenceEnd, count at kFps (sentence.h), so another fps resamples the
// same speech.
HeadAsset make_head(uint64_t seed, const Speaker& sp, const std::vector<TimedSyllable>& syllables, int frames,
                    int fps);

}  // namespace im::synth
