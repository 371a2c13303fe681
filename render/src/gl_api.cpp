// The GL entry-point table (see gl_api.h).
#include "gl_api.h"

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn::gl {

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

}  // namespace windworn::gl
