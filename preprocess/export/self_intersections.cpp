// selfIntersections (export.h): the pairs of faces of an exported surface that intersect other
// than along the edges and vertices they share, with CGAL's box-intersection based test on a
// Surface_mesh built from the welded export. One of the few translation units that include CGAL.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <iterator>
#include <utility>
#include <vector>

#include "windworn/error.h"
#include "windworn/export.h"

namespace windworn {

size_t selfIntersections(const SurfaceMesh& surface) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  Mesh mesh;
  mesh.reserve(Mesh::size_type(surface.positions.size()),
               Mesh::size_type(3 * surface.faces.size() / 2),
               Mesh::size_type(surface.faces.size()));
  // The positions as a written file holds them (float): what a user's tool would test.
  for (const auto& p : surface.positions)
    mesh.add_vertex(Kernel::Point_3(double(float(p[0])), double(float(p[1])), double(float(p[2]))));
  for (const auto& f : surface.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    const auto face =
        mesh.add_face(Mesh::Vertex_index(f[0]), Mesh::Vertex_index(f[1]), Mesh::Vertex_index(f[2]));
    if (face == Mesh::null_face())
      throw Error("selfIntersections: the surface is not a manifold triangle mesh");
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(
      mesh, std::back_inserter(pairs));
  return pairs.size();
}

}  // namespace windworn
