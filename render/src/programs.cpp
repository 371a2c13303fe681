// Program sources and the program cache (see programs.h).
#include "programs.h"

#include <initializer_list>
#include <string>

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>

#include "shader_sources.h"

namespace windworn::render_detail {

namespace {

/// `#version`, the switches, the bindings, the included files, then the shader file itself.
std::string shaderText(const std::string& defines, std::initializer_list<const char*> includes,
                       const std::string& file) {
  std::string text = "#version 450 core\n" + defines + shaderSource("bindings.h") + "\n";
  for (const char* name : includes) text += shaderSource(name) + "\n";
  return text + "#line 1\n" + shaderSource(file);
}

}  // namespace

const gl::Object& Programs::get(ProgramKind kind, bool self_shadows) {
  const bool relief_march = kind == ProgramKind::kMarch || kind == ProgramKind::kMarch3 ||
                            kind == ProgramKind::kLayers || kind == ProgramKind::kBackFaces;
  if (!relief_march) self_shadows = false;
  const auto key = std::make_pair(kind, self_shadows);
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  gl::Object p;
  switch (kind) {
    case ProgramKind::kEntryFaces:
      p = gl::buildProgram(gl_, "relief_id.frag", shaderText("", {"common.glsl"}, "relief.vert"),
                           shaderText("", {"common.glsl"}, "relief_id.frag"));
      break;
    case ProgramKind::kMesh:
      p = gl::buildProgram(gl_, "mesh.frag", shaderText("", {"common.glsl"}, "mesh.vert"),
                           shaderText("", {"common.glsl"}, "mesh.frag"));
      break;
    case ProgramKind::kMarker:
      p = gl::buildProgram(gl_, "marker.frag", shaderText("", {"common.glsl"}, "marker.vert"),
                           shaderText("", {"common.glsl"}, "marker.frag"));
      break;
    case ProgramKind::kMarch:
    case ProgramKind::kMarch3:
    case ProgramKind::kLayers:
    case ProgramKind::kBackFaces: {
      const bool back = kind == ProgramKind::kBackFaces;
      const int layers = kind == ProgramKind::kMarch3 ? 1 : kind == ProgramKind::kLayers ? 2 : 0;
      const std::string defines =
          fmt::format("#define BACK_PASS {}\n#define SELF_SHADOWS {}\n#define LAYERS {}\n",
                      back ? 1 : 0, self_shadows ? 1 : 0, layers);
      const char* name = back                           ? "relief_back"
                         : kind == ProgramKind::kMarch3 ? "relief_march3"
                         : kind == ProgramKind::kLayers ? "relief_layers"
                                                        : "relief_march";
      p = gl::buildProgram(
          gl_, name, shaderText(defines, {"common.glsl"}, back ? "relief.vert" : "fullscreen.vert"),
          shaderText(defines, {"common.glsl", "relief_common.glsl"},
                     back ? "relief_back.frag" : "relief_march.frag"));
      break;
    }
  }
  return cache_.emplace(key, std::move(p)).first->second;
}

void Uniforms::set(const char* name, int v) const {
  gl_.ProgramUniform1i(id_, location(name), v);
}
void Uniforms::set(const char* name, float v) const {
  gl_.ProgramUniform1f(id_, location(name), v);
}
void Uniforms::set(const char* name, const glm::vec2& v) const {
  gl_.ProgramUniform2f(id_, location(name), v.x, v.y);
}
void Uniforms::set(const char* name, const glm::vec3& v) const {
  gl_.ProgramUniform3f(id_, location(name), v.x, v.y, v.z);
}
void Uniforms::set(const char* name, const glm::mat4& m) const {
  gl_.ProgramUniformMatrix4fv(id_, location(name), 1, GL_FALSE, glm::value_ptr(m));
}

}  // namespace windworn::render_detail
