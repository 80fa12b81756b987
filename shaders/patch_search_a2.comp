#version 450
// Patch search for windows starting at word 2 of a 4-word group.
#define PS_ALIGN 2
#include "patch_search_body.glsl"
