// An offscreen OpenGL 4.5 core context behind one small interface (docs/design.md §5). Two backends
// render the same llvmpipe pixels: OSMesa (Mesa <= 25.0) and EGL surfaceless
// (EGL_PLATFORM_SURFACELESS_MESA through libglvnd's libEGL; what remains after Mesa 25.1 removed
// OSMesa). Both libraries are opened at run time (dlopen), so a binary runs where either exists,
// and every GL entry point is loaded through the backend's GetProcAddress: no loader library.
// The context draws into framebuffer objects only; it owns no default framebuffer to speak of.
#pragma once

#include <memory>
#include <optional>
#include <string>

namespace windworn {

enum class GlBackend { kOsMesa, kEgl };

/// "osmesa" or "egl".
std::string glBackendName(GlBackend backend);

/// Parses a backend name ("osmesa" | "egl", case-sensitive). Throws InputError naming `origin`
/// (e.g. "WINDWORN_GL") for anything else.
GlBackend parseGlBackend(const std::string& name, const std::string& origin);

/// The backend chosen by the environment: WINDWORN_GL=osmesa|egl, default osmesa.
GlBackend glBackendFromEnvironment();

/// A current-able offscreen GL 4.5 core context (RAII: destroyed with the object).
class GlContext {
 public:
  using Proc = void (*)();

  /// Creates a context for drawing `width` x `height` frames (FBOs of any size may be used).
  /// Throws windworn::Error with one line saying what is missing (library, version, driver)
  /// when no context can be made. Without `backend`, glBackendFromEnvironment() decides.
  static std::unique_ptr<GlContext> create(int width, int height,
                                           std::optional<GlBackend> backend = std::nullopt);

  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// Makes this context current on the calling thread.
  virtual void makeCurrent() = 0;
  /// A GL entry point by name (core functions included); null when unknown.
  virtual Proc procAddress(const char* name) const = 0;
  virtual GlBackend backend() const = 0;

  /// "llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6, osmesa".
  std::string description() const { return description_; }
  /// GL_RENDERER alone, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  std::string renderer() const { return renderer_; }

 protected:
  GlContext() = default;
  /// Checks the version (>= 4.5 core) and fills description_/renderer_. Call once current.
  void finishInit();

 private:
  std::string description_, renderer_;
};

}  // namespace windworn
