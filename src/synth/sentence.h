// The synthetic speaker's sentence and its timing (issue 3): the paper's
// example "I take a yellow book and", [ai teik a jelou buk end], split into
// the syllables the paper's grouping uses ([ai, te, ik a], [ik a, je, lou buk],
// [lou buk, e, nd]). Frames are at kFps; the animation lasts kFrames frames.
// syllables.txt is written from this list in the paper's format ("te: 79").
#pragma once
#include <string>
#include <vector>

namespace im::synth {

constexpr int kFps = 30;
constexpr int kFrames = 120;  // 4 s

struct TimedSyllable {
  std::string text;  // ASCII spelling (issue 4 documents it): "ai", "te", "nd"
  int frame;         // first frame of the syllable
};

// Ascending frames; the last syllable ends at kSentenceEnd.
inline std::vector<TimedSyllable> demo_sentence() {
  return {{"ai", 12}, {"te", 20}, {"ik", 28}, {"a", 34}, {"je", 40},
          {"lou", 48}, {"buk", 57}, {"e", 66}, {"nd", 74}};
}
constexpr int kSentenceEnd = 84;  // the mouth is closed again from here

}  // namespace im::synth
