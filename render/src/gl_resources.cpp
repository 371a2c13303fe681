// The GL object helpers (see gl_resources.h).
#include "gl_resources.h"

#include <algorithm>

#include <fmt/format.h>

#include "shaders/bindings.h"
#include "windworn/error.h"

namespace windworn::gl {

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

Object makeTexture2D(const Api& gl, GLenum internal_format, int w, int h, GLenum filter) {
  Object t = createTexture(gl, GL_TEXTURE_2D);
  gl.TextureStorage2D(t.id(), 1, internal_format, w, h);
  gl.TextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GLint(filter));
  gl.TextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GLint(filter));
  gl.TextureParameteri(t.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.TextureParameteri(t.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

void uploadTexture2D(const Api& gl, const Object& t, int w, int h, GLenum format, GLenum type,
                     const void* data) {
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TextureSubImage2D(t.id(), 0, 0, 0, w, h, format, type, data);
}

TexelBuffer makeTexelBuffer(const Api& gl, GLenum format, const void* data, size_t bytes,
                            GLbitfield flags) {
  TexelBuffer b;
  b.buffer = createBuffer(gl);
  gl.NamedBufferStorage(b.buffer.id(), GLsizeiptr(bytes), data, flags);
  b.texture = createTexture(gl, GL_TEXTURE_BUFFER);
  gl.TextureBuffer(b.texture.id(), format, b.buffer.id());
  return b;
}

IndexedMesh uploadIndexedMesh(const Api& gl, const std::vector<float>& positions,
                              const std::vector<uint32_t>& indices) {
  IndexedMesh m;
  m.vbo = createBuffer(gl);
  gl.NamedBufferStorage(m.vbo.id(), GLsizeiptr(positions.size() * sizeof(float)), positions.data(),
                        0);
  m.ibo = createBuffer(gl);
  gl.NamedBufferStorage(m.ibo.id(), GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(),
                        0);
  m.vao = createVertexArray(gl);
  const GLuint attrib = WINDWORN_ATTRIB_POSITION;
  gl.VertexArrayVertexBuffer(m.vao.id(), attrib, m.vbo.id(), 0, 3 * sizeof(float));
  gl.VertexArrayElementBuffer(m.vao.id(), m.ibo.id());
  gl.EnableVertexArrayAttrib(m.vao.id(), attrib);
  gl.VertexArrayAttribFormat(m.vao.id(), attrib, 3, GL_FLOAT, GL_FALSE, 0);
  gl.VertexArrayAttribBinding(m.vao.id(), attrib, attrib);
  m.index_count = GLsizei(indices.size());
  return m;
}

Object makeFramebuffer(const Api& gl, std::initializer_list<const Object*> colors,
                       const Object* depth_stencil, const std::string& what) {
  Object f = createFramebuffer(gl);
  std::vector<GLenum> bufs;
  for (const Object* c : colors) {
    const GLenum attachment = GLenum(GL_COLOR_ATTACHMENT0 + bufs.size());
    gl.NamedFramebufferTexture(f.id(), attachment, c->id(), 0);
    bufs.push_back(attachment);
  }
  if (depth_stencil)
    gl.NamedFramebufferTexture(f.id(), GL_DEPTH_STENCIL_ATTACHMENT, depth_stencil->id(), 0);
  gl.NamedFramebufferDrawBuffers(f.id(), GLsizei(bufs.size()), bufs.data());
  if (gl.CheckNamedFramebufferStatus(f.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error(fmt::format("OpenGL: {} incomplete", what));
  return f;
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

}  // namespace windworn::gl
