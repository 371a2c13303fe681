// The mesh pipeline's halfedge mesh: OpenMesh's TriMesh with double-precision points, the type
// CGAL's algorithms (hole filling, alpha wrap, the closed-mesh checks) run on through CGAL's BGL
// adapter for OpenMesh (mesh/cgal_mesh.h). No CGAL here: a translation unit that only builds or
// walks halfedge meshes includes this header alone.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "windworn/error.h"
#include "windworn/mesh_types.h"

namespace windworn::detail {

// (OpenMesh defines HalfedgeTraits, VertexTraits, ... as macros: the name avoids them.)
struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  // Status bits, so that CGAL's Euler operations can remove elements (garbage_collection).
  VertexAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::PrevHalfedge);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using HalfedgeMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

/// Builds the halfedge mesh of `t` (vertex and face indices kept); returns false when a face
/// cannot be added (a non-manifold edge or vertex: OpenMesh refuses complex edges).
inline bool toHalfedgeMesh(const TriMesh& t, HalfedgeMesh& m) {
  m.clear();
  m.reserve(t.positions.size(), 3 * t.faces.size() / 2, t.faces.size());
  for (const auto& p : t.positions) m.add_vertex(HalfedgeMesh::Point(p[0], p[1], p[2]));
  bool ok = true;
  for (const auto& f : t.faces) {
    const auto fh = m.add_face(OpenMesh::VertexHandle(int(f[0])), OpenMesh::VertexHandle(int(f[1])),
                               OpenMesh::VertexHandle(int(f[2])));
    if (!fh.is_valid()) ok = false;
  }
  return ok;
}

/// The triangles of `m` (deleted elements skipped, vertices renumbered in order).
inline TriMesh fromHalfedgeMesh(const HalfedgeMesh& m) {
  TriMesh t;
  std::vector<uint32_t> index(m.n_vertices(), 0);
  t.positions.reserve(m.n_vertices());
  for (const auto v : m.vertices()) {
    index[size_t(v.idx())] = uint32_t(t.positions.size());
    const HalfedgeMesh::Point& p = m.point(v);
    t.positions.push_back({p[0], p[1], p[2]});
  }
  t.faces.reserve(m.n_faces());
  for (const auto f : m.faces()) {
    std::array<uint32_t, 3> tri{};
    int k = 0;
    for (const auto v : m.fv_range(f)) {
      if (k < 3) tri[size_t(k)] = index[size_t(v.idx())];
      ++k;
    }
    WINDWORN_CHECK(k == 3);
    t.faces.push_back(tri);
  }
  return t;
}

}  // namespace windworn::detail
