// Shared by C++ (src/composite/mouth_warp_vk.cpp) and GLSL
// (shaders/mouth_crop.comp, shaders/mouth_paste.comp): the push constants
// and the workgroup size, written once.
#ifndef INNERMOUTH_MOUTH_WARP_CONFIG_H
#define INNERMOUTH_MOUTH_WARP_CONFIG_H

// Invocations per workgroup (1-D). Invocation i of the dispatch is
//   i = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * MW_LOCAL + gl_LocalInvocationID.x,
// so more than maxComputeWorkGroupCount[0] groups spill into y.
#define MW_LOCAL 64

// Push constants (16 x 4 bytes). m00..m21: the matrix that maps an output
// pixel centre to the source (crop: to_frame; paste: to_db), glm column-major
// m[col][row]: p.x = (m00 * x + m10 * y) + m20, p.y = (m01 * x + m11 * y) + m21.
// src_*: the size of the image sampled; dst_*: the size of the output;
// items: invocations that do work (pixels, or mask words of 4 bytes).
// reg_*: the paste's region of the output frame (x, y, width, height; the
// whole frame: 0, 0, dst_w, dst_h); the crop ignores them.
#define MW_PC_FIELDS \
  float m00; float m01; float m10; float m11; float m20; float m21; \
  int src_w; int src_h; int dst_w; int dst_h; int items; int reg_x; \
  int reg_y; int reg_w; int reg_h; int pad0;

#endif
