#version 450
// The exact 6x6 patch search in a colour-normalised space (mean-removed
// patches, DetailOptions::mean_removed_search): see patch_search_body.glsl.
#extension GL_GOOGLE_include_directive : require
#define PS_MEAN_REMOVED 1
#include "patch_search_body.glsl"
