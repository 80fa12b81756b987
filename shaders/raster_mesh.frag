#version 450
#extension GL_GOOGLE_include_directive : require
#define RASTER_ALPHA_CUTOUT 1
#include "raster_frag.glsl"
