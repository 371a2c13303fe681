// The wind-source ball (shaders/marker.vert, marker.frag): a unit icosphere scaled and moved to
// FrameView::ball, lit like the model, depth-tested by hand against the frame's hit depth (the
// relief passes write depth to a colour target).
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "passes.h"
#include "shaders/bindings.h"

namespace windworn::render_detail {

namespace {

/// Unit icosphere (3 subdivisions: 642 vertices, 1280 triangles).
void icosphere(std::vector<float>& positions, std::vector<uint32_t>& indices) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<glm::vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                              {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                              {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = glm::normalize(p);
  std::vector<uint32_t> f = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                             4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                             6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int level = 0; level < 3; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      const uint32_t id = uint32_t(v.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<uint32_t> g;
    for (size_t k = 0; k < f.size(); k += 3) {
      const uint32_t a = f[k], b = f[k + 1], c = f[k + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  positions.clear();
  for (const auto& p : v) positions.insert(positions.end(), {p.x, p.y, p.z});
  indices = std::move(f);
}

gl::IndexedMesh uploadIcosphere(const gl::Api& gl) {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  icosphere(positions, indices);
  gl::IndexedMesh m = gl::uploadIndexedMesh(gl, positions, indices);
  gl.check("building the marker");
  return m;
}

}  // namespace

MarkerPass::MarkerPass(const gl::Api& gl) : sphere_(uploadIcosphere(gl)) {}

void MarkerPass::draw(const FrameContext& frame) {
  const gl::Api& gl = frame.gl;
  const FrameView& v = frame.view;
  const gl::Object& program = frame.programs.get(ProgramKind::kMarker);
  setViewUniforms(frame, program);
  const Uniforms u(gl, program);
  u.set("uCenter", glm::vec3(*v.ball));
  u.set("uRadius", float(v.ball_radius));
  gl.BindFramebuffer(GL_FRAMEBUFFER, frame.targets.frame_fbo.id());
  gl.TextureBarrier();
  gl.BindTextureUnit(WINDWORN_UNIT_HIT_DEPTH, frame.targets.hit_depth.id());
  gl.UseProgram(program.id());
  gl.BindVertexArray(sphere_.vao.id());
  gl.Enable(GL_CULL_FACE);
  gl.CullFace(GL_BACK);
  gl.DrawElements(GL_TRIANGLES, sphere_.index_count, GL_UNSIGNED_INT, nullptr);
  gl.Disable(GL_CULL_FACE);
}

}  // namespace windworn::render_detail
