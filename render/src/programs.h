// The renderer's GLSL programs, compiled on first use from the embedded shaders
// (shader_sources.h) with compile-time switches (llvmpipe executes both sides of every branch,
// so a disabled feature must not be in the code), and a helper that sets their uniforms. Every
// shader is `#version 450 core`, its switches, shaders/bindings.h, the files it includes
// (common.glsl, relief_common.glsl), then its own file from `#line 1`.
#pragma once

#include <map>
#include <utility>

#include <glm/glm.hpp>

#include "gl_resources.h"

namespace windworn::render_detail {

enum class ProgramKind {
  kEntryFaces,  // relief.vert + relief_id.frag
  kMarch,       // fullscreen.vert + relief_march.frag, LAYERS 0: one or two entry faces
  kMarch3,      // the same, LAYERS 1: three or more entry faces
  kLayers,      // the same, LAYERS 2: the entries in between
  kBackFaces,   // relief.vert + relief_back.frag, BACK_PASS 1
  kMesh,        // mesh.vert + mesh.frag
  kMarker,      // marker.vert + marker.frag
};

class Programs {
 public:
  explicit Programs(const gl::Api& gl) : gl_(gl) {}
  /// The program, compiled on first use; `self_shadows` (SELF_SHADOWS) matters to the relief
  /// march and back-face programs only. windworn::Error when it does not compile.
  const gl::Object& get(ProgramKind kind, bool self_shadows = false);

 private:
  const gl::Api& gl_;
  std::map<std::pair<ProgramKind, bool>, gl::Object> cache_;
};

/// Sets uniforms of one program by name (locations looked up per call: a handful per frame).
class Uniforms {
 public:
  Uniforms(const gl::Api& gl, const gl::Object& program) : gl_(gl), id_(program.id()) {}
  void set(const char* name, int v) const;
  void set(const char* name, float v) const;
  void set(const char* name, const glm::vec2& v) const;
  void set(const char* name, const glm::vec3& v) const;
  void set(const char* name, const glm::mat4& m) const;

 private:
  GLint location(const char* name) const { return gl_.GetUniformLocation(id_, name); }
  const gl::Api& gl_;
  GLuint id_;
};

}  // namespace windworn::render_detail
