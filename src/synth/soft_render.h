// A small CPU rasteriser for looking at an Animation (issue 3): the dataset's
// contact sheet and the tests' visual checks. Z-buffer, perspective camera on
// +Z looking at the face, bilinear base-colour texture, Lambert + ambient
// light, grey background. Back faces are shaded as the dark red inside of the
// mouth, so the opening between the lips shows a mouth cavity. Not the
// project's renderer (that is the Vulkan pipeline); no teeth or tongue here.
#pragma once
#include "core/image.h"
#include "formats/animation.h"

namespace im::synth {

struct RenderOptions {
  float orbit_yaw_deg = 0;    // camera orbit about the face's vertical axis (positive: camera moves to +X)
  float orbit_pitch_deg = 0;  // camera orbit up (positive: camera looks down from above)
  int supersample = 2;        // samples per pixel along each axis (box-filtered)
  bool follow = false;        // frame on this frame's landmarks instead of frame 0's (a camera that follows the head)
  bool on_mouth = false;      // aim at the inner lip contour's centre instead of the face's
  float zoom = 1;             // magnification of the default framing
};

// The frame rendered at w x h. The camera is fixed for the whole animation
// (framed on frame 0's landmarks: eyes, chin), so head motion shows, unless
// opt.follow.
Rgba8Image render_frame(const Animation& a, int frame, int w, int h);
Rgba8Image render_frame(const Animation& a, int frame, int w, int h, const RenderOptions& opt);

}  // namespace im::synth
