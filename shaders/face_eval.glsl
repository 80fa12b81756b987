// The glTF face evaluated on the GPU, per vertex: morph targets, then
// skinning (or the mesh node's world transform when unskinned), exactly as
// the CPU reference Animation::vertex (src/formats/animation.cpp), in the
// same order of operations. Used by raster_face.vert and by face_eval.comp
// (the test's read-back of the same function).
//
// Set FACE_SET (default 1): binding 0 the base positions then each target's displacements
// (vec4, w unused: morph[t * vertex_count + i], t = 0 the base); binding 1
// the frame: counts, up to FACE_MAX_MORPH_TARGETS morph weights, the joint
// matrices (raster_config.h has the limits).
#include "raster_config.h"
#ifndef FACE_SET
#define FACE_SET 1
#endif
layout(std430, set = FACE_SET, binding = 0) readonly buffer FaceMorph { vec4 morph[]; };
layout(std430, set = FACE_SET, binding = 1) readonly buffer FaceFrame {
  uint vertex_count;
  uint target_count;
  uint joint_count;
  uint skinned;
  vec4 weights[FACE_MAX_MORPH_TARGETS / 4];  // morph weight t = weights[t / 4][t % 4]
  mat4 joints[];    // skinned: global joint transform * inverse bind matrix; else [0] = node world
} frame;

vec3 face_vertex(uint i, uvec4 j, vec4 w) {
  vec3 p = morph[i].xyz;
  for (uint t = 0u; t < frame.target_count; ++t) {
    float wt = frame.weights[t >> 2][t & 3u];
    if (wt != 0.0) p += wt * morph[(t + 1u) * frame.vertex_count + i].xyz;
  }
  vec4 h = vec4(p, 1.0);
  if (frame.skinned == 0u) return (frame.joints[0] * h).xyz;
  vec4 acc = vec4(0.0);
  for (int c = 0; c < FACE_JOINTS_PER_VERTEX; ++c)
    if (w[c] != 0.0) acc += w[c] * (frame.joints[j[c]] * h);
  return acc.xyz;
}
