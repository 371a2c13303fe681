// Hole filling (docs/design.md §2 step 1, repair): the boundary loops of the cleaned input that
// span at most a given fraction of its bbox diagonal are closed with
// CGAL::Polygon_mesh_processing::triangulate_refine_and_fair_hole (a minimal-weight
// triangulation of the loop, refined to the density around it, then faired to tangent
// continuity with Eigen) on the pipeline's halfedge mesh (OpenMesh, mesh/halfedge_mesh.h), so
// that a scan with missing patches becomes the solid it was and the wind erodes it as one. Larger
// loops are left open: the outer shell then wraps both sides of that sheet. Fill faces are appended
// after the input's faces, flagged in TriMesh::face_fill, and take the majority material of the
// faces around their loop.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <unordered_map>
#include <vector>

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include "mesh/cgal_mesh.h"
#include "mesh/mesh_topology.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

using Mesh = detail::CgalMesh;
using Traits = detail::CgalTraits;
namespace PMP = CGAL::Polygon_mesh_processing;

double triangleArea(const TriMesh& m, size_t f) {
  return 0.5 * glm::length(detail::faceCross(m, f));
}

}  // namespace

HoleFillStats fillHoles(TriMesh& mesh, double max_extent) {
  HoleFillStats st;
  const detail::EdgeCounts edges = detail::countEdges(detail::edgeUses(mesh));
  if (edges.boundary == 0) return st;
  Mesh sm;
  if (!detail::toHalfedgeMesh(mesh, sm)) {
    // A non-manifold vertex or edge: no halfedge structure to fill on. The loops stay open.
    st.non_manifold = true;
    return st;
  }
  std::vector<Traits::halfedge_descriptor> cycles;
  PMP::extract_boundary_cycles(sm, std::back_inserter(cycles));
  st.holes = cycles.size();

  const size_t input_faces = mesh.faces.size();
  std::vector<uint8_t> material = mesh.face_material;
  for (const Traits::halfedge_descriptor start : cycles) {
    // The loop's extent (largest distance between two of its vertices) and the material of the
    // faces around it.
    std::vector<glm::dvec3> loop;
    std::unordered_map<uint8_t, size_t> votes;
    for (const auto h : CGAL::halfedges_around_face(start, sm)) {
      const auto& p = sm.point(target(h, sm));
      loop.push_back({p[0], p[1], p[2]});
      const auto f = face(opposite(h, sm), sm);
      if (!material.empty() && f != Traits::null_face() && size_t(f.idx()) < input_faces)
        ++votes[material[size_t(f.idx())]];
    }
    double extent = 0;
    for (size_t i = 0; i < loop.size(); ++i)
      for (size_t j = i + 1; j < loop.size(); ++j)
        extent = std::max(extent, glm::length(loop[i] - loop[j]));
    st.largest_extent = std::max(st.largest_extent, extent);
    if (extent > max_extent) {
      ++st.open;
      continue;
    }
    std::vector<Traits::face_descriptor> new_faces;
    std::vector<Traits::vertex_descriptor> new_vertices;
    const auto result = PMP::triangulate_refine_and_fair_hole(
        sm, start, std::back_inserter(new_faces), std::back_inserter(new_vertices),
        CGAL::parameters::fairing_continuity(1));
    if (new_faces.empty()) {
      ++st.failed;
      continue;
    }
    ++st.filled;
    if (!std::get<0>(result)) ++st.unfaired;
    uint8_t mat = 0;
    size_t best = 0;
    for (const auto& [id, n] : votes)
      if (n > best || (n == best && id < mat)) {
        best = n;
        mat = id;
      }
    if (!material.empty()) {
      material.resize(sm.n_faces(), 0);
      for (const auto f : new_faces) material[size_t(f.idx())] = mat;
    }
  }
  if (st.filled == 0) return st;

  // Nothing was removed, so indices are kept: input faces first, fill faces after them.
  TriMesh filled = detail::fromHalfedgeMesh(sm);
  WINDWORN_CHECK(filled.faces.size() >= input_faces &&
                 filled.positions.size() >= mesh.positions.size());
  st.faces_added = filled.faces.size() - input_faces;
  st.vertices_added = filled.positions.size() - mesh.positions.size();
  filled.face_fill = mesh.face_fill;
  filled.face_fill.resize(input_faces, 0);
  filled.face_fill.resize(filled.faces.size(), 1);
  if (!material.empty()) {
    material.resize(filled.faces.size(), 0);
    filled.face_material = std::move(material);
  }
  double input_area = 0, fill_area = 0;
  for (size_t f = 0; f < filled.faces.size(); ++f)
    (f < input_faces ? input_area : fill_area) += triangleArea(filled, f);
  st.area_fraction = input_area > 0 ? fill_area / input_area : 0;
  mesh = std::move(filled);
  return st;
}

}  // namespace windworn
