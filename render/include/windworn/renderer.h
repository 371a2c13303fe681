// The renderer (seed §3.5, docs/design.md §5): frames of a model or state bundle, offscreen on an
// OpenGL 4.5 core context (OSMesa or EGL, llvmpipe).
//
// Relief mode (default) ray-casts the displacement atlas on the base mesh (the outer shell): a
// cheap raster pass finds, per pixel, the base triangle where the view ray enters the shell (the
// nearest and the farthest front face: two shell layers), then a screen pass (over the tiles the
// shell covers) marches each ray through the shell layer in the tangent frame of the base
// triangle under it, crossing to the adjacent triangle across an edge (so seams and sharp rims
// are no special case): linear search with safe steps (from a per-triangle slope bound) then
// binary refinement and a secant step (Policarpo et al. 2005) against the displaced surface
// P = B - d N_B sampled from the atlas, over a per-triangle depth interval. Rays that leave the
// shell without a hit are discarded, which gives the displaced silhouette (the aim of Chen & Chang
// 2008, here by walking the shell instead of per-vertex curvature); the hit's depth is the frame's
// depth. With the eye inside (or next to) the model's bounding box, a back-face pass marches back
// from where the ray leaves the shell, for what the front faces cut by the near plane cannot show.
//
// Mesh mode is the reference (the seed's "CPU method"): one vertex per atlas texel that has data
// (valid or gutter), two triangles per 2x2 block of texels of one chart, rasterized. Both modes
// share the per-texel normals, albedo and lighting, so their images differ only by the geometry
// method.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "windworn/bundle.h"
#include "windworn/gl_context.h"

namespace windworn {

enum class RenderMode { kRelief, kMesh };

/// "relief" | "mesh" -> mode; InputError naming `origin` (e.g. "--mode") otherwise.
RenderMode parseRenderMode(const std::string& name, const std::string& origin);
std::string renderModeName(RenderMode mode);

/// How the area around the object is filled.
struct Background {
  enum class Kind { kGradient, kSolid, kTransparent };
  Kind kind = Kind::kGradient;                          // studio gradient (default)
  std::array<float, 3> top = {0.86f, 0.88f, 0.91f};     // sRGB, [0, 1]: gradient top / solid colour
  std::array<float, 3> bottom = {0.60f, 0.62f, 0.66f};  // sRGB, [0, 1]: gradient bottom
};

/// "gradient" | "transparent" | "R,G,B" (sRGB in [0, 1]) | "#rrggbb". InputError otherwise.
Background parseBackground(const std::string& text, const std::string& origin);

/// When relief mode draws the shell's back faces (a second pass, for pixels the front pass left
/// empty). With the eye outside the shell every view ray enters it through a front face, so
/// `kAuto` runs the pass only when the eye is inside (or within a near-plane distance of) the
/// shell's bounding box.
enum class BackfacePass { kAuto, kAlways, kNever };

/// One plain parameter struct for the renderer; each field: meaning, range, default.
struct RenderOptions {
  int width = 800;   // frame width, pixels, [1, 8192]
  int height = 800;  // frame height, pixels, [1, 8192]
  RenderMode mode = RenderMode::kRelief;
  int linear_steps = 32;      // relief: linear-search steps per ray, [2, 512]
  int binary_steps = 4;       // relief: binary-refinement steps (then a secant step), [0, 32]
  bool self_shadows = false;  // relief: a second ray toward the key light
  bool heatmap = false;       // tint by cumulative erosion (warm) / deposition (cool)
  bool exposure_tint = true;  // freshly exposed rock (d > d0) a shade lighter
  bool wind_marker = true;    // the wind-source ball of the seed's figures
  BackfacePass backfaces = BackfacePass::kAuto;  // relief: back-face pass (see BackfacePass)
  int supersample = 1;                           // render at k x size and box-filter down, [1, 4]
  Background background;
  std::optional<GlBackend> backend;  // empty: WINDWORN_GL or osmesa
};

/// Throws InputError("<origin>: ...") when a field is out of range.
void validateRenderOptions(const RenderOptions& options, const std::string& origin);

/// An orbit camera around the bbox centre: y is up; azimuth 0 looks from +z, positive azimuth
/// turns the camera towards +x; elevation lifts it towards +y.
struct Camera {
  double azimuth = 0.0;     // degrees, any
  double elevation = 20.0;  // degrees, (-90, 90)
  double distance = 1.75;   // eye to target, multiples of the bbox diagonal, (0, 100]
  double fov = 35.0;        // vertical field of view, degrees, (1, 170)
  std::optional<std::array<double, 3>> target;  // model units; empty: the bbox centre
};

/// Parses "azimuth=30,elevation=20,distance=1.6,fov=35[,target=x:y:z]" (any subset, any order;
/// short keys az, el, dist also accepted) on top of `base`. InputError naming `origin` on an
/// unknown key, a bad number or an out-of-range value.
Camera parseCamera(const std::string& text, const std::string& origin, Camera base = {});
std::string cameraToString(const Camera& camera);

/// Which extra buffers render() reads back.
struct RenderOutputs {
  bool depth = false;   // eye-space depth along the view axis (model units), +inf on background
  bool normal = false;  // world-space unit normal, 0 on background
  bool linear = false;  // rgba_linear: linear-light float RGBA (for EXR) instead of sRGB 8-bit
};

/// A frame, rows top-down, RGBA interleaved.
struct RenderResult {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;       // sRGB 8-bit, background composited (alpha 0 where the
                                   //   background is transparent); empty when linear
  std::vector<float> rgba_linear;  // linear float RGBA, when RenderOutputs::linear
  std::vector<uint8_t> coverage;   // 0/255 per pixel: object or marker drawn (before the
                                   //   background), box-filtered when supersampled
  std::vector<float> depth;        // width*height, when asked
  std::vector<float> normal;       // 3*width*height interleaved, when asked
  double render_ms = 0;            // GPU work + read-back of this frame
};

/// Statistics of the current displacement, kept by the renderer (cheap CPU reductions).
struct DisplacementStats {
  float max_depth = 0;      // max d over texels with data
  float max_eroded = 0;     // max eroded_total (0 when not given)
  float max_deposited = 0;  // max deposited_total
};

class Renderer {
 public:
  /// Creates the GL context and compiles the programs. Throws InputError on bad options and
  /// windworn::Error when no GL 4.5 context can be made.
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads a model: its maps as textures, the base mesh with per-triangle frames and
  /// adjacency (relief), or the texel-density index buffer (mesh). Uses the model's d0 as the
  /// displacement until setDisplacement. The model must outlive nothing: data is copied.
  void setModel(const ModelBundle& model);

  /// The current displacement d (1 channel, atlas size) and, optionally, cumulative erosion and
  /// deposition maps (for the heat map). Called once per simulation step; derives the per-texel
  /// height field, normals and albedo on the CPU (two threads, O(texels)) and uploads them (about
  /// 11 ms at 512^2, 40 ms at 1024^2 on two idle cores); no geometry is rebuilt.
  /// `holes` (optional, 1 channel): texels > 0.5 have no surface (parts a simulation eroded
  /// through: a state's eroded_through map); the relief mode shows them as holes.
  void setDisplacement(const PlanarImage& d, const PlanarImage* eroded_total = nullptr,
                       const PlanarImage* deposited_total = nullptr,
                       const PlanarImage* holes = nullptr);

  /// Renders one frame. `wind_from`: direction the wind comes from (the marker ball is drawn at
  /// the bbox centre + unit(wind_from) * 0.75 * diagonal, pulled in until it is in frame); no
  /// ball when empty or when RenderOptions::wind_marker is off.
  RenderResult render(const Camera& camera,
                      const std::optional<std::array<double, 3>>& wind_from = std::nullopt,
                      const RenderOutputs& outputs = {});

  const RenderOptions& options() const;
  /// Changes mode, steps, shading switches and size without a new context (the model stays).
  void setOptions(const RenderOptions& options);
  DisplacementStats displacementStats() const;
  /// GL renderer and version string of the context.
  std::string glDescription() const;
  /// Bounding box of the model (from the manifest, else from the base positions).
  std::array<double, 3> bboxMin() const;
  std::array<double, 3> bboxMax() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Image metrics used by tests and the benchmark (RGBA8 images of equal size).
/// PSNR over RGB in dB (inf when identical).
double psnrRgb(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);
/// Intersection over union of two coverage masks (value > 127 = inside); 1 when both empty.
double maskIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

}  // namespace windworn
