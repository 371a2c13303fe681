// The renderer's GL objects in one place: an owning handle per GL object name (RAII), and the
// few shapes the renderer makes of them: 2D textures, texel buffers, position-only indexed
// meshes, frame buffers, linked programs. Internal to windworn::render.
#pragma once

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "gl_api.h"

namespace windworn::gl {

/// An owning GL object name with its deleter; movable, not copyable.
class Object {
 public:
  using Deleter = void (*)(const Api&, GLuint);
  Object() = default;
  Object(const Api* api, GLuint id, Deleter deleter) : api_(api), id_(id), deleter_(deleter) {}
  Object(Object&& o) noexcept { *this = std::move(o); }
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      reset();
      api_ = std::exchange(o.api_, nullptr);
      id_ = std::exchange(o.id_, 0u);
      deleter_ = std::exchange(o.deleter_, nullptr);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  ~Object() { reset(); }

  void reset() {
    if (api_ && id_ && deleter_) deleter_(*api_, id_);
    id_ = 0;
  }
  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }

 private:
  const Api* api_ = nullptr;
  GLuint id_ = 0;
  Deleter deleter_ = nullptr;
};

Object createTexture(const Api& gl, GLenum target);
Object createBuffer(const Api& gl);
Object createFramebuffer(const Api& gl);
Object createVertexArray(const Api& gl);
Object createQuery(const Api& gl, GLenum target);

/// A 2D texture with one level, clamped to its edges, `filter` for both minification and
/// magnification.
Object makeTexture2D(const Api& gl, GLenum internal_format, int width, int height, GLenum filter);
/// Replaces the whole of level 0 (rows tightly packed).
void uploadTexture2D(const Api& gl, const Object& texture, int width, int height, GLenum format,
                     GLenum type, const void* data);

/// A buffer seen by shaders as a samplerBuffer / usamplerBuffer (texelFetch): llvmpipe fetches
/// texels with vector gathers, but loads a storage buffer lane by lane.
struct TexelBuffer {
  Object buffer, texture;
};
/// Immutable storage of `bytes` from `data` (nullptr: uninitialised; `flags`
/// GL_DYNAMIC_STORAGE_BIT for NamedBufferSubData updates) seen as texels of `format`.
TexelBuffer makeTexelBuffer(const Api& gl, GLenum format, const void* data, size_t bytes,
                            GLbitfield flags = 0);

/// A position-only indexed triangle mesh (attribute WINDWORN_ATTRIB_POSITION: vec3).
struct IndexedMesh {
  Object vbo, ibo, vao;
  GLsizei index_count = 0;
};
IndexedMesh uploadIndexedMesh(const Api& gl, const std::vector<float>& positions,
                              const std::vector<uint32_t>& indices);

/// A frame buffer with `colors` at colour attachments 0, 1, ... (all drawn) and an optional
/// depth-stencil texture; windworn::Error naming `what` when incomplete.
Object makeFramebuffer(const Api& gl, std::initializer_list<const Object*> colors,
                       const Object* depth_stencil, const std::string& what);

/// Compiles and links a program from vertex and fragment sources; windworn::Error with the
/// info log (and `name`) on failure.
Object buildProgram(const Api& gl, const std::string& name, const std::string& vertex,
                    const std::string& fragment);

}  // namespace windworn::gl
