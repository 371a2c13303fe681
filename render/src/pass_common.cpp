// The uniforms and texture bindings the passes share (see passes.h).
#include <algorithm>
#include <cmath>

#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

void setViewUniforms(const FrameContext& frame, const gl::Object& program) {
  const Uniforms u(frame.gl, program);
  u.set("uEye", glm::vec3(frame.view.eye));
  u.set("uViewProj", frame.view.view_proj);
  u.set("uKeyDir", frame.view.key);
  u.set("uFillDir", frame.view.fill);
  u.set("uRimDir", frame.view.rim);
  u.set("uUp", glm::vec3(0, 1, 0));
}

void setReliefUniforms(const FrameContext& frame, const gl::Object& program, float march_depth) {
  const double diagonal = frame.bounds.diagonal;
  const double max_depth = double(march_depth) * 1.02 + 1e-6 * diagonal;
  const float span =
      float(std::max(4.0 * max_depth, 2.0 * std::sqrt(2.0 * 0.25 * diagonal * max_depth)));
  const FrameView& v = frame.view;
  const Uniforms u(frame.gl, program);
  setViewUniforms(frame, program);
  u.set("uMaxSpan", span);
  u.set("uDepthStep", float(max_depth / frame.options.linear_steps));
  u.set("uExitEps", float(1e-5 * diagonal));
  u.set("uLinearSteps", frame.options.linear_steps);
  u.set("uBinarySteps", frame.options.binary_steps);
  u.set("uNear", float(v.near));
  u.set("uInvViewProj", glm::mat4(glm::inverse(v.proj * v.view)));
  u.set("uViewport", glm::vec2(float(v.width), float(v.height)));
  u.set("uGridMin", frame.model.grid_origin);
  u.set("uGridDims", frame.model.grid_dims);
  u.set("uGridCell", frame.model.grid_cell);
}

void bindReliefTextures(const FrameContext& frame) {
  const gl::Api& gl = frame.gl;
  const GpuModel& m = frame.model;
  gl.BindTextureUnit(WINDWORN_UNIT_TRIANGLES, m.triangles.texture.id());
  gl.BindTextureUnit(WINDWORN_UNIT_RANGES, m.ranges.texture.id());
  gl.BindTextureUnit(WINDWORN_UNIT_BENDS, m.bends.texture.id());
  gl.BindTextureUnit(WINDWORN_UNIT_GRID_CELLS, m.grid_cells.texture.id());
  gl.BindTextureUnit(WINDWORN_UNIT_GRID_TRIS, m.grid_tris.texture.id());
  gl.BindTextureUnit(WINDWORN_UNIT_HEIGHT, m.height_field.id());
}

}  // namespace windworn::render_detail
