// Relief pass 3 (shaders/relief_back.frag): only with the eye inside or next to the model's
// bounding box, where the near plane may cut the shell; for the pixels the front passes left
// empty (the front colour, copied, is the mask), the march starts where the view ray leaves the
// shell and goes back towards the eye.
#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

bool backFacesNeeded(const RenderOptions& options, const glm::dvec3& eye, const ModelBox& bounds,
                     float max_face_depth) {
  if (options.backfaces == BackfacePass::kAlways) return true;
  if (options.backfaces == BackfacePass::kNever) return false;
  const double grow = double(max_face_depth) + 0.05 * bounds.diagonal;
  for (int k = 0; k < 3; ++k)
    if (eye[k] < bounds.min[k] - grow || eye[k] > bounds.max[k] + grow) return false;
  return true;
}

void drawBackFaces(const FrameContext& frame, float march_depth) {
  const gl::Api& gl = frame.gl;
  const FrameTargets& t = frame.targets;
  const gl::Object& program =
      frame.programs.get(ProgramKind::kBackFaces, frame.options.self_shadows);
  setReliefUniforms(frame, program, march_depth);
  gl.CopyImageSubData(t.color.id(), GL_TEXTURE_2D, 0, 0, 0, 0, t.mask.id(), GL_TEXTURE_2D, 0, 0, 0,
                      0, t.width, t.height, 1);
  gl.BindTextureUnit(WINDWORN_UNIT_FRONT_MASK, t.mask.id());
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.frame_fbo.id());
  gl.ClearNamedFramebufferfi(t.frame_fbo.id(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Enable(GL_CULL_FACE);
  gl.CullFace(GL_FRONT);
  gl.UseProgram(program.id());
  gl.BindVertexArray(frame.model.base.vao.id());
  gl.DrawElements(GL_TRIANGLES, frame.model.base.index_count, GL_UNSIGNED_INT, nullptr);
  gl.Disable(GL_CULL_FACE);
}

}  // namespace windworn::render_detail
