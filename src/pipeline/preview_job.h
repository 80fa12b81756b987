// `innermouth preview` as a library call: the quasi-3D inner mouth
// rasterised inside the animated face, frame by frame (paper 5), written to
// a directory in full or not at all (docs/formats.md "Preview"):
// colour/, mask/, ids/, depth/ (16-bit), mouth/ and mouth-mask/ (cropped and
// aligned to the mouth database's frame), teeth/ and frames.json.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "pipeline/inputs.h"
#include "pipeline/progress.h"
#include "preview/scene.h"
#include "raster/raster.h"

namespace im::pipeline {

struct PreviewJob {
  InputFiles inputs;
  std::filesystem::path out;
  std::string frames;  // core/frame_range.h syntax; empty: every frame
  preview::View view;
  int width = 1280, height = 720;
  std::string device;
  bool force = false;  // replace an existing `out`
};

// Throws UsageError (a bad frame range, an existing `out` without force),
// InputError (a bad input) or vk::VulkanError (device, validation); `out` is
// then left as it was.
void run_preview(const PreviewJob& job, const Say& say = {});

// Object ids as colours for looking at: black none, grey face, white upper
// teeth, light blue lower teeth, red tongue, brown wall.
Rgba8Image ids_image(const raster::Frame& f);
// The same palette for ids given one byte a pixel (ids 0..5; others as 0),
// and the way back: an image in that palette read to one byte a pixel
// (InputError naming the file and the first pixel of another colour, or a
// size other than w x h). preview's `mouth-ids/` (the ids cropped into the
// database frame, nearest) is read back so by `detail --ids`.
Rgba8Image ids_palette_image(const std::vector<uint8_t>& ids, int width, int height);
std::vector<uint8_t> read_ids_image(const std::filesystem::path& path, int width, int height);
// Depth in [0, 1] as 16-bit grey (0..65535, rounded; clamped).
std::vector<uint16_t> depth16(const std::vector<float>& depth);

}  // namespace im::pipeline
