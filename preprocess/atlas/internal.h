// Private vocabulary of the atlas stages (atlas.h): the base mesh's topology, charts and their
// parameterization, the packed atlas with its texel classification and seam walks, and the
// original mesh's ray/distance queries (the only CGAL part, bake.cpp). Stages:
//   charts.cpp        buildBaseTopology, segmentCharts, buildChartMesh
//   parameterize.cpp  parameterizeChart (mean-value on a circle + Yoshizawa reweighting)
//   pack.cpp          packAtlas (density search, skyline packing, texel classes, seams)
//   bake.cpp          OriginalMesh (CGAL AABB tree: rays with fallbacks, distances, exits)
//   model.cpp         buildDisplacedModel: the bake loop, thickness, derivatives, metrics,
//                     bundle
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "common/parallel_for.h"
#include "common/vec.h"

#include "windworn/atlas.h"
#include "windworn/bundle.h"
#include "windworn/mesh_types.h"

namespace windworn::atlas {

// ---------------------------------------------------------------------------------------------
// 2D helpers (uv and texel coordinates; glm::dvec2, glm::dvec3 and common/vec.h elsewhere).

/// Twice the signed area of (a, b, c): > 0 when counter-clockwise (x right, y up).
inline double orient(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  return cross2(b - a, c - a);
}

/// Barycentric coordinates of p in the 2D triangle (a, b, c); false when it is degenerate.
inline bool barycentric(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b, glm::dvec2 c, double out[3]) {
  const double area = orient(a, b, c);
  if (!(std::abs(area) > 0)) return false;
  out[1] = orient(a, p, c) / area;
  out[2] = orient(a, b, p) / area;
  out[0] = 1.0 - out[1] - out[2];
  return true;
}

// ---------------------------------------------------------------------------------------------
// The base mesh with its adjacency.

struct BaseTopology {
  std::vector<glm::dvec3> position;
  std::vector<std::array<uint32_t, 3>> face;
  // adjacent[f][k]: the face across edge k = (face[f][k], face[f][k+1 mod 3]), -1 on a
  // boundary; adjacent_edge[f][k]: that edge's index in the neighbour.
  std::vector<std::array<int32_t, 3>> adjacent;
  std::vector<std::array<int8_t, 3>> adjacent_edge;
  std::vector<glm::dvec3> face_normal;    // unit
  std::vector<double> face_area;          // model units^2
  std::vector<glm::dvec3> vertex_normal;  // N_B: the bake direction field (bake_directions.h)
  size_t boundary_edges = 0;
  double total_area = 0;
};

/// Builds the topology of `base`. Throws Error on non-manifold or inconsistently oriented
/// edges, out-of-range indices, non-finite positions and degenerate triangles.
/// `directions`: N_B per base vertex (unit), or empty for the angle-weighted vertex normals.
BaseTopology buildBaseTopology(const TriMesh& base,
                               const std::vector<std::array<double, 3>>& directions = {});

// ---------------------------------------------------------------------------------------------
// Charts.

struct Chart {
  std::vector<uint32_t> faces;                       // base faces
  std::vector<uint32_t> vertices;                    // base vertex of each local vertex
  std::vector<std::array<uint32_t, 3>> local_faces;  // local vertex indices, same order as faces
  std::vector<uint32_t> boundary;                    // local vertices of the boundary loop, CCW
  std::vector<glm::dvec2> uv;  // per local vertex; normalized: the uv area equals the 3D area
  double area = 0;             // 3D area
  // Parameterization quality (Sander et al. 2001 L2 stretch, normalized; 1 = isometric).
  double stretch_initial = 0;  // of the mean-value map
  double stretch = 0;          // after the reweighting
  double stretch_max = 0;      // largest per-triangle L2 stretch
  int iterations = 0;          // accepted reweighting iterations
  bool one_to_one = false;     // every uv triangle has positive area
};

/// Segments the base into charts by region growing (a few Lloyd rounds): each chart is a
/// topological disk, its faces' normals within `chart_max_normal_deviation` of its axis.
/// Returns the faces of each chart.
std::vector<std::vector<uint32_t>> segmentCharts(const BaseTopology& topo,
                                                 const AtlasOptions& options);

/// Fills the local mesh (vertices, local_faces, boundary) of a chart from its faces. Returns
/// false when the faces are not a topological disk.
bool buildChartMesh(const BaseTopology& topo, Chart& chart);

/// Flattens a disk chart: mean-value coordinates with the boundary on a circle (one-to-one),
/// then Yoshizawa-Belyaev-Seidel stretch reweighting, rejecting any iteration that folds.
/// Fills uv (normalized to the chart's 3D area) and the quality fields.
void parameterizeChart(const BaseTopology& topo, Chart& chart, const AtlasOptions& options);

// ---------------------------------------------------------------------------------------------
// The packed atlas.

/// Where a valid or gutter texel's base point lies.
struct BasePoint {
  int32_t face = -1;    // base face
  double bary[3] = {};  // barycentric coordinates in that face
};

struct GutterTexel {
  uint32_t texel = 0;          // linear texel index
  BasePoint point;             // the unfolded point on the neighbouring surface
  int32_t partner_chart = -1;  // chart that owns the point
  glm::dvec2 partner{};        // its atlas texel-index position (integer = texel centre)
  bool walked = true;          // false when the walk failed and the point was extrapolated
};

struct AtlasLayout {
  int width = 0, height = 0, gutter = 0;
  double density = 0;  // texels per model unit
  int margin = 0;      // footprint dilation the packing used (gutter, or gutter + 1)
  // Per chart, per local vertex: atlas texel-index coordinates (from the float uvs).
  std::vector<std::vector<glm::dvec2>> texel_uv;
  std::vector<std::array<float, 2>> uvs;  // base-mesh uvs, all charts concatenated
  std::vector<uint32_t> uv_offset;        // first uv of each chart in `uvs`
  std::vector<int32_t> chart_of;          // per texel: chart (valid or gutter), -1
  std::vector<uint8_t> valid;             // per texel
  std::vector<BasePoint> valid_point;     // per texel (face -1 unless valid)
  std::vector<GutterTexel> gutters;       // in texel order
  std::vector<SeamEntry> seams;           // one per gutter texel, same order
  size_t failed_walks = 0;
  size_t clamped_seams = 0;  // partner chart without a valid texel near: own nearest texel
};

/// Scales every chart to one texel density (the largest that packs), packs them with gutters
/// into the W x H atlas, classifies texels, unfolds every gutter texel across the seam and
/// builds the seam table. Throws Error when the charts do not fit.
AtlasLayout packAtlas(const BaseTopology& topo, const std::vector<Chart>& charts,
                      const AtlasOptions& options, const std::vector<int32_t>& face_chart,
                      int workers);

// ---------------------------------------------------------------------------------------------
// The original mesh's queries (CGAL AABB tree; bake.cpp).

class OriginalMesh {
 public:
  /// `two_sided` (empty, or one flag per face): faces on open components, whose back is as
  /// much surface as their front (the shell wraps both sides of an open sheet). `turned_over`
  /// (empty, or one flag per face): faces folded back over their surroundings
  /// (detail::turnedOverFaces), whose back, seen first, is the surface there.
  explicit OriginalMesh(const TriMesh& mesh, std::vector<uint8_t> two_sided = {},
                        std::vector<uint8_t> turned_over = {});
  ~OriginalMesh();
  OriginalMesh(const OriginalMesh&) = delete;
  OriginalMesh& operator=(const OriginalMesh&) = delete;

  enum class Kind : uint8_t { kHit, kOutward, kClosest };
  struct Query {
    Kind kind = Kind::kClosest;
    bool back_face = false;  // the inward ray's first hit was the back of a one-sided face
    bool flipped = false;    // a hit on the back of a two-sided face (its normal faces away)
    double t = 0;            // displacement along -dir (>= 0)
    uint32_t face = 0;       // original face of `point`
    glm::dvec3 point{};      // the surface point found
  };
  /// The ray origin - t * dir (t >= 0, dir unit) against the mesh: the first front-facing hit
  /// (or any hit on a two-sided face, within 8x the distance to the mesh, or on a turned-over
  /// face);
  /// otherwise (no hit, or a back-face hit) an outward hit within `outward_limit` (t = 0), else
  /// the point of the inward ray closest to the mesh (t >= 0; `point` = the closest mesh point).
  Query castInward(glm::dvec3 origin, glm::dvec3 dir, double outward_limit) const;
  /// castInward's last resort alone: the point of the inward ray closest to the mesh.
  Query closestOnRay(glm::dvec3 origin, glm::dvec3 dir) const;
  /// Distance from p to the mesh, and the closest point.
  double distance(glm::dvec3 p, glm::dvec3* closest = nullptr) const;

  /// Where the ray start + t * dir (dir unit) leaves the solid the mesh bounds: the thickness
  /// under a texel (docs/bundles.md, thickness.exr). Crossings with t <= `epsilon` are ignored,
  /// so the ray never meets the surface at `start` again; the first one beyond is an exit when
  /// its face's outward normal points along dir.
  enum class Crossing : uint8_t { kExit, kEntry, kEscape };
  struct Thickness {
    Crossing crossing = Crossing::kEscape;
    double t = 0;  // kExit: distance from `start` to the exit (> epsilon)
  };
  /// kEntry: the first crossing enters the solid (the ray started outside it: `start` off the
  /// surface, the back of an open sheet); kEscape: no crossing at all.
  Thickness exitAlong(glm::dvec3 start, glm::dvec3 dir, double epsilon) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace windworn::atlas
