// The outer shell (docs/design.md §2 step 2): CGAL::alpha_wrap_3 of the cleaned input as a triangle
// soup, so holes, non-manifold edges and small defects are fine. Also here, because they share
// the AABB-tree machinery: the outward orientation of the input's components relative to the
// shell, and the checks of a closed mesh (watertight, self-intersection free via
// CGAL::Polygon_mesh_processing::does_self_intersect, outward, enclosing another mesh) that
// validate both the shell and the base. CGAL runs on the halfedge mesh (OpenMesh's TriMesh,
// mesh/halfedge_mesh.h) through its BGL adapter.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <vector>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/alpha_wrap_3.h>
#include <fmt/format.h>

#include "mesh/cgal_mesh.h"
#include "mesh/mesh_topology.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

using Kernel = detail::CgalKernel;
using Point = Kernel::Point_3;
using Mesh = detail::CgalMesh;
using detail::fromHalfedgeMesh;
using detail::toHalfedgeMesh;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
namespace PMP = CGAL::Polygon_mesh_processing;

double signedVolume(const TriMesh& m) {
  double v6 = 0;
  for (const auto& t : m.faces)
    v6 += glm::dot(toDvec3(m.positions[t[0]]),
                   glm::cross(toDvec3(m.positions[t[1]]), toDvec3(m.positions[t[2]])));
  return v6 / 6.0;
}

}  // namespace

TriMesh outerShell(const TriMesh& mesh, double alpha, double offset) {
  WINDWORN_CHECK(alpha > 0 && offset > 0);
  std::vector<Point> points;
  points.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) points.emplace_back(p[0], p[1], p[2]);
  std::vector<std::array<size_t, 3>> faces;
  faces.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) faces.push_back({f[0], f[1], f[2]});
  Mesh wrap;
  CGAL::alpha_wrap_3(points, faces, alpha, offset, wrap);
  if (wrap.n_faces() == 0) throw Error("alpha_wrap_3 produced an empty shell");
  TriMesh shell = fromHalfedgeMesh(wrap);
  if (signedVolume(shell) < 0)
    for (auto& t : shell.faces) std::swap(t[1], t[2]);
  return shell;
}

size_t orientTowardShell(TriMesh& mesh, const TriMesh& shell) {
  // Components through manifold edges (union-find).
  const std::vector<detail::EdgeUse> uses = detail::edgeUses(mesh);
  std::vector<uint32_t> parent(mesh.faces.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2) parent[find(uses[i].face)] = find(uses[i + 1].face);
    i = j;
  }
  Mesh sm;
  toHalfedgeMesh(shell, sm);
  Tree tree(faces(sm).first, faces(sm).second, sm);
  tree.accelerate_distance_queries();
  std::vector<double> vote(mesh.faces.size(), 0.0);
  parallelFor(mesh.faces.size(), [&](size_t f) {
    const auto& t = mesh.faces[f];
    const glm::dvec3 c =
        (1.0 / 3.0) * ((toDvec3(mesh.positions[t[0]]) + toDvec3(mesh.positions[t[1]])) +
                       toDvec3(mesh.positions[t[2]]));
    const auto hit = tree.closest_point_and_primitive(Point(c[0], c[1], c[2]));
    const auto n = PMP::compute_face_normal(hit.second, sm);
    const glm::dvec3 fn = detail::faceCross(mesh, f);
    vote[f] = glm::dot(fn, glm::dvec3{n.x(), n.y(), n.z()});  // area-weighted (|fn| = 2 area)
  });
  std::vector<double> total(mesh.faces.size(), 0.0);
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) total[find(f)] += vote[f];
  size_t flipped = 0;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f)
    if (total[find(f)] < 0) {
      std::swap(mesh.faces[f][1], mesh.faces[f][2]);
      ++flipped;
    }
  return flipped;
}

std::string ClosedMeshCheck::problem() const {
  if (!watertight) return "not watertight (open or non-manifold)";
  if (degenerate_faces > 0) return fmt::format("{} degenerate faces", degenerate_faces);
  if (self_intersects) return "self-intersecting";
  if (!outward) return "inside out (negative volume)";
  if (points_outside > 0) return fmt::format("{} input vertices outside", points_outside);
  if (surface_intersections > 0) return fmt::format("cuts {} input faces", surface_intersections);
  return {};
}

ClosedMeshCheck checkClosedMesh(const TriMesh& mesh, const TriMesh& inside) {
  ClosedMeshCheck r;
  Mesh sm;
  const bool built = toHalfedgeMesh(mesh, sm);
  const detail::EdgeCounts ec = detail::countEdges(detail::edgeUses(mesh));
  bool manifold_vertices = built;
  if (built) {
    // A non-manifold vertex shows as fewer halfedges around it than faces using it.
    std::vector<uint32_t> uses(mesh.positions.size(), 0);
    for (const auto& f : mesh.faces)
      for (uint32_t v : f) ++uses[v];
    for (auto v : sm.vertices()) {
      uint32_t around = 0;
      for (auto h : CGAL::halfedges_around_target(v, sm)) {
        (void)h;
        ++around;
      }
      if (around != uses[size_t(v.idx())]) manifold_vertices = false;
    }
  }
  r.watertight = built && manifold_vertices && ec.boundary == 0 && ec.non_manifold == 0 &&
                 ec.inconsistent == 0 && CGAL::is_closed(sm) && !mesh.faces.empty();
  if (!built) return r;
  for (auto f : sm.faces())
    if (PMP::is_degenerate_triangle_face(f, sm)) ++r.degenerate_faces;
  r.self_intersects = PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm);
  r.outward = r.watertight && signedVolume(mesh) > 0;
  if (!r.watertight || inside.faces.empty()) return r;

  Tree tree(faces(sm).first, faces(sm).second, sm);
  tree.build();
  CGAL::Side_of_triangle_mesh<Mesh, Kernel> side(tree);
  std::atomic<size_t> outside{0}, cut{0};
  parallelFor(inside.positions.size(), [&](size_t i) {
    const auto& p = inside.positions[i];
    if (side(Point(p[0], p[1], p[2])) != CGAL::ON_BOUNDED_SIDE) ++outside;
  });
  parallelFor(inside.faces.size(), [&](size_t f) {
    const auto& t = inside.faces[f];
    const auto& a = inside.positions[t[0]];
    const auto& b = inside.positions[t[1]];
    const auto& c = inside.positions[t[2]];
    const Kernel::Triangle_3 tri(Point(a[0], a[1], a[2]), Point(b[0], b[1], b[2]),
                                 Point(c[0], c[1], c[2]));
    if (tri.is_degenerate()) return;
    if (tree.do_intersect(tri)) ++cut;
  });
  r.points_outside = outside;
  r.surface_intersections = cut;
  return r;
}

}  // namespace windworn
