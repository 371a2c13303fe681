// A frame's render targets and their read-back: the colour, normal and hit-depth targets of the
// frame buffer (shaders/bindings.h: WINDWORN_OUT_*), a copy of the colour (the back-face pass's
// front mask), the depth-stencil buffer, and the entry-face pass's own target and frame buffer.
#pragma once

#include "frame_resolve.h"
#include "gl_resources.h"
#include "windworn/renderer.h"

namespace windworn::render_detail {

struct FrameTargets {
  int width = 0, height = 0;
  bool linear = false;  // float colour (EXR frames) instead of sRGB8
  gl::Object color, mask, normal, hit_depth;
  gl::Object depth_stencil;  // DEPTH32F_STENCIL8: entry-face count, depth of the meshes
  gl::Object faces;          // RG32F: packed nearest / farthest entry faces
  gl::Object faces_fbo, frame_fbo;

  /// Makes the targets for a width x height frame unless they are already.
  void ensure(const gl::Api& gl, int w, int h, bool linear_color);
  /// Before the passes: which targets are drawn (normals only when asked), cleared.
  void begin(const gl::Api& gl, const RenderOutputs& outputs) const;
  /// The targets `outputs` asks for, read back (rows bottom-up).
  FramePixels read(const gl::Api& gl, const RenderOutputs& outputs) const;
};

}  // namespace windworn::render_detail
