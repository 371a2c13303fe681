// Curvature at the base-mesh scale: the restriction of a texel map onto the welded base-mesh
// vertices (hat-function weighted means), a graph Laplacian smoother on those vertices, and the
// prolongation back to texels by barycentric interpolation. The simulation averages the
// curvature that drives erosion at the feature size this way (docs/simulation.md, "Curvature at
// the feature size"): the base mesh is a seam-free coarse level every model has. Built once per run
// on the host; the kernels restrict_to_base, smooth_base and prolong_from_base apply it every step.
#pragma once

#include <cstdint>
#include <vector>

#include "windworn/bundle.h"

namespace windworn {

struct BaseProjection {
  uint32_t vertex_count = 0;  // graph vertices: the welded base-mesh vertices, then the midpoints
                              //   of split edges
  // Prolongation: per texel, 3 welded vertex ids and barycentric weights (all zero for texels
  // no base triangle covers, i.e. empty texels).
  std::vector<uint32_t> texel_vertices;  // 3 per texel
  std::vector<float> texel_weights;      // 3 per texel
  // Restriction (CSR over vertices): the texels each vertex's hat function touches.
  std::vector<uint32_t> restrict_offsets;  // vertex_count + 1
  std::vector<uint32_t> restrict_texels;
  std::vector<float> restrict_weights;
  // Vertex adjacency (CSR) with weights 1/|edge|^2, for the smoother (isotropic in model
  // units on anisotropic meshes), and a vertex's own id with a self weight where its edges are
  // longer than the shortest: one diffusion time per iteration for every vertex.
  std::vector<uint32_t> adjacency_offsets;  // vertex_count + 1
  std::vector<uint32_t> adjacency;
  std::vector<float> adjacency_weights;
  double median_edge = 0;             // median base edge length, model units
  double iteration_variance = 0;      // variance one smoother iteration adds, model units^2
  size_t uncovered_valid_texels = 0;  // valid texels filled from a neighbouring triangle
};

/// Builds the projection of `model`'s atlas onto its base mesh, refined so that no edge is longer
/// than `max_edge` (model units; 0 = the base mesh as it is): base triangles longer than the
/// curvature kernel would otherwise set its width (a flat face of a simplified base spans the
/// whole face). Positions closer than 1e-6 of the bbox diagonal are welded, so UV seams do not cut
/// the graph.
BaseProjection buildBaseProjection(const ModelBundle& model, double max_edge = 0);

/// The smoothing graph's longest edge, as a fraction of the feature size.
inline constexpr double kSmoothingEdgePerFeature = 1.0 / 3.0;

inline constexpr float kSmoothingLambda = 0.5f;  // Jacobi step of the base smoother

/// Smoother iterations after which the restriction/prolongation pair and the smoother together
/// average with a kernel of at least `variance` (model units^2). At most kMaxSmoothingIterations.
int smoothingIterations(double variance, const BaseProjection& projection);
inline constexpr int kMaxSmoothingIterations = 2048;

inline constexpr double kCflNumber = 0.8;            // of the texel spacing per sub-step
inline constexpr int kMaxSubsteps = 64;              // per step
inline constexpr double kMinCurvatureUpdates = 2.0;  // per unit of simulated time (dt = 1)
inline constexpr int kMaxShelterSize = 2048;         // shelter map pixels per side

}  // namespace windworn
