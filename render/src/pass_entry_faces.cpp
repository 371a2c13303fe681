// Relief pass 1 (shaders/relief_id.frag): the base mesh's front faces with MAX blending of
// packed (depth code, triangle index) floats, which keeps per pixel the nearest and the farthest
// entry face; no depth test; the stencil counts the entry faces per pixel.
#include <algorithm>

#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

void drawEntryFaces(const FrameContext& frame) {
  const gl::Api& gl = frame.gl;
  const FrameView& v = frame.view;
  const gl::Object& program = frame.programs.get(ProgramKind::kEntryFaces);
  setViewUniforms(frame, program);
  // Eye depth range of the model (bbox corners) for the entry-face depth codes.
  const glm::dvec3 lo = frame.bounds.min, hi = frame.bounds.max;
  double zlo = 1e300, zhi = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const double z = glm::dot(corner - v.eye, v.forward);
    zlo = std::min(zlo, z);
    zhi = std::max(zhi, z);
  }
  const double pad = 0.05 * frame.bounds.diagonal;
  const Uniforms u(gl, program);
  u.set("uViewDir", glm::vec3(v.forward));
  u.set("uDepthMap", glm::vec2(float(zlo - pad), float(1.0 / (zhi - zlo + 2 * pad))));

  const FrameTargets& t = frame.targets;
  const float clear0[4] = {0, 0, 0, 0};
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.faces_fbo.id());
  gl.ClearNamedFramebufferfv(t.faces_fbo.id(), GL_COLOR, WINDWORN_OUT_FACES, clear0);
  gl.Disable(GL_FRAMEBUFFER_SRGB);
  gl.Disable(GL_DEPTH_TEST);
  gl.Enable(GL_STENCIL_TEST);
  gl.StencilFunc(GL_ALWAYS, 0, 0xff);
  gl.StencilOp(GL_KEEP, GL_KEEP, GL_INCR);
  gl.Enablei(GL_BLEND, WINDWORN_OUT_FACES);
  gl.BlendEquation(GL_MAX);
  gl.Enable(GL_CULL_FACE);
  gl.CullFace(GL_BACK);
  gl.UseProgram(program.id());
  gl.BindVertexArray(frame.model.base.vao.id());
  gl.DrawElements(GL_TRIANGLES, frame.model.base.index_count, GL_UNSIGNED_INT, nullptr);
  gl.Disablei(GL_BLEND, WINDWORN_OUT_FACES);
  gl.Disable(GL_CULL_FACE);
}

}  // namespace windworn::render_detail
