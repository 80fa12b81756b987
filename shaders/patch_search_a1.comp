#version 450
// Patch search for windows starting at word 1 of a 4-word group.
#define PS_ALIGN 1
#include "patch_search_body.glsl"
