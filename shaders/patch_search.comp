#version 450
// The exact 6x6 patch search (method.md): see patch_search_body.glsl.
#extension GL_GOOGLE_include_directive : require
#include "patch_search_body.glsl"
