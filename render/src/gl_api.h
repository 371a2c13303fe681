// The GL 4.5 entry points the renderer uses, loaded through the context's GetProcAddress into a
// plain table (no GLEW/glad: Debian has no glad, and the set is small). Internal to
// windworn::render; the GL objects are in gl_resources.h.
#pragma once

#include <GL/glcorearb.h>

#include "windworn/gl_context.h"

namespace windworn::gl {

#define WINDWORN_GL_FUNCTIONS(X)                                       \
  X(PFNGLGETSTRINGPROC, GetString)                                     \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                 \
  X(PFNGLGETERRORPROC, GetError)                                       \
  X(PFNGLENABLEPROC, Enable)                                           \
  X(PFNGLDISABLEPROC, Disable)                                         \
  X(PFNGLVIEWPORTPROC, Viewport)                                       \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                     \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                     \
  X(PFNGLCULLFACEPROC, CullFace)                                       \
  X(PFNGLFRONTFACEPROC, FrontFace)                                     \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                                 \
  X(PFNGLFINISHPROC, Finish)                                           \
  X(PFNGLCREATETEXTURESPROC, CreateTextures)                           \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                           \
  X(PFNGLTEXTURESTORAGE2DPROC, TextureStorage2D)                       \
  X(PFNGLTEXTURESUBIMAGE2DPROC, TextureSubImage2D)                     \
  X(PFNGLTEXTUREPARAMETERIPROC, TextureParameteri)                     \
  X(PFNGLTEXTUREBUFFERPROC, TextureBuffer)                             \
  X(PFNGLBINDTEXTUREUNITPROC, BindTextureUnit)                         \
  X(PFNGLGETTEXTURESUBIMAGEPROC, GetTextureSubImage)                   \
  X(PFNGLCOPYIMAGESUBDATAPROC, CopyImageSubData)                       \
  X(PFNGLCREATEBUFFERSPROC, CreateBuffers)                             \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                             \
  X(PFNGLNAMEDBUFFERSTORAGEPROC, NamedBufferStorage)                   \
  X(PFNGLNAMEDBUFFERSUBDATAPROC, NamedBufferSubData)                   \
  X(PFNGLBINDBUFFERBASEPROC, BindBufferBase)                           \
  X(PFNGLCREATEFRAMEBUFFERSPROC, CreateFramebuffers)                   \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                   \
  X(PFNGLNAMEDFRAMEBUFFERTEXTUREPROC, NamedFramebufferTexture)         \
  X(PFNGLNAMEDFRAMEBUFFERDRAWBUFFERSPROC, NamedFramebufferDrawBuffers) \
  X(PFNGLNAMEDFRAMEBUFFERREADBUFFERPROC, NamedFramebufferReadBuffer)   \
  X(PFNGLCHECKNAMEDFRAMEBUFFERSTATUSPROC, CheckNamedFramebufferStatus) \
  X(PFNGLCLEARNAMEDFRAMEBUFFERFVPROC, ClearNamedFramebufferfv)         \
  X(PFNGLCLEARNAMEDFRAMEBUFFERUIVPROC, ClearNamedFramebufferuiv)       \
  X(PFNGLCLEARNAMEDFRAMEBUFFERFIPROC, ClearNamedFramebufferfi)         \
  X(PFNGLSTENCILFUNCPROC, StencilFunc)                                 \
  X(PFNGLSTENCILOPPROC, StencilOp)                                     \
  X(PFNGLSTENCILMASKPROC, StencilMask)                                 \
  X(PFNGLTEXTUREBARRIERPROC, TextureBarrier)                           \
  X(PFNGLENABLEIPROC, Enablei)                                         \
  X(PFNGLDISABLEIPROC, Disablei)                                       \
  X(PFNGLBLENDEQUATIONPROC, BlendEquation)                             \
  X(PFNGLCREATEQUERIESPROC, CreateQueries)                             \
  X(PFNGLDELETEQUERIESPROC, DeleteQueries)                             \
  X(PFNGLBEGINQUERYPROC, BeginQuery)                                   \
  X(PFNGLENDQUERYPROC, EndQuery)                                       \
  X(PFNGLBEGINCONDITIONALRENDERPROC, BeginConditionalRender)           \
  X(PFNGLENDCONDITIONALRENDERPROC, EndConditionalRender)               \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                         \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                   \
  X(PFNGLCREATEVERTEXARRAYSPROC, CreateVertexArrays)                   \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                   \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                         \
  X(PFNGLVERTEXARRAYVERTEXBUFFERPROC, VertexArrayVertexBuffer)         \
  X(PFNGLVERTEXARRAYELEMENTBUFFERPROC, VertexArrayElementBuffer)       \
  X(PFNGLENABLEVERTEXARRAYATTRIBPROC, EnableVertexArrayAttrib)         \
  X(PFNGLVERTEXARRAYATTRIBFORMATPROC, VertexArrayAttribFormat)         \
  X(PFNGLVERTEXARRAYATTRIBBINDINGPROC, VertexArrayAttribBinding)       \
  X(PFNGLCREATESHADERPROC, CreateShader)                               \
  X(PFNGLDELETESHADERPROC, DeleteShader)                               \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                               \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                             \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                 \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                       \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                             \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                             \
  X(PFNGLATTACHSHADERPROC, AttachShader)                               \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                 \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                               \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                   \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                   \
  X(PFNGLPROGRAMUNIFORM1IPROC, ProgramUniform1i)                       \
  X(PFNGLPROGRAMUNIFORM1FPROC, ProgramUniform1f)                       \
  X(PFNGLPROGRAMUNIFORM2FPROC, ProgramUniform2f)                       \
  X(PFNGLPROGRAMUNIFORM3FPROC, ProgramUniform3f)                       \
  X(PFNGLPROGRAMUNIFORM4FPROC, ProgramUniform4f)                       \
  X(PFNGLPROGRAMUNIFORM3FVPROC, ProgramUniform3fv)                     \
  X(PFNGLPROGRAMUNIFORMMATRIX4FVPROC, ProgramUniformMatrix4fv)         \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                   \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)

/// The loaded entry points: `api.DrawArrays(...)`.
struct Api {
#define WINDWORN_GL_MEMBER(type, name) type name = nullptr;
  WINDWORN_GL_FUNCTIONS(WINDWORN_GL_MEMBER)
#undef WINDWORN_GL_MEMBER

  /// Loads every entry point from the (current) context; windworn::Error naming the first
  /// missing one.
  void load(const GlContext& context);
  /// Throws windworn::Error("<what>: GL error 0x...") when glGetError reports one.
  void check(const char* what) const;
};

}  // namespace windworn::gl
