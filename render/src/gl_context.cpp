// The two offscreen context backends (OSMesa, EGL surfaceless), opened with dlopen so that the
// binary needs neither library at link time. (GL/osmesa.h brings GL/gl.h, so this file does not
// see glcorearb.h; the entry-point table lives in gl_api.cpp.)
#include "windworn/gl_context.h"

#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {

std::string glBackendName(GlBackend backend) {
  return backend == GlBackend::kEgl ? "egl" : "osmesa";
}

GlBackend parseGlBackend(const std::string& name, const std::string& origin) {
  if (name == "osmesa") return GlBackend::kOsMesa;
  if (name == "egl") return GlBackend::kEgl;
  throw InputError(origin, fmt::format("unknown GL backend '{}' (valid: osmesa, egl)", name));
}

GlBackend glBackendFromEnvironment() {
  const char* env = std::getenv("WINDWORN_GL");
  if (!env || !*env) return GlBackend::kOsMesa;
  return parseGlBackend(env, "WINDWORN_GL");
}

void GlContext::finishInit() {
  using GetString = const GLubyte* (*)(GLenum);
  using GetIntegerv = void (*)(GLenum, GLint*);
  auto get_string = reinterpret_cast<GetString>(procAddress("glGetString"));
  auto get_integer = reinterpret_cast<GetIntegerv>(procAddress("glGetIntegerv"));
  if (!get_string || !get_integer)
    throw Error("OpenGL (" + glBackendName(backend()) + "): glGetString not available");
  GLint major = 0, minor = 0, mask = 0;
  get_integer(GL_MAJOR_VERSION, &major);
  get_integer(GL_MINOR_VERSION, &minor);
  get_integer(GL_CONTEXT_PROFILE_MASK, &mask);
  auto str = [&](GLenum e) {
    const auto* s = reinterpret_cast<const char*>(get_string(e));
    return std::string(s ? s : "?");
  };
  renderer_ = str(GL_RENDERER);
  description_ =
      fmt::format("{}, OpenGL {}, {}", renderer_, str(GL_VERSION), glBackendName(backend()));
  if (major * 10 + minor < 45 || !(mask & GL_CONTEXT_CORE_PROFILE_BIT))
    throw Error(
        fmt::format("OpenGL ({}): got {}.{}{}, need a 4.5 core context (Mesa >= 20 "
                    "llvmpipe provides one)",
                    glBackendName(backend()), major, minor,
                    (mask & GL_CONTEXT_CORE_PROFILE_BIT) ? " core" : ""));
}

namespace {

/// A dlopen handle. It is never closed: Mesa keeps process-wide state (llvmpipe's threads,
/// LLVM) that does not survive being unloaded, and what it holds at exit must stay attributable
/// to its library (the asan preset's LeakSanitizer suppressions match on library names).
class Library {
 public:
  explicit Library(std::initializer_list<const char*> names) {
    for (const char* n : names) {
      handle_ = dlopen(n, RTLD_NOW | RTLD_LOCAL);
      if (handle_) {
        name_ = n;
        return;
      }
    }
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  explicit operator bool() const { return handle_ != nullptr; }
  template <class F>
  F symbol(const char* name) const {
    return reinterpret_cast<F>(dlsym(handle_, name));
  }

 private:
  void* handle_ = nullptr;
  std::string name_;
};

// ---------------------------------------------------------------------------------------------
// OSMesa: OSMesaCreateContextAttribs with a 4.5 core profile, current on a small RGBA buffer
// (all drawing goes to FBOs).

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext(int width, int height)
      : lib_({"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
    if (!lib_)
      throw Error(
          "OpenGL (osmesa): cannot load libOSMesa.so.8 (install libosmesa6, or set "
          "WINDWORN_GL=egl)");
    create_ = lib_.symbol<decltype(&OSMesaCreateContextAttribs)>("OSMesaCreateContextAttribs");
    destroy_ = lib_.symbol<decltype(&OSMesaDestroyContext)>("OSMesaDestroyContext");
    make_current_ = lib_.symbol<decltype(&OSMesaMakeCurrent)>("OSMesaMakeCurrent");
    get_proc_ = lib_.symbol<decltype(&OSMesaGetProcAddress)>("OSMesaGetProcAddress");
    if (!create_ || !destroy_ || !make_current_ || !get_proc_)
      throw Error("OpenGL (osmesa): libOSMesa lacks OSMesaCreateContextAttribs (need Mesa >= 17)");
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           4,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           5,
                           0};
    context_ = create_(attribs, nullptr);
    if (!context_)
      throw Error(
          "OpenGL (osmesa): OSMesaCreateContextAttribs failed for a 4.5 core context "
          "(need Mesa >= 20 with llvmpipe)");
    width_ = std::max(width, 1);
    height_ = std::max(height, 1);
    buffer_.assign(size_t(width_) * size_t(height_), 0u);
    makeCurrent();
    finishInit();
  }
  ~OsMesaContext() override {
    if (context_) destroy_(context_);
  }
  void makeCurrent() override {
    if (!make_current_(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
      throw Error("OpenGL (osmesa): OSMesaMakeCurrent failed");
  }
  Proc procAddress(const char* name) const override { return get_proc_(name); }
  GlBackend backend() const override { return GlBackend::kOsMesa; }

 private:
  Library lib_;
  decltype(&OSMesaCreateContextAttribs) create_ = nullptr;
  decltype(&OSMesaDestroyContext) destroy_ = nullptr;
  decltype(&OSMesaMakeCurrent) make_current_ = nullptr;
  decltype(&OSMesaGetProcAddress) get_proc_ = nullptr;
  OSMesaContext context_ = nullptr;
  int width_ = 1, height_ = 1;
  std::vector<uint32_t> buffer_;
};

// ---------------------------------------------------------------------------------------------
// EGL surfaceless: EGL_MESA_platform_surfaceless display, desktop GL API, a 4.5 core context
// made current with no surface (EGL_KHR_surfaceless_context).

class EglContext final : public GlContext {
 public:
  EglContext() : lib_({"libEGL.so.1", "libEGL.so"}) {
    if (!lib_)
      throw Error(
          "OpenGL (egl): cannot load libEGL.so.1 (install libegl1 and libegl-mesa0, or "
          "set WINDWORN_GL=osmesa)");
    get_proc_ = lib_.symbol<PFNEGLGETPROCADDRESSPROC>("eglGetProcAddress");
    if (!get_proc_) throw Error("OpenGL (egl): libEGL lacks eglGetProcAddress");
    auto query_string = load<PFNEGLQUERYSTRINGPROC>("eglQueryString");
    const char* client = query_string ? query_string(EGL_NO_DISPLAY, EGL_EXTENSIONS) : nullptr;
    if (!client || !std::strstr(client, "EGL_MESA_platform_surfaceless"))
      throw Error(
          "OpenGL (egl): EGL_MESA_platform_surfaceless not available (install "
          "libegl-mesa0)");
    auto get_display = load<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
    initialize_ = load<PFNEGLINITIALIZEPROC>("eglInitialize");
    terminate_ = load<PFNEGLTERMINATEPROC>("eglTerminate");
    auto bind_api = load<PFNEGLBINDAPIPROC>("eglBindAPI");
    auto choose_config = load<PFNEGLCHOOSECONFIGPROC>("eglChooseConfig");
    auto create_context = load<PFNEGLCREATECONTEXTPROC>("eglCreateContext");
    destroy_context_ = load<PFNEGLDESTROYCONTEXTPROC>("eglDestroyContext");
    make_current_ = load<PFNEGLMAKECURRENTPROC>("eglMakeCurrent");
    if (!get_display || !initialize_ || !terminate_ || !bind_api || !choose_config ||
        !create_context || !destroy_context_ || !make_current_)
      throw Error("OpenGL (egl): libEGL lacks EGL 1.4 entry points");
    display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (display_ == EGL_NO_DISPLAY || !initialize_(display_, &major, &minor))
      throw Error("OpenGL (egl): cannot initialize the surfaceless display");
    initialized_ = true;
    if (!bind_api(EGL_OPENGL_API)) throw Error("OpenGL (egl): desktop OpenGL API not available");
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    choose_config(display_, config_attribs, &config, 1, &count);
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      4,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      5,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    context_ = create_context(display_, count > 0 ? config : EGLConfig(nullptr), EGL_NO_CONTEXT,
                              context_attribs);
    if (context_ == EGL_NO_CONTEXT)
      throw Error("OpenGL (egl): eglCreateContext failed for a 4.5 core context");
    makeCurrent();
    finishInit();
  }
  ~EglContext() override {
    if (context_ != EGL_NO_CONTEXT) {
      make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      destroy_context_(display_, context_);
    }
    // eglTerminate would tear down every context on this display (shared per process by
    // libglvnd), so the display is left initialized.
  }
  void makeCurrent() override {
    if (!make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw Error(
          "OpenGL (egl): eglMakeCurrent without a surface failed "
          "(EGL_KHR_surfaceless_context missing?)");
  }
  Proc procAddress(const char* name) const override { return get_proc_(name); }
  GlBackend backend() const override { return GlBackend::kEgl; }

 private:
  template <class F>
  F load(const char* name) const {
    if (F f = lib_.symbol<F>(name)) return f;
    return reinterpret_cast<F>(get_proc_(name));
  }

  Library lib_;
  PFNEGLGETPROCADDRESSPROC get_proc_ = nullptr;
  PFNEGLINITIALIZEPROC initialize_ = nullptr;
  PFNEGLTERMINATEPROC terminate_ = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context_ = nullptr;
  PFNEGLMAKECURRENTPROC make_current_ = nullptr;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  bool initialized_ = false;
};

}  // namespace

std::unique_ptr<GlContext> GlContext::create(int width, int height,
                                             std::optional<GlBackend> backend) {
  const GlBackend b = backend ? *backend : glBackendFromEnvironment();
  if (b == GlBackend::kEgl) return std::make_unique<EglContext>();
  return std::make_unique<OsMesaContext>(width, height);
}

}  // namespace windworn
