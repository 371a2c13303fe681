// The general mesh pipeline (docs/design.md §2, seed §3.2): load and clean a mesh file, wrap it in
// an outer shell (CGAL alpha_wrap_3), simplify the shell to the base mesh under the seed's two
// constraints (QEM edge collapses with a veto filter), validate the base, then hand original and
// base to the atlas/bake stage (atlas.h) and fill the manifest.
//
// Every stage is a function of its own so tests (and tools) can run them one by one. Lengths in
// the options are relative to the bounding-box diagonal of the input, so defaults work at any
// scale; the stage functions take absolute lengths. CGAL and OpenMesh stay inside the .cpp files.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "windworn/bundle.h"
#include "windworn/mesh_types.h"

namespace windworn {

/// Options of `windworn preprocess MESH` (one field per CLI flag, see the comments; lengths
/// relative to the bbox diagonal of the input).
struct MeshPreprocessOptions {
  int resolution = 1024;      // --resolution: atlas width = height, texels; [64, 8192]
  int base_faces = 6000;      // --base-faces: target face count of the base; [200, 500000]
                              //   (the constraints may stop the simplification above it)
  double alpha_rel = 0.01;    // --alpha: alpha_wrap_3 ball radius / diagonal; [0.002, 0.2]
                              //   (smaller follows narrower concavities, slower: ~1/alpha^2)
  double offset_rel = 0.002;  // --offset: shell distance from the input / diagonal;
                              //   [0.0002, 0.05] (room for deposition, d0 >= offset)
  double outer_rel = 0.01;    // --outer-bound: the base stays within this distance of the
                              //   input, measured under it / diagonal; [offset, 0.2]
  double direction_smoothing_rel = 0;  // --direction-smoothing: the bake direction field
                                       //   N_B is diffused over the base for a kernel of this
                                       //   standard deviation x 2 / diagonal (vertexNormals);
                                       //   [0, 0.5], 0 = the angle-weighted normals
  double heightfield_angle = 75.0;     // --heightfield-angle: max angle between an input normal
                                       //   and the base normal above it while simplifying, degrees;
                                       //   [30, 88] (Collins & Hilton: 90 is the overlap limit)
  int retries = 2;                     // --retries: stricter re-simplifications when the base fails
                                       //   validation; [0, 5]
  int shell_retries = 1;            // --shell-retries: re-wraps at half alpha and offset when more
                                    //   than 0.1% of the shell's bake rays cross a gap the wrap
                                    //   bridged (miss, back face, deeper than the outer bound);
                                    //   [0, 3] (each costs ~4x the previous wrap)
  double fill_holes_rel = 0.25;     // --fill-holes: boundary loops spanning at most this much
                                    //   of the diagonal are filled (fillHoles); 0 = none; [0, 2]
  int gutter = 4;                   // --gutter: gutter width, texels; [2, 64]
  int threads = 0;                  // --threads: worker threads, 0 = all cores; [0, 256]
  std::string simplifier = "cgal";  // --simplifier: the base's edge collapses, "cgal" (CGAL's
                                    //   Garland–Heckbert collapse) or "decimater" (OpenMesh's
                                    //   multiple-choice Decimater); docs/preprocess.md
  bool progress = true;             // --quiet clears it: one line per stage on stderr

  // The quality bars the bundle is checked against after the bake (docs/design.md §2), and the
  // retries when one is missed (preprocessMesh).
  double max_hausdorff = 0.005;     // --max-hausdorff: hausdorff_rel at most; (0, 1]
  double min_hit_fraction = 0.995;  // --min-hit-fraction: ray_hit_fraction at least; [0, 1]
  int max_violations = 0;           // --max-violations: heightfield_violations at most; >= 0
  double quality_budget = 0;        // --quality-budget: seconds for the whole run, retries
                                    //   included; a retry starts only while the seconds so far
                                    //   plus the last attempt's fit in it; 0 = three times the
                                    //   first attempt (at least 20 s); [0, 86400]
  int quality_retries = 4;          // --quality-retries: at most this many retries; [0, 8]
  bool accept_quality = false;      // --accept-quality: write the best attempt even when it
                                    //   misses a bar (manifest quality_targets_met: false)
};

/// Loads OBJ, PLY (ascii/binary), OFF or STL (by extension, case-insensitive) and cleans it:
/// polygons triangulated, exactly coincident vertices merged, degenerate (zero-area or repeated
/// vertex) and duplicate faces dropped, unreferenced vertices removed, orientation made
/// consistent across manifold edges. OBJ `usemtl` groups and a PLY face property (material,
/// material_index, material_id, mat, label) become TriMesh::face_material. Fills the input part
/// of `report`. Throws InputError("FILE: problem") for unreadable, empty, truncated or garbage
/// files, unknown extensions, NaN/Inf coordinates, out-of-range indices, and inputs that cannot
/// enclose a volume (no faces, fewer than 4 faces, all vertices coplanar).
TriMesh loadMesh(const std::filesystem::path& file, PreprocessReport* report = nullptr);

/// Cleans an in-memory triangle/polygon soup the way loadMesh does (`source` names it in
/// errors). Polygons are given as index lists; `polygon_material` is empty or one id per polygon.
TriMesh cleanMesh(const std::vector<std::array<double, 3>>& points,
                  const std::vector<std::vector<uint32_t>>& polygons,
                  const std::vector<uint8_t>& polygon_material, const std::string& source,
                  PreprocessReport* report = nullptr);

/// Fills every boundary loop of `mesh` whose extent (largest distance between two of its
/// vertices, absolute) is at most `max_extent` with CGAL's triangulate_refine_and_fair_hole.
/// Fill faces are appended after the input's faces and flagged in `face_fill`; they take the
/// majority material of the faces around their loop. Non-manifold meshes are left unchanged.
HoleFillStats fillHoles(TriMesh& mesh, double max_extent);

/// Axis-aligned bounding box and its diagonal length.
struct Bbox {
  std::array<double, 3> min{0, 0, 0}, max{0, 0, 0};
  double diagonal() const;
};
Bbox boundingBox(const TriMesh& mesh);

/// The outer shell: CGAL::alpha_wrap_3 of the mesh (as a triangle soup, so holes and defects are
/// fine) with absolute `alpha` and `offset`. Watertight, 2-manifold, self-intersection free,
/// oriented outward, strictly enclosing the input (alpha_wrap_3's guarantees).
TriMesh outerShell(const TriMesh& mesh, double alpha, double offset);

/// Flips the faces of each connected component of `mesh` (connected through manifold edges)
/// whose area-weighted majority faces away from `shell` (the enclosing shell), so that normals
/// point outward. Returns the number of faces flipped.
size_t orientTowardShell(TriMesh& mesh, const TriMesh& shell);

/// Checks on a closed mesh.
struct ClosedMeshCheck {
  bool watertight = false;           // closed, 2-manifold, every edge shared by exactly 2 faces
  bool self_intersects = true;       // CGAL::Polygon_mesh_processing::does_self_intersect
  bool outward = false;              // positive enclosed volume
  size_t degenerate_faces = 0;       // zero-area triangles
  size_t points_outside = 0;         // of `inside` points, how many are not strictly inside
  size_t surface_intersections = 0;  // faces of `inside` the mesh intersects (or touches)
  bool ok() const {
    return watertight && !self_intersects && outward && degenerate_faces == 0 &&
           points_outside == 0 && surface_intersections == 0;
  }
  std::string problem() const;  // empty when ok(), else a short description
};

/// Validates `mesh` as a closed outer shell of `inside`: watertight, not self-intersecting,
/// outward, every vertex of `inside` strictly inside, and no face of `inside` touching it.
/// `inside` may be empty (then only the first checks run).
ClosedMeshCheck checkClosedMesh(const TriMesh& mesh, const TriMesh& inside);

/// The edge-collapse engine of the base simplification (the same veto under both).
enum class Simplifier {
  Cgal,  // CGAL Surface_mesh_simplification, Garland–Heckbert plane quadrics, optimal placement
  Decimater,  // OpenMesh's multiple-choice Decimater, quadrics, halfedge collapses
};

/// Options of the constrained simplification (absolute lengths).
struct SimplifyOptions {
  Simplifier method = Simplifier::Cgal;
  size_t target_faces = 6000;      // stop when the base has at most this many faces
  double outer_bound = 0;          // max height of the base above the input (0 = unbounded)
  double max_normal_angle = 75.0;  // height-field constraint, degrees (see MeshPreprocessOptions)
  double min_triangle_quality = 0.05;  // new triangles: 4 sqrt(3) area / sum of squared edges
  int threads = 0;
  // Shell edges with an end within protect_radius of a protect point are not collapsed (where
  // an earlier attempt's bake rays went bad).
  std::vector<std::array<double, 3>> protect;
  double protect_radius = 0;
};

/// What the simplification did.
struct SimplifyStats {
  size_t collapses = 0;
  size_t vetoed_intersection = 0;  // collapses refused: a new face would cut the input
  size_t vetoed_heightfield = 0;   // ... an input sample would see its base face edge-on or be
                                   //   left above the base
  size_t vetoed_outer = 0;         // ... an input sample would get too deep under the base
  size_t vetoed_shape = 0;         // ... a face would flip or become a sliver
  size_t vetoed_rays = 0;          // ... a bake ray from the new star would graze an input face
                                   //   (or, on closed inputs, miss or hit a back face)
};

/// QEM (Garland–Heckbert) edge collapses of `shell` toward `target_faces` under the veto
/// filter: (1) no new face intersects `original`, and every input sample stays under the base
/// within `outer_bound` (the outer bound); (2) every input sample's normal stays within
/// `max_normal_angle` of the base face above it (the original stays a height field over the
/// base, Collins & Hilton). Constraints already broken by the shell are not made worse.
TriMesh simplifyShell(const TriMesh& original, const TriMesh& shell, const SimplifyOptions& options,
                      SimplifyStats* stats = nullptr);

/// The height-field check of a base over the original: input samples (face centroids with the
/// crease-aware interpolated normal, vertices with their smooth normal) whose normal makes an
/// angle >= `max_angle` degrees with the interpolated base normal at their closest base point,
/// or that lie outside the base. Returns the number of violating samples. `direction_length`:
/// the smoothing length of the bake direction field (vertexNormals).
size_t countHeightfieldViolations(const TriMesh& original, const TriMesh& base,
                                  double max_angle = 88.0, double direction_length = 0);

/// The bake direction field N_B at the vertices of `base`: angle-weighted unit vertex normals,
/// diffused over the base for a kernel of standard deviation `direction_length` / 2 (model
/// units; 0 = none), narrowed to half the thickness of `original` under each vertex where that
/// is smaller, and renormalized (common/bake_directions.h). The atlas stage interpolates this
/// field (AtlasOptions::base_directions); the validation casts along it.
std::vector<std::array<double, 3>> vertexNormals(const TriMesh& original, const TriMesh& base,
                                                 double direction_length);

/// Largest distance from `points` to the surface of `mesh` (CGAL AABB tree, parallel): one side
/// of a Hausdorff distance.
double maxDistanceToMesh(const std::vector<std::array<double, 3>>& points, const TriMesh& mesh);

/// Rays from a base like the bake casts them (B - t N_B, N_B the interpolated vertex normal),
/// from the barycentric grid with `steps` segments per edge of every base face (corners and
/// edges included), against the original.
struct RayCheck {
  size_t rays = 0;
  size_t misses = 0;      // no hit at all
  size_t back_faces = 0;  // first hit on a face turned away from the ray's origin
  size_t grazing = 0;     // within `grazing_angle` of the hit face's plane
  size_t deep = 0;        // hit farther than `max_depth`
  size_t bad() const { return misses + back_faces + grazing + deep; }
  // With collect: the origins of the rays the bake would count as height-field violations
  // (grazing; on closed inputs also misses and back faces).
  std::vector<std::array<double, 3>> violating_origins;
};
RayCheck castBaseRays(const TriMesh& original, const TriMesh& base, double max_depth,
                      double grazing_angle = 2.0, int steps = 4, bool collect = false,
                      double direction_length = 0);

/// The shell and base stages of preprocessMesh on a loaded mesh: the outer shell, the outward
/// orientation of `original` (modified), the constrained simplification with validation and
/// stricter retries. Throws InputError when no valid base can be built.
struct BaseResult {
  TriMesh shell, base;
  ClosedMeshCheck check;              // of the base against the original
  size_t heightfield_violations = 0;  // of the base (countHeightfieldViolations, 88 degrees)
  size_t shell_heightfield_violations = 0;
  RayCheck rays, shell_rays;     // bake rays of the base and of the shell (dense)
  size_t ray_violations = 0;     // base rays violating where the shell's do not
  SimplifyStats stats;           // of the accepted simplification
  int attempts = 0;              // simplifications run
  bool used_shell = false;       // no simplification validated: the shell is the base
  double alpha = 0, offset = 0;  // absolute, as used
  std::vector<std::pair<std::string, double>> seconds;  // "shell", "simplify", "validate"
};
BaseResult buildBase(TriMesh& original, const MeshPreprocessOptions& options,
                     const std::string& source, PreprocessReport* report = nullptr);

/// A missed quality bar: which, the value, the bar.
struct QualityMiss {
  std::string bar;  // "hausdorff_rel", "ray_hit_fraction", "heightfield_violations", "base"
  double value = 0, limit = 0;
  std::string describe() const;  // e.g. "hausdorff_rel 0.0093 > 0.005 (1.9x the bar)"
};

/// The bars of `options` against the metrics in `report`; empty when all are met.
std::vector<QualityMiss> qualityMisses(const PreprocessReport& report,
                                       const MeshPreprocessOptions& options);

/// Throws InputError naming `source` when float32 (the bundle's maps) cannot hold the shape:
/// coordinates beyond 1e18 (squared lengths overflow), an extent below 1e-18, or coordinates so
/// far from the origin relative to the extent that float32's spacing there exceeds 1e-4 of the
/// bbox diagonal.
void checkFloatRange(const Bbox& bbox, const std::string& source);

/// The whole pipeline: load and clean, shell, simplify, validate (retrying with stricter
/// settings; InputError when no valid base can be built), atlas and bake, manifest; then the
/// quality bars. A missed bar is retried with what it points at (a finer wrap, more base faces
/// and a tighter height-field angle, larger hole fills) within options.quality_budget; when the
/// best attempt still misses, InputError (one line: the file, the bar, by how much, what to try)
/// unless options.accept_quality. manifest "quality_targets_met" says which. Progress on stderr
/// when options.progress. `report` (optional) receives everything measured (of the attempt kept).
ModelBundle preprocessMesh(const std::filesystem::path& file, const MeshPreprocessOptions& options,
                           PreprocessReport* report = nullptr);

/// Throws InputError naming `source` when an option is out of range.
void validateOptions(const MeshPreprocessOptions& options, const std::string& source);

}  // namespace windworn
