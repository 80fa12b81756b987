// `innermouth make-dataset`: the complete synthetic speaker (issue 3), every
// input the method needs, generated deterministically from a seed (same
// seed, same bytes). It is demo and test material, never real data; the
// directory's README.txt says so.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace im::synth {

struct DatasetOptions {
  std::filesystem::path out;
  uint64_t seed = 1;
  int mouth_images = 2213;  // the paper's N
  int subjects = 7;         // the paper's 7 subjects
  int threads = 0;          // 0: all cores
  bool force = false;       // replace an existing --out directory
};

struct DatasetReport {
  double seconds_total = 0;
  double seconds_animation = 0, seconds_teeth = 0, seconds_tongue = 0, seconds_mouth = 0, seconds_wall = 0,
         seconds_contact = 0;
  int tongue_sets = 0, tongue_images = 0, mouth_images = 0, frames = 0;
};

// Progress: one short line per step ("mouth-db: 1200/2213").
using DatasetProgress = std::function<void(const std::string&)>;

// Writes everything into a staging directory beside `out` and renames it
// into place at the end, so an interrupted run leaves no half dataset under
// `out`. An existing `out` is refused (UsageError) unless `force`.
DatasetReport make_dataset(const DatasetOptions& o, const DatasetProgress& progress = {});

}  // namespace im::synth
