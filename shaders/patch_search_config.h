// Shared by C++ (src/detail/patch_search_vk.cpp) and GLSL (shaders/patch_search*.comp):
// layouts and sizes written once.
#ifndef INNERMOUTH_PATCH_SEARCH_CONFIG_H
#define INNERMOUTH_PATCH_SEARCH_CONFIG_H

// Query patches handled by one invocation: a run of PS_RUN horizontally
// adjacent query patches in one grid row shares one fetched window of
// 18 x (3*PS_RUN + 15) database pixels (each pixel fetched once).
#define PS_RUN 3
// Invocations per workgroup along x (= database image slots). lavapipe runs
// 8 lanes a SIMD group.
#define PS_LOCAL_X 8
// Invocations per workgroup of the norms and reduce kernels.
#define PS_LOCAL_1D 64

// Push constants of patch_search.comp (16 ints, 64 bytes).
#define PS_PC_FIELDS \
  int width; int height; int cols; int rows; \
  int chunk_images; int chunk_first_image; int images_per_slot; int slots_total; \
  int chunk_first_slot; int n_runs; int pad0; int pad1; \
  int pad2; int pad3; int pad4; int pad5;

#endif
