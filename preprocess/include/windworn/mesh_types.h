// Plain triangle meshes passed between the stages of the mesh pipeline: loading and
// cleaning, the outer shell, the simplified base, and the atlas/bake stage. Double precision.
// The stages that need a halfedge structure (hole filling, alpha wrap, closed-mesh checks,
// simplification) build OpenMesh's TriMesh from it (preprocess/mesh/halfedge_mesh.h) and run
// CGAL on that through CGAL's BGL adapter; CGAL and OpenMesh stay out of the public headers.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace windworn {

struct TriMesh {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<uint32_t, 3>> faces;  // counter-clockwise seen from outside
  std::vector<uint8_t> face_material;          // per face material id (empty = all 0)
  std::vector<uint8_t> face_fill;  // 1 = a face fillHoles added, not in the input (empty = none)
};

/// What fillHoles found and did.
struct HoleFillStats {
  size_t holes = 0;     // boundary loops
  size_t filled = 0;    // closed with a patch
  size_t unfaired = 0;  // of those, patches whose fairing failed (triangulated and refined)
  size_t open = 0;      // left open: larger than max_extent
  size_t failed = 0;    // no triangulation found
  size_t faces_added = 0, vertices_added = 0;
  double area_fraction = 0;   // fill area / input area
  double largest_extent = 0;  // of all loops (absolute)
  bool non_manifold = false;  // no halfedge structure (non-manifold input): nothing filled
};

/// What the mesh pipeline measured and decided; written into manifest.json ("quality",
/// "seconds", "input" sections).
struct PreprocessReport {
  // Input
  size_t input_vertices = 0, input_faces = 0;
  size_t merged_vertices = 0, degenerate_faces = 0;
  size_t boundary_edges = 0, non_manifold_edges = 0;
  std::vector<std::string> material_names;  // index = material id
  std::vector<std::string> input_notes;     // what the reader ignored (labels, colours)

  // Cleaning and shell/base stages (mesh pipeline)
  size_t duplicate_faces = 0;        // faces dropped because another had the same 3 vertices
  size_t triangulated_polygons = 0;  // input polygons with more than 3 vertices
  size_t unreferenced_vertices = 0;  // vertices no kept face uses (dropped)
  size_t flipped_faces = 0;          // faces reoriented (consistency, outward orientation)
  size_t shell_faces = 0;            // faces of the alpha-wrap outer shell
  double diagonal = 0;               // bbox diagonal of the cleaned input (model units)
  size_t base_attempts = 0;          // simplifications tried before the base validated

  HoleFillStats holes;             // hole filling (fillHoles)
  double fill_texel_fraction = 0;  // valid texels whose surface point lies on a fill face

  // Quality (docs/design.md §3)
  double hausdorff_rel = 0;     // displaced surface vs input, relative to the bbox diagonal
  double ray_hit_fraction = 0;  // valid texels whose inward ray hit the input
  double atlas_coverage = 0;    // valid texels / atlas texels
  size_t heightfield_violations = 0;
  size_t base_faces = 0, charts = 0;
  bool base_watertight = false, base_self_intersects = true;
  // Seconds per stage, in order
  std::vector<std::pair<std::string, double>> seconds;
};

}  // namespace windworn
