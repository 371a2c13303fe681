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
// holes: the faces over those texels are dropped, with the vertices only they used (the others
// keep their order), so a state without such texels exports exactly as a model does.
//
// Where the displaced surface folds through itself (the base's rays cross under a crease or a
// thin rim), the export untangles it: the vertices of crossing faces are relaxed towards their
// neighbours until no face pair crosses (untangleFolds, docs/simulation.md "Known limits").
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
  bool untangle = true;  // relax the surface's folds until no two faces cross (untangleFolds);
                         //   false: the displaced surface as it is, folds included
};

/// What untangleFolds did to a surface.
struct FoldRepair {
  size_t pairs_found = 0;     // face pairs crossing before (selfIntersections)
  size_t pairs_left = 0;      // after; 0 unless the rounds ran out (and nothing was cut)
  size_t faces_cut = 0;       // with holes: faces of the pairs left, cut out as eroded through
  size_t vertices_moved = 0;  // vertices relaxed
  double max_move = 0;        // the longest move, model units
  int rounds = 0;             // relaxation rounds run
};

/// A triangle mesh with per-vertex normals and per-face material ids.
struct SurfaceMesh {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<float, 3>> normals;   // unit, area-weighted over the incident faces
  std::vector<std::array<uint32_t, 3>> faces;  // counter-clockwise seen from outside
  std::vector<uint8_t> face_material;          // one per face
  size_t unsampled_vertices = 0;  // vertices over base triangles without texel data (a chart
                                  //   the atlas gave no texels): filled from their neighbours
  FoldRepair folds;               // with ExportOptions::untangle
};

/// The displaced surface of `model` with displacement `displacement` (1 channel, atlas size;
/// nullptr = the model's own d0, the un-eroded surface). With `eroded_through` (1 channel, atlas
/// size), every face whose uv centroid's nearest valid texel of its chart is above 0.5 there is
/// left out, with what holes cut off from the rest (dropCutOff) and the vertices no kept face uses;
/// the others keep their order. With options.untangle, its folds are untangled (untangleFolds)
/// before the normals are taken.
SurfaceMesh displacedSurface(const ModelBundle& model, const PlanarImage* displacement = nullptr,
                             const ExportOptions& options = {},
                             const PlanarImage* eroded_through = nullptr);

/// The number of pairs of faces of `mesh` that intersect other than along a shared edge or vertex
/// (positions rounded to float, as written), by CGAL's Polygon_mesh_processing::self_intersections.
/// Error when `mesh` is not a manifold triangle mesh (an export always is).
size_t selfIntersections(const SurfaceMesh& mesh);

/// Untangles the folds of `positions`/`faces` (a manifold triangle mesh, possibly with
/// boundaries): while faces cross (selfIntersections), the vertices of the crossing faces and
/// rings around them (one ring more every other round, at most ten) are relaxed towards their
/// one-ring mean (four Jacobi sweeps of half the umbrella step per round), rechecking the faces
/// around the moved region after each round and the whole surface when those are clean.
/// Topology and the other vertices stay as they are. Stops after `max_rounds` with the pairs
/// left in FoldRepair::pairs_left and their faces (indices into `faces`, sorted, each once) in
/// `crossing_left` when given: where two sheets of the surface pass through each other, which
/// relaxing each sheet cannot undo.
FoldRepair untangleFolds(std::vector<std::array<double, 3>>& positions,
                         const std::vector<std::array<uint32_t, 3>>& faces,
                         std::vector<uint32_t>* crossing_left = nullptr, int max_rounds = 48);

/// Writes `mesh` as binary little-endian PLY (x y z nx ny nz floats, faces with a uchar
/// `material` property) or OBJ (v, vn, f v//vn, `usemtl material_K` groups), chosen by the
/// extension (.ply, .obj). Atomic (temporary sibling, then rename). InputError on an unknown
/// extension or an unwritable directory.
void writeSurface(const SurfaceMesh& mesh, const std::filesystem::path& file);

/// displacedSurface + writeSurface; returns what untangleFolds did.
FoldRepair exportSurface(const ModelBundle& model, const PlanarImage* displacement,
                         const std::filesystem::path& file, const ExportOptions& options = {},
                         const PlanarImage* eroded_through = nullptr);

/// Reads a model or state bundle directory and exports its surface (a state's current
/// displacement with holes where it is eroded through, a model's d0). InputError for unreadable
/// bundles or bad output names. Returns what untangleFolds did.
FoldRepair exportSurface(const std::filesystem::path& bundle, const std::filesystem::path& file,
                         const ExportOptions& options = {});

}  // namespace windworn
