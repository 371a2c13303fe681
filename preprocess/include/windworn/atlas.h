// From a base mesh to a model bundle (docs/design.md §2 steps 4-6, seed §3.2.2-3.2.3).
//
// Charts: region growing on the base into topological disks whose face normals stay within a
// cone, compact (a few Lloyd rounds), small charts merged into neighbours, "ears" smoothed.
// Parameterization per chart, each one-to-one: the Yoshizawa-Belyaev-Seidel (SMI 2004)
// stretch-minimizing reweighting seeded with mean-value weights, tried (1) with the boundary on
// a circle (Floater: positive weights + convex boundary) and (2) with the boundary of the
// chart's orthogonal projection on its mean-normal plane when that is a simple polygon (all
// faces face the plane, so the projection is one-to-one and planar mean-value weights reproduce
// it); the lower L2 stretch wins; an iterate that folds is rejected. Uniform texel density by
// 3D area (the largest that packs); skyline packing of the rasterized charts dilated by the
// gutter. Seam table: each gutter texel's point is found by walking its texel-space segment from
// the nearest valid texel across the base triangles, unfolded across the shared 3D edges; its
// partner is that point's location in the chart that owns it, as bilinear taps restricted to
// valid texels. Bake: rays from B along -N_B against the original (CGAL AABB tree, parallel):
// d0 = t, the original's normal (corner normals within the crease angle, interpolated), the
// hit face's material. Gutter texels cast their own ray from the unfolded base point, so S
// continues across the seam exactly (d0 = the partner taps' bilinear d0 when that ray fails).
// Misses (no front-facing hit) fall back to an outward hit within 1% of the diagonal (d0 = 0),
// else to the point of the inward ray closest to the original. Thickness (docs/bundles.md): the
// ray from S along -N_B, started 1e-5 of the diagonal inside, to its first crossing of the
// original; an exit (the face's normal along the ray) gives the thickness, an entry (the ray
// started outside the solid) or no crossing leaves kUnknownThickness.
//
// Quality (manifest "quality", PreprocessReport): ray_hit_fraction = valid texels with a
// front-facing inward hit (on open components, whose back is surface too, a hit on either side
// within 8x the distance to the mesh; farther ones went through a hole and fall back);
// heightfield_violations = valid texels whose hit is within `grazing_angle` of the tangent
// plane (off rims), or whose first hit is a back face on a closed original;
// hausdorff_rel = max of both one-sided distances between the displaced surface P = B - d0 N_B
// at the texels (float maps; texel quads for original -> displaced) and the original, over the
// bbox diagonal; plus stretch, texel density, seam statistics and inverted_texels (valid texels
// whose S_u x S_v does not face N_B: rays crossing before they hit); thickness {unknown_fraction,
// median_rel, min_rel, escaped, entered} over the valid texels.
//
// The result is a complete ModelBundle (bundle.h): every map, the seam table, the surface
// derivatives, the base mesh with atlas uvs and the manifest (without checksums, which
// writeModelBundle adds). The caller (preprocessMesh) may add its own manifest entries
// (input statistics, shell/simplification options and seconds): this function writes
// manifest["preprocess"]["atlas"] (these options) and manifest["seconds"] (its stages), so
// callers should merge into those objects rather than replace them.
#pragma once

#include <string>

#include "windworn/bundle.h"
#include "windworn/mesh_types.h"

namespace windworn {

/// Options of the atlas and bake stages. Angles in degrees, lengths relative to the bbox
/// diagonal of the original unless noted.
struct AtlasOptions {
  std::string source;     // manifest "source" (the input file name or description)
  int resolution = 1024;  // atlas width = height, texels; [64, 8192]
  int gutter = 4;         // gutter width, texels; [2, 64] (>= stencil radius 1 + 1)

  // Charts (region growing on the base mesh).
  double chart_max_normal_deviation = 55.0;  // max angle between a face normal and its chart's
                                             //   axis; (0, 90)
  double chart_max_area_fraction = 0.25;     // max chart area / base area; (0, 1]
  double chart_max_elongation = 1.6;  // compactness: a chart's faces lie within this many radii
                                      //   (of the disk of the chart's area) of its seed; [1, 10]

  // Parameterization (Yoshizawa 2004 reweighting of mean-value weights).
  int stretch_iterations = 20;    // max reweighting iterations (0 = plain mean-value map)
  double stretch_exponent = 1.0;  // eta in w_ij <- w_ij / sigma_j^eta; (0, 2]

  // Bake.
  // The bake direction field N_B at the base's vertices (unit; vertexNormals in
  // mesh_preprocess.h); empty = the angle-weighted vertex normals.
  std::vector<std::array<double, 3>> base_directions;
  double grazing_angle = 2.0;  // a hit whose ray is within this angle of the original's
                               //   tangent plane is a height-field violation; [0, 45]
  double crease_angle = 45.0;  // original normals: faces meeting at a sharper angle than this
                               //   are not averaged (0 = face normals, 180 = smooth)
  double displacement_margin = 0.05;  // max_displacement = max d0 + margin * diagonal; >= 0
  int threads = 0;                    // worker threads for the bake (0 = hardware concurrency)
  bool progress = false;              // one line per stage on stderr
};

/// Builds the model bundle of `original` over `base` (the outer shell's simplification:
/// watertight, 2-manifold, oriented counter-clockwise seen from outside, enclosing `original`).
/// `original` may have holes and defects; its face materials become the material map.
/// Fills `report` (when given): hausdorff_rel, ray_hit_fraction, atlas_coverage,
/// heightfield_violations, charts, base_faces, and appends its stages to `seconds`
/// ("charts", "parameterize", "pack", "bake", "thickness", "metrics"). Throws InputError on bad
/// options and Error when the base breaks its contract (non-manifold edges, degenerate
/// triangles) or the charts cannot be packed.
ModelBundle buildDisplacedModel(const TriMesh& original, const TriMesh& base,
                                const AtlasOptions& options, PreprocessReport* report = nullptr);

}  // namespace windworn
