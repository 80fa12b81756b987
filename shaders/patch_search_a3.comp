#version 450
// Patch search for windows starting at word 3 of a 4-word group.
#define PS_ALIGN 3
#include "patch_search_body.glsl"
