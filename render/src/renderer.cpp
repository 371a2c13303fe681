// The renderer (see renderer.h for the method): the model analysis on the CPU (atlas_maps,
// relief_mesh, height_field, entry_grid), the per-displacement maps (height_field,
// atlas_shading) and their upload (gpu_model), and the frame: view (frame_view), targets
// (frame_targets), passes (passes.h, one file each), read-back and resolve (frame_resolve).
// See shaders/relief_common.glsl for the march.
//
// Performance notes (llvmpipe, the target): a fragment shader runs as SIMD lanes under masks, so
// both sides of every branch execute and only loops are skipped; a march iteration costs several
// texture fetches, and storage buffers are loaded lane by lane. Hence compile-time feature
// switches, compact 64-byte triangle records in texel buffers, a per-triangle depth interval that
// skips the empty part of the shell layer and a slope bound for safe steps, faces extrapolated
// across edges inside a chart, per-texel albedo and normal textures computed once per
// displacement, and the march run per pixel in a screen pass over the tiles the shell covers
// (base triangles cover ~10 pixels, so a per-triangle fragment pass runs half-empty lanes).
#include "windworn/renderer.h"

#include <chrono>
#include <exception>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "atlas_maps.h"
#include "atlas_shading.h"
#include "entry_grid.h"
#include "frame_resolve.h"
#include "frame_targets.h"
#include "frame_view.h"
#include "gpu_model.h"
#include "height_field.h"
#include "march_tiles.h"
#include "passes.h"
#include "phase_timer.h"
#include "programs.h"
#include "relief_mesh.h"
#include "shaders/bindings.h"
#include "windworn/error.h"

namespace windworn {

using namespace render_detail;

struct Renderer::Impl {
  RenderOptions options;
  std::unique_ptr<GlContext> context;  // first: destroyed after every GL object
  gl::Api gl;
  std::unique_ptr<Programs> programs;
  std::optional<MeshPass> mesh_pass;
  std::optional<MarkerPass> marker_pass;
  MarchPass march_pass;

  // The model, analysed on the CPU.
  bool has_model = false;
  ModelBox bounds;
  AtlasMaps atlas;
  ReliefMesh relief;
  HeightField field;
  bool relief_ok = true;  // false: too many base triangles for the 20-bit records

  // The current displacement and the maps derived from it (kept to avoid reallocation).
  DisplacementMaps maps;
  Heights heights;
  std::vector<glm::vec3> surface;
  std::vector<glm::vec4> normals;
  std::vector<uint8_t> albedo;
  bool surface_dirty = true;  // GpuModel::surface (mesh mode) lags the displacement
  bool albedo_dirty = true;   // the albedo depends on options (tint, heat map)

  std::optional<GpuModel> gpu;
  FrameTargets targets;

  void setModel(const ModelBundle& m);
  void setDisplacement(const PlanarImage& d, const PlanarImage* eroded,
                       const PlanarImage* deposited, const PlanarImage* holes);
  void updateAlbedo();
  RenderResult render(const Camera& camera, const std::optional<std::array<double, 3>>& wind,
                      const RenderOutputs& outputs);
};

void Renderer::Impl::setModel(const ModelBundle& m) {
  context->makeCurrent();
  validateModel(m);
  has_model = false;
  atlas = analyseAtlas(m);
  bounds = modelBounds(m);
  relief = analyseBaseMesh(m.base_mesh, atlas, m.gutter, bounds.diagonal);
  relief_ok = relief.records.size() < kMaxReliefTriangles;
  field = buildHeightField(m.base_mesh, atlas, relief);
  gpu = uploadModel(gl, atlas, relief, buildEntryGrid(m.base_mesh, bounds.diagonal));
  has_model = true;
  setDisplacement(m.displacement, nullptr, nullptr, nullptr);
}

void Renderer::Impl::setDisplacement(const PlanarImage& d, const PlanarImage* eroded,
                                     const PlanarImage* deposited, const PlanarImage* holes) {
  if (!has_model) throw Error("Renderer::setDisplacement before setModel");
  context->makeCurrent();
  PhaseTimer phase("  setDisplacement ");
  prepareDisplacement(atlas, d, eroded, deposited, holes, bounds.diagonal, maps);
  phase(gl, "maps, percentiles");
  updateHeights(field, atlas, maps.d, bounds.diagonal, heights,
                maps.hole.empty() ? nullptr : &maps.hole);
  uploadHeights(gl, *gpu, heights);
  phase(gl, "heights");
  computeSurface(atlas, maps.d, surface);
  phase(gl, "P");
  computeNormals(atlas, surface, normals);
  resampleAtSource(atlas, heights, normals);  // the normal of the point each texel shows
  phase(gl, "N");
  uploadNormals(gl, *gpu, normals);
  phase(gl, "N upload");
  surface_dirty = true;
  albedo_dirty = true;
  updateAlbedo();
}

void Renderer::Impl::updateAlbedo() {
  if (!albedo_dirty) return;
  PhaseTimer phase("    albedo ");
  computeAlbedo(atlas, maps, options.exposure_tint, options.heatmap, albedo);
  phase(gl, "compute");
  uploadAlbedo(gl, *gpu, albedo);
  phase(gl, "upload");
  gl.check("atlas maps");
  albedo_dirty = false;
}

RenderResult Renderer::Impl::render(const Camera& camera,
                                    const std::optional<std::array<double, 3>>& wind,
                                    const RenderOutputs& outputs) {
  if (!has_model) throw Error("Renderer::render before setModel");
  if (options.mode == RenderMode::kRelief && !relief_ok)
    throw InputError("--mode", fmt::format("relief mode handles at most {} base triangles; use "
                                           "--mode mesh",
                                           kMaxReliefTriangles - 1));
  const auto start = std::chrono::steady_clock::now();
  context->makeCurrent();
  // Across frames: "start" is the time since the previous frame's last phase.
  static PhaseTimer phase("  ");
  phase(gl, "start");
  updateAlbedo();
  const int ss = options.supersample;
  const int W = options.width * ss, H = options.height * ss;
  targets.ensure(gl, W, H, outputs.linear);
  const FrameView view = frameView(camera, bounds, wind, options.wind_marker, W, H);

  targets.begin(gl, outputs);
  gl.Viewport(0, 0, W, H);
  gl.FrontFace(GL_CCW);
  gl.DepthMask(GL_TRUE);
  gl.StencilMask(0xff);
  gl.Disable(GL_STENCIL_TEST);
  if (outputs.linear)
    gl.Disable(GL_FRAMEBUFFER_SRGB);
  else
    gl.Enable(GL_FRAMEBUFFER_SRGB);
  gl.BindTextureUnit(WINDWORN_UNIT_NORMAL, gpu->normal.id());
  gl.BindTextureUnit(WINDWORN_UNIT_ALBEDO, gpu->albedo.id());

  if (options.mode == RenderMode::kMesh) {
    ensureTexelMesh(gl, *gpu, atlas);
    if (surface_dirty)
      uploadSurface(gl, *gpu, atlas, surface, maps.hole.empty() ? nullptr : &maps.hole);
    surface_dirty = false;
  }
  const FrameContext frame{gl, *programs, options, view, *gpu, targets, bounds};
  if (options.mode == RenderMode::kRelief) {
    // The march's screen tiles, on a helper thread while this one bins the entry faces (the
    // rasterizer threads wait for that scene meanwhile).
    std::vector<float> tile_quads;
    std::exception_ptr tiles_error;
    std::thread tiles_thread([&, view_proj = view.proj * view.view] {
      try {
        tile_quads = marchTiles(relief.positions, relief.indices, view_proj, W, H, bounds.diagonal);
      } catch (...) {
        tiles_error = std::current_exception();
      }
    });
    struct Joiner {
      std::thread& t;
      ~Joiner() {
        if (t.joinable()) t.join();
      }
    } tiles_joiner{tiles_thread};
    bindReliefTextures(frame);
    drawEntryFaces(frame);
    phase(gl, "id pass");
    tiles_thread.join();
    if (tiles_error) std::rethrow_exception(tiles_error);
    march_pass.draw(frame, heights.march_depth, tile_quads, phase);
    if (backFacesNeeded(options, view.eye, bounds, heights.max_face_depth))
      drawBackFaces(frame, heights.march_depth);
    gl.Disable(GL_DEPTH_TEST);
  } else {
    mesh_pass->draw(frame);
  }
  if (view.ball) marker_pass->draw(frame);
  gl.Disable(GL_FRAMEBUFFER_SRGB);
  gl.check("drawing the frame");
  phase(gl, "marker");

  const FramePixels pixels = targets.read(gl, outputs);
  phase(gl, "readback");
  RenderResult r = resolveFrame(pixels, ss, options.background, outputs, view.proj);
  phase(gl, "cpu");
  r.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// ---------------------------------------------------------------------------------------------
// Public surface.

Renderer::Renderer(const RenderOptions& options) : impl_(std::make_unique<Impl>()) {
  validateRenderOptions(options, "render options");
  Impl& m = *impl_;
  m.options = options;
  m.context = GlContext::create(options.width, options.height, options.backend);
  m.gl.load(*m.context);
  m.programs = std::make_unique<Programs>(m.gl);
  m.mesh_pass.emplace(m.gl);
  m.marker_pass.emplace(m.gl);
  // Compile the default programs now, so that a shader problem shows at construction.
  for (const ProgramKind kind :
       {ProgramKind::kEntryFaces, ProgramKind::kMarch, ProgramKind::kMarch3, ProgramKind::kLayers,
        ProgramKind::kMesh, ProgramKind::kMarker})
    m.programs->get(kind, options.self_shadows);
}

Renderer::~Renderer() {
  if (impl_ && impl_->context) {
    try {
      impl_->context->makeCurrent();  // GL objects are deleted in this context
    } catch (...) {
    }
  }
}

void Renderer::setModel(const ModelBundle& model) {
  impl_->setModel(model);
}

void Renderer::setDisplacement(const PlanarImage& d, const PlanarImage* eroded_total,
                               const PlanarImage* deposited_total, const PlanarImage* holes) {
  impl_->setDisplacement(d, eroded_total, deposited_total, holes);
}

RenderResult Renderer::render(const Camera& camera,
                              const std::optional<std::array<double, 3>>& wind_from,
                              const RenderOutputs& outputs) {
  return impl_->render(camera, wind_from, outputs);
}

const RenderOptions& Renderer::options() const {
  return impl_->options;
}

void Renderer::setOptions(const RenderOptions& options) {
  validateRenderOptions(options, "render options");
  const std::optional<GlBackend> backend = impl_->options.backend;
  if (options.heatmap != impl_->options.heatmap ||
      options.exposure_tint != impl_->options.exposure_tint)
    impl_->albedo_dirty = true;
  impl_->options = options;
  impl_->options.backend = backend;
}

DisplacementStats Renderer::displacementStats() const {
  return impl_->maps.stats;
}
std::string Renderer::glDescription() const {
  return impl_->context->description();
}
std::array<double, 3> Renderer::bboxMin() const {
  const glm::dvec3& b = impl_->bounds.min;
  return {b.x, b.y, b.z};
}
std::array<double, 3> Renderer::bboxMax() const {
  const glm::dvec3& b = impl_->bounds.max;
  return {b.x, b.y, b.z};
}

}  // namespace windworn
