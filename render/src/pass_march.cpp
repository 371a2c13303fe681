// Relief pass 2 (shaders/relief_march.frag): the ray march per pixel, drawn as rectangles over
// the screen tiles the shell covers (march_tiles.h), where the stencil marks entry faces. Pixels
// with one entry face, with two (the nearest, then the farthest), then with three or more:
// those mark a ray that misses at the nearest face with -(where it ended) - 1 as its depth, and
// the layers pass (the same pixels; the rest discard at once, and only SIMD groups holding such
// a pixel run it) walks on to the entries in between. Separate draws by the stencil count, as an
// llvmpipe shader runs both sides of its branches.
#include <algorithm>

#include "march_tiles.h"
#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

void MarchPass::draw(const FrameContext& frame, float march_depth, const std::vector<float>& tiles,
                     PhaseTimer& phase) {
  const gl::Api& gl = frame.gl;
  const FrameTargets& t = frame.targets;
  const bool shadows = frame.options.self_shadows;
  const gl::Object& march = frame.programs.get(ProgramKind::kMarch, shadows);
  const gl::Object& march3 = frame.programs.get(ProgramKind::kMarch3, shadows);
  const gl::Object& layers = frame.programs.get(ProgramKind::kLayers, shadows);
  for (const gl::Object* p : {&march, &march3, &layers}) setReliefUniforms(frame, *p, march_depth);

  if (!t.linear) gl.Enable(GL_FRAMEBUFFER_SRGB);
  gl.BindFramebuffer(GL_FRAMEBUFFER, t.frame_fbo.id());
  gl.StencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
  gl.BindTextureUnit(WINDWORN_UNIT_FACES, t.faces.id());

  // The tiles' rectangles.
  const int tx = (t.width + kMarchTile - 1) / kMarchTile;
  const int ty = (t.height + kMarchTile - 1) / kMarchTile;
  if (tiles.size() > tile_vbo_floats_ || !tile_vbo_) {
    tile_vbo_floats_ = std::max(tiles.size(), size_t(12) * size_t(tx) * size_t(ty));
    tile_vbo_ = gl::createBuffer(gl);
    gl.NamedBufferStorage(tile_vbo_.id(), GLsizeiptr(tile_vbo_floats_ * sizeof(float)), nullptr,
                          GL_DYNAMIC_STORAGE_BIT);
    tile_vao_ = gl::createVertexArray(gl);
    const GLuint attrib = WINDWORN_ATTRIB_POSITION;
    gl.VertexArrayVertexBuffer(tile_vao_.id(), attrib, tile_vbo_.id(), 0, 2 * sizeof(float));
    gl.EnableVertexArrayAttrib(tile_vao_.id(), attrib);
    gl.VertexArrayAttribFormat(tile_vao_.id(), attrib, 2, GL_FLOAT, GL_FALSE, 0);
    gl.VertexArrayAttribBinding(tile_vao_.id(), attrib, attrib);
  }
  if (!tiles.empty())
    gl.NamedBufferSubData(tile_vbo_.id(), 0, GLsizeiptr(tiles.size() * sizeof(float)),
                          tiles.data());
  const GLsizei vertices = GLsizei(tiles.size() / 2);

  gl.BindVertexArray(tile_vao_.id());
  if (vertices > 0) {
    gl.UseProgram(march.id());
    gl.StencilFunc(GL_EQUAL, 1, 0xff);
    gl.DrawArrays(GL_TRIANGLES, 0, vertices);
    gl.StencilFunc(GL_EQUAL, 2, 0xff);
    gl.DrawArrays(GL_TRIANGLES, 0, vertices);
    gl.StencilFunc(GL_LEQUAL, 3, 0xff);  // 3 <= count
    gl.UseProgram(march3.id());
    if (!layers_query_) layers_query_ = gl::createQuery(gl, GL_ANY_SAMPLES_PASSED);
    gl.BeginQuery(GL_ANY_SAMPLES_PASSED, layers_query_.id());
    gl.DrawArrays(GL_TRIANGLES, 0, vertices);
    gl.EndQuery(GL_ANY_SAMPLES_PASSED);
    phase(gl, "march");
    // Only where some pixel has three or more entry faces (most views of most models have
    // none): the barrier would end the frame's scene early for nothing.
    gl.BeginConditionalRender(layers_query_.id(), GL_QUERY_WAIT);
    gl.TextureBarrier();
    gl.BindTextureUnit(WINDWORN_UNIT_HIT_DEPTH, t.hit_depth.id());
    gl.UseProgram(layers.id());
    gl.DrawArrays(GL_TRIANGLES, 0, vertices);
    gl.EndConditionalRender();
  }
  gl.Disable(GL_STENCIL_TEST);
  phase(gl, "layers");
}

}  // namespace windworn::render_detail
