// Mesh mode, the reference (shaders/mesh.vert, mesh.frag): one vertex per atlas texel with data
// (fetched by gl_VertexID from the P texture), two triangles per linked 2x2 block, rasterized
// with the depth test; shaded like relief mode from the same per-texel maps.
#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

MeshPass::MeshPass(const gl::Api& gl) : vao_(gl::createVertexArray(gl)) {}

void MeshPass::draw(const FrameContext& frame) {
  const gl::Api& gl = frame.gl;
  const GpuModel& m = frame.model;
  const gl::Object& program = frame.programs.get(ProgramKind::kMesh);
  setViewUniforms(frame, program);
  const Uniforms u(gl, program);
  u.set("uAtlasWidth", m.width);
  u.set("uAtlasSize", glm::vec2(float(m.width), float(m.height)));
  gl.BindTextureUnit(WINDWORN_UNIT_SURFACE, m.surface.id());
  gl.BindFramebuffer(GL_FRAMEBUFFER, frame.targets.frame_fbo.id());
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.UseProgram(program.id());
  gl.BindVertexArray(vao_.id());
  gl.VertexArrayElementBuffer(vao_.id(), m.texel_ibo.id());
  gl.Disable(GL_CULL_FACE);
  if (m.texel_index_count > 0)
    gl.DrawElements(GL_TRIANGLES, m.texel_index_count, GL_UNSIGNED_INT, nullptr);
  gl.VertexArrayElementBuffer(vao_.id(), 0);
  gl.Disable(GL_DEPTH_TEST);
}

}  // namespace windworn::render_detail
