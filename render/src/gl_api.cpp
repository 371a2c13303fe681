// The GL entry-point table and the GL object helpers (see gl_api.h).
#include "gl_api.h"

#include <algorithm>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {

// ---------------------------------------------------------------------------------------------
// The entry-point table and object helpers.

namespace gl {

void Api::load(const GlContext& context) {
#define WINDWORN_GL_LOAD(type, name)                              \
  name = reinterpret_cast<type>(context.procAddress("gl" #name)); \
  if (!name)                                                      \
    throw Error("OpenGL (" + glBackendName(context.backend()) +   \
                "): entry point gl" #name " missing");
  WINDWORN_GL_FUNCTIONS(WINDWORN_GL_LOAD)
#undef WINDWORN_GL_LOAD
}

void Api::check(const char* what) const {
  const GLenum e = GetError();
  if (e != GL_NO_ERROR)
    throw Error(fmt::format("OpenGL: {}: GL error 0x{:04x}", what, unsigned(e)));
}

Object createTexture(const Api& gl, GLenum target) {
  GLuint id = 0;
  gl.CreateTextures(target, 1, &id);
  return Object(&gl, id, [](const Api& a, GLuint i) { a.DeleteTextures(1, &i); });
}

Object createBuffer(const Api& gl) {
  GLuint id = 0;
  gl.CreateBuffers(1, &id);
  return Object(&gl, id, [](const Api& a, GLuint i) { a.DeleteBuffers(1, &i); });
}

Object createFramebuffer(const Api& gl) {
  GLuint id = 0;
  gl.CreateFramebuffers(1, &id);
  return Object(&gl, id, [](const Api& a, GLuint i) { a.DeleteFramebuffers(1, &i); });
}

Object createVertexArray(const Api& gl) {
  GLuint id = 0;
  gl.CreateVertexArrays(1, &id);
  return Object(&gl, id, [](const Api& a, GLuint i) { a.DeleteVertexArrays(1, &i); });
}

Object createQuery(const Api& gl, GLenum target) {
  GLuint id = 0;
  gl.CreateQueries(target, 1, &id);
  return Object(&gl, id, [](const Api& a, GLuint i) { a.DeleteQueries(1, &i); });
}

namespace {

Object compile(const Api& gl, GLenum stage, const std::string& name, const std::string& source) {
  Object shader(&gl, gl.CreateShader(stage), [](const Api& a, GLuint i) { a.DeleteShader(i); });
  const char* text = source.c_str();
  const GLint length = GLint(source.size());
  gl.ShaderSource(shader.id(), 1, &text, &length);
  gl.CompileShader(shader.id());
  GLint ok = 0;
  gl.GetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint log_length = 0;
    gl.GetShaderiv(shader.id(), GL_INFO_LOG_LENGTH, &log_length);
    std::string log(size_t(std::max(log_length, 1)), '\0');
    gl.GetShaderInfoLog(shader.id(), GLsizei(log.size()), nullptr, log.data());
    throw Error(fmt::format("GLSL: {} ({} shader) does not compile:\n{}", name,
                            stage == GL_VERTEX_SHADER ? "vertex" : "fragment", log.c_str()));
  }
  return shader;
}

}  // namespace

Object buildProgram(const Api& gl, const std::string& name, const std::string& vertex,
                    const std::string& fragment) {
  const Object vs = compile(gl, GL_VERTEX_SHADER, name, vertex);
  const Object fs = compile(gl, GL_FRAGMENT_SHADER, name, fragment);
  Object program(&gl, gl.CreateProgram(), [](const Api& a, GLuint i) { a.DeleteProgram(i); });
  gl.AttachShader(program.id(), vs.id());
  gl.AttachShader(program.id(), fs.id());
  gl.LinkProgram(program.id());
  GLint ok = 0;
  gl.GetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint log_length = 0;
    gl.GetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &log_length);
    std::string log(size_t(std::max(log_length, 1)), '\0');
    gl.GetProgramInfoLog(program.id(), GLsizei(log.size()), nullptr, log.data());
    throw Error(fmt::format("GLSL: {} does not link:\n{}", name, log.c_str()));
  }
  return program;
}

}  // namespace gl
}  // namespace windworn
