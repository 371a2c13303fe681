// A model on the GPU: the atlas textures (P for mesh mode, normals, albedo, relief height
// field), the base mesh, relief mode's texel buffers (triangle records, edge bends, per-triangle
// ranges, the entry grid) and mesh mode's texel triangles; uploads from the CPU analysis
// (atlas_maps.h, relief_mesh.h, height_field.h, entry_grid.h, atlas_shading.h).
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "atlas_maps.h"
#include "entry_grid.h"
#include "gl_resources.h"
#include "height_field.h"
#include "relief_mesh.h"

namespace windworn::render_detail {

struct GpuModel {
  int width = 0, height = 0;              // atlas size
  gl::Object surface;                     // RGBA32F: P and the has-data flag (mesh mode), nearest
  gl::Object normal;                      // RGBA32F: unit normal of P, linear
  gl::Object albedo;                      // SRGB8_ALPHA8, linear
  gl::Object height_field;                // R32F: H (relief mode), linear
  gl::IndexedMesh base;                   // the base mesh (entry-face and back-face passes)
  gl::TexelBuffer triangles;              // RGBA32UI, 4 texels per TriangleRecord
  gl::TexelBuffer bends;                  // RGBA32F per triangle
  gl::TexelBuffer ranges;                 // RGBA32F per triangle, updated per displacement
  gl::TexelBuffer grid_cells, grid_tris;  // R32UI: EntryGrid
  glm::vec3 grid_origin{0.0f}, grid_dims{1.0f};
  float grid_cell = 1.0f;
  gl::Object texel_ibo;            // mesh mode's triangles, built on first use
  GLsizei texel_index_count = -1;  // -1: not built yet
};

GpuModel uploadModel(const gl::Api& gl, const AtlasMaps& atlas, const ReliefMesh& relief,
                     const EntryGrid& grid);
/// The height field and per-triangle ranges of a displacement.
void uploadHeights(const gl::Api& gl, const GpuModel& model, const Heights& heights);
void uploadNormals(const gl::Api& gl, const GpuModel& model, const std::vector<glm::vec4>& normals);
void uploadAlbedo(const gl::Api& gl, const GpuModel& model, const std::vector<uint8_t>& albedo);
/// Mesh mode's vertex positions: P, and 1 where the texel has surface (data, and not eroded
/// through: `hole`, optional, per texel), else 0. The fragments where it interpolates below 0.5
/// are discarded, so holes open along that contour.
void uploadSurface(const gl::Api& gl, const GpuModel& model, const AtlasMaps& atlas,
                   const std::vector<glm::vec3>& surface, const std::vector<uint8_t>* hole);
/// Mesh mode's texel triangles, when not built yet.
void ensureTexelMesh(const gl::Api& gl, GpuModel& model, const AtlasMaps& atlas);

}  // namespace windworn::render_detail
