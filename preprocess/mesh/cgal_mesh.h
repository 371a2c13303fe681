// Conversions between TriMesh and CGAL::Surface_mesh for the translation units of the mesh
// pipeline that use CGAL (outer_shell, fill_holes). Include only from those: CGAL is costly to
// compile.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include "windworn/error.h"
#include "windworn/mesh_types.h"

namespace windworn::detail {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = CGAL::Surface_mesh<CgalKernel::Point_3>;

/// Builds a Surface_mesh; returns false when a face cannot be added (non-manifold input).
inline bool toSurfaceMesh(const TriMesh& t, CgalMesh& m) {
  m.clear();
  m.reserve(CgalMesh::size_type(t.positions.size()), CgalMesh::size_type(3 * t.faces.size() / 2),
            CgalMesh::size_type(t.faces.size()));
  for (const auto& p : t.positions) m.add_vertex(CgalKernel::Point_3(p[0], p[1], p[2]));
  bool ok = true;
  for (const auto& f : t.faces) {
    const auto fd = m.add_face(CgalMesh::Vertex_index(f[0]), CgalMesh::Vertex_index(f[1]),
                               CgalMesh::Vertex_index(f[2]));
    if (fd == CgalMesh::null_face()) ok = false;
  }
  return ok;
}

inline TriMesh fromSurfaceMesh(const CgalMesh& m) {
  TriMesh t;
  std::vector<uint32_t> index(m.number_of_vertices() + m.number_of_removed_vertices(), 0);
  for (auto v : m.vertices()) {
    index[v.idx()] = uint32_t(t.positions.size());
    const CgalKernel::Point_3& p = m.point(v);
    t.positions.push_back({p.x(), p.y(), p.z()});
  }
  for (auto f : m.faces()) {
    std::array<uint32_t, 3> tri{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      if (k < 3) tri[size_t(k)] = index[v.idx()];
      ++k;
    }
    WINDWORN_CHECK(k == 3);
    t.faces.push_back(tri);
  }
  return t;
}

}  // namespace windworn::detail
