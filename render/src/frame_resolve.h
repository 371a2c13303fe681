// The last step of a frame (no GL): the read-back render targets (supersampled, rows bottom-up)
// box-filtered down to the output size, flipped, and composited over the background; depth and
// normals from the nearest sample of each pixel's block.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "windworn/renderer.h"

namespace windworn::render_detail {

/// What the frame's render targets held, as read back (rows bottom-up, width x height).
struct FramePixels {
  int width = 0, height = 0;
  std::vector<uint8_t> color8;  // RGBA8 sRGB, premultiplied (background texels 0), or
  std::vector<float> colorf;    // RGBA float, linear (RenderOutputs::linear)
  std::vector<float> normal;    // RGBA float (xyz normal, w 1 on the object), when asked
  std::vector<float> depth;     // window-space depth of the hit (1 on background), when asked
};

/// The frame at width/supersample x height/supersample. `proj`: the projection, to turn window
/// depth into eye depth.
RenderResult resolveFrame(const FramePixels& pixels, int supersample, const Background& background,
                          const RenderOutputs& outputs, const glm::dmat4& proj);

}  // namespace windworn::render_detail
