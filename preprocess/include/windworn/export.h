// `windworn export STATE|MODEL -o FILE.ply|.obj`: the (eroded) displaced surface as a triangle
// mesh at texel density, for any bundle (mesh pipeline or built-in shapes).
//
// The surface is the bundle's own reconstruction, P = B - d * N_B per texel, interpolated
// bilinearly between texel centres (gutter texels take their value from the seam table, so
// samples next to a chart border see the surface across the seam). Each base triangle is
// tessellated on a barycentric grid whose edge points are snapped to a per-edge subdivision
// shared by both triangles of the edge, so the output is welded across every seam (one vertex
// per surface point, watertight when the base is) and needs no vertex merging afterwards.
//
// A state's parts that are eroded through (StateData::eroded_through, docs/bundles.md) show as
// holes: the faces over those texels are dropped and nothing else changes (same vertices in the
// same order, unreferenced ones included), so a state without such texels exports exactly as
// before.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "windworn/bundle.h"

namespace windworn {

struct ExportOptions {
  double density = 1.0;  // output vertices per texel along base edges; (0, 4]
  bool holes = true;     // a state's eroded-through texels left out (false: the whole surface,
                         //   same faces as the model's export, e.g. to compare runs vertex by
                         //   vertex)
};

/// A triangle mesh with per-vertex normals and per-face material ids.
struct SurfaceMesh {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<float, 3>> normals;   // unit, area-weighted over the incident faces
  std::vector<std::array<uint32_t, 3>> faces;  // counter-clockwise seen from outside
  std::vector<uint8_t> face_material;          // one per face
  size_t unsampled_vertices = 0;  // vertices over base triangles without texel data (a chart
                                  //   the atlas gave no texels): filled from their neighbours
};

/// The displaced surface of `model` with displacement `displacement` (1 channel, atlas size;
/// nullptr = the model's own d0, the un-eroded surface). With `eroded_through` (1 channel, atlas
/// size), every face whose uv centroid's nearest valid texel of its chart is above 0.5 there is
/// left out; the vertices are those of the surface without the mask, in the same order, and the
/// normals of vertices no kept face uses stay those of the whole surface.
SurfaceMesh displacedSurface(const ModelBundle& model, const PlanarImage* displacement = nullptr,
                             const ExportOptions& options = {},
                             const PlanarImage* eroded_through = nullptr);

/// The number of pairs of faces of `mesh` that intersect other than along a shared edge or vertex
/// (positions rounded to float, as written), by CGAL's Polygon_mesh_processing::self_intersections.
/// Error when `mesh` is not a manifold triangle mesh (an export always is).
size_t selfIntersections(const SurfaceMesh& mesh);

/// Writes `mesh` as binary little-endian PLY (x y z nx ny nz floats, faces with a uchar
/// `material` property) or OBJ (v, vn, f v//vn, `usemtl material_K` groups), chosen by the
/// extension (.ply, .obj). Atomic (temporary sibling, then rename). InputError on an unknown
/// extension or an unwritable directory.
void writeSurface(const SurfaceMesh& mesh, const std::filesystem::path& file);

/// displacedSurface + writeSurface.
void exportSurface(const ModelBundle& model, const PlanarImage* displacement,
                   const std::filesystem::path& file, const ExportOptions& options = {},
                   const PlanarImage* eroded_through = nullptr);

/// Reads a model or state bundle directory and exports its surface (a state's current
/// displacement with holes where it is eroded through, a model's d0). InputError for unreadable
/// bundles or bad output names.
void exportSurface(const std::filesystem::path& bundle, const std::filesystem::path& file,
                   const ExportOptions& options = {});

}  // namespace windworn
