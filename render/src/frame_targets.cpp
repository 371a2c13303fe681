// A frame's render targets and their read-back (see frame_targets.h).
#include "frame_targets.h"

#include <fmt/format.h>

#include "shaders/bindings.h"

namespace windworn::render_detail {

namespace {

GLenum colorAttachment(int out) {
  return GLenum(GL_COLOR_ATTACHMENT0 + out);
}

}  // namespace

void FrameTargets::ensure(const gl::Api& gl, int w, int h, bool linear_color) {
  if (color && width == w && height == h && linear == linear_color) return;
  // PNG frames: sRGB8 (the encoding happens in the frame buffer); EXR frames: linear float.
  const GLenum color_format = linear_color ? GL_RGBA32F : GL_SRGB8_ALPHA8;
  color = gl::makeTexture2D(gl, color_format, w, h, GL_NEAREST);
  mask = gl::makeTexture2D(gl, color_format, w, h, GL_NEAREST);
  normal = gl::makeTexture2D(gl, GL_RGBA32F, w, h, GL_NEAREST);
  hit_depth = gl::makeTexture2D(gl, GL_R32F, w, h, GL_NEAREST);
  depth_stencil = gl::makeTexture2D(gl, GL_DEPTH32F_STENCIL8, w, h, GL_NEAREST);
  faces = gl::makeTexture2D(gl, GL_RG32F, w, h, GL_NEAREST);
  static_assert(WINDWORN_OUT_FACES == 0 && WINDWORN_OUT_COLOR == 0 && WINDWORN_OUT_NORMAL == 1 &&
                    WINDWORN_OUT_DEPTH == 2,
                "makeFramebuffer attaches its targets in this order");
  const std::string size = fmt::format("{}x{} frame buffer", w, h);
  faces_fbo = gl::makeFramebuffer(gl, {&faces}, &depth_stencil, size);
  frame_fbo = gl::makeFramebuffer(gl, {&color, &normal, &hit_depth}, &depth_stencil, size);
  width = w;
  height = h;
  linear = linear_color;
  gl.check("frame buffers");
}

void FrameTargets::begin(const gl::Api& gl, const RenderOutputs& outputs) const {
  const GLenum bufs[] = {colorAttachment(WINDWORN_OUT_COLOR),
                         outputs.normal ? colorAttachment(WINDWORN_OUT_NORMAL) : GLenum(GL_NONE),
                         colorAttachment(WINDWORN_OUT_DEPTH)};
  gl.NamedFramebufferDrawBuffers(frame_fbo.id(), 3, bufs);
  const float clear0[4] = {0, 0, 0, 0};
  const float clear1[4] = {1, 1, 1, 1};
  gl.ClearNamedFramebufferfv(frame_fbo.id(), GL_COLOR, WINDWORN_OUT_COLOR, clear0);
  if (outputs.normal)
    gl.ClearNamedFramebufferfv(frame_fbo.id(), GL_COLOR, WINDWORN_OUT_NORMAL, clear0);
  gl.ClearNamedFramebufferfv(frame_fbo.id(), GL_COLOR, WINDWORN_OUT_DEPTH, clear1);
  gl.ClearNamedFramebufferfi(frame_fbo.id(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
}

FramePixels FrameTargets::read(const gl::Api& gl, const RenderOutputs& outputs) const {
  FramePixels px;
  px.width = width;
  px.height = height;
  const size_t n = size_t(width) * size_t(height);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const GLuint fbo = frame_fbo.id();
  gl.NamedFramebufferReadBuffer(fbo, colorAttachment(WINDWORN_OUT_COLOR));
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  if (outputs.linear) {
    px.colorf.resize(4 * n);
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, px.colorf.data());
  } else {
    px.color8.resize(4 * n);
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, px.color8.data());
  }
  if (outputs.normal) {
    px.normal.resize(4 * n);
    gl.NamedFramebufferReadBuffer(fbo, colorAttachment(WINDWORN_OUT_NORMAL));
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, px.normal.data());
  }
  if (outputs.depth) {
    px.depth.resize(n);
    gl.NamedFramebufferReadBuffer(fbo, colorAttachment(WINDWORN_OUT_DEPTH));
    gl.ReadPixels(0, 0, width, height, GL_RED, GL_FLOAT, px.depth.data());
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl.check("reading the frame back");
  return px;
}

}  // namespace windworn::render_detail
