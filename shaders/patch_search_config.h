// Shared by C++ (src/detail/patch_search_vk.cpp) and GLSL (shaders/patch_search*.comp):
// layouts and sizes written once.
#ifndef INNERMOUTH_PATCH_SEARCH_CONFIG_H
#define INNERMOUTH_PATCH_SEARCH_CONFIG_H

// Query patches handled by one invocation: a run of PS_RUN horizontally
// adjacent query patches in one grid row shares one fetched window of
// 18 x (3*PS_RUN + 15) database pixels (each pixel fetched once) and the
// 3x3-block products of the stride-3 overlap. 8 was fastest on lavapipe
// among 4, 6, 8, 12 (docs/perf.md).
#define PS_RUN 8
// Invocations per workgroup along x (= database image slots). lavapipe runs
// 8 lanes a SIMD group.
#define PS_LOCAL_X 8
// Invocations per workgroup of the norms and reduce kernels.
#define PS_LOCAL_1D 64

// Device layout of the database (one chunk): image i, pixel (x, y) is the
// packed RGBA8 word at  i * image_stride + y * pitch + PS_MARGIN + x.
// pitch and image_stride are multiples of 4 and the margins keep every
// search window inside the image's own words, so the search can fetch
// aligned groups of 4 pixels (one R32G32B32A32_UINT texel) with no clamping:
// runs start at grid columns col0 = 2 (mod 4), col0 >= -2, so a window
// starts at word PS_MARGIN + 3 (col0 - 2) >= 0, a multiple of 4
// (PS_MARGIN = 3 * PS_RUN >= 12, a multiple of 4). The pitch leaves
// 3 * PS_RUN + 8 words on the right for the last run of a row.
// Margin words are zero and only feed candidates outside the grid, which are
// skipped.
#define PS_MARGIN (3 * PS_RUN)
#define PS_RUN_PHASE 2
// |d|^2 table layout (one chunk): cell (col, row) of image i is float
//   i * norm_stride + row * norm_pitch + PS_NORM_MARGIN + col,
// norm_pitch and norm_stride multiples of 4, so the 12 cells col0-2 ..
// col0+9 a run needs from one row are 3 aligned R32G32B32A32 texels.
#define PS_NORM_MARGIN 8

// Push constants of the patch search kernels (16 ints, 64 bytes).
#define PS_PC_FIELDS \
  int width; int height; int cols; int rows; \
  int chunk_images; int chunk_first_image; int images_per_slot; int slots_total; \
  int chunk_first_slot; int n_runs; int run_offset; int pitch; \
  int image_stride; int norm_pitch; int norm_stride; int use_flags;

// The pruned search (shaders/patch_prune.comp): at most this many window
// entries a query walks (else it is left to the brute-force kernel), far
// below lavapipe's silent 65,535-iteration loop cut (the walk, the binary
// searches and the guesses together stay under 50,000).
#define PS_PRUNE_MAX_WINDOW 48000
// Database chunks the pruned kernel can read (one texel-buffer view each).
#define PS_PRUNE_MAX_CHUNKS 4

#endif
