// selfIntersections and untangleFolds (export.h): the pairs of faces of an exported surface that
// intersect other than along the edges and vertices they share, with CGAL's box-intersection
// based test on a Surface_mesh built from the welded export, and the relaxation that removes
// them. One of the few translation units that include CGAL.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>
#include <vector>

#include "windworn/error.h"
#include "windworn/export.h"

namespace windworn {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using FacePairs = std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>>;

// The positions as a written file holds them (float): what a user's tool would test.
Kernel::Point_3 filePoint(const std::array<double, 3>& p) {
  return Kernel::Point_3(double(float(p[0])), double(float(p[1])), double(float(p[2])));
}

/// The Surface_mesh of `positions`/`faces`, degenerate faces left out; `index` (when given) gets
/// each mesh face's index in `faces`.
Mesh buildMesh(const std::vector<std::array<double, 3>>& positions,
               const std::vector<std::array<uint32_t, 3>>& faces,
               std::vector<uint32_t>* index = nullptr) {
  Mesh mesh;
  mesh.reserve(Mesh::size_type(positions.size()), Mesh::size_type(3 * faces.size() / 2),
               Mesh::size_type(faces.size()));
  for (const auto& p : positions) mesh.add_vertex(filePoint(p));
  for (size_t i = 0; i < faces.size(); ++i) {
    const auto& f = faces[i];
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    if (index) index->push_back(uint32_t(i));
    const auto face =
        mesh.add_face(Mesh::Vertex_index(f[0]), Mesh::Vertex_index(f[1]), Mesh::Vertex_index(f[2]));
    if (face == Mesh::null_face())
      throw Error("selfIntersections: the surface is not a manifold triangle mesh");
  }
  return mesh;
}

template <class FaceRange>
FacePairs crossingPairs(const Mesh& mesh, const FaceRange& range) {
  FacePairs pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(
      range, mesh, std::back_inserter(pairs));
  return pairs;
}

/// Compressed adjacency lists: the neighbours of vertex v are at[from[v] .. from[v + 1]).
struct Adjacency {
  std::vector<uint32_t> from, at;
  size_t size(uint32_t v) const { return from[v + 1] - from[v]; }
};

Adjacency compress(size_t vertices, const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  Adjacency a;
  a.from.assign(vertices + 1, 0);
  for (const auto& e : edges) ++a.from[e.first + 1], ++a.from[e.second + 1];
  for (size_t v = 0; v < vertices; ++v) a.from[v + 1] += a.from[v];
  a.at.resize(a.from[vertices]);
  std::vector<uint32_t> fill(a.from.begin(), a.from.end() - 1);
  for (const auto& e : edges) a.at[fill[e.first]++] = e.second, a.at[fill[e.second]++] = e.first;
  return a;
}

}  // namespace

size_t selfIntersections(const SurfaceMesh& surface) {
  const Mesh mesh = buildMesh(surface.positions, surface.faces);
  return crossingPairs(mesh, faces(mesh)).size();
}

FoldRepair untangleFolds(std::vector<std::array<double, 3>>& positions,
                         const std::vector<std::array<uint32_t, 3>>& faces,
                         std::vector<uint32_t>* crossing_left, int max_rounds) {
  FoldRepair r;
  std::vector<uint32_t> face_index;
  Mesh mesh = buildMesh(positions, faces, &face_index);
  FacePairs pairs = crossingPairs(mesh, CGAL::faces(mesh));
  r.pairs_found = pairs.size();
  if (pairs.empty()) return r;

  // The edges, each once.
  const size_t nv = positions.size();
  std::vector<std::pair<uint32_t, uint32_t>> half;
  half.reserve(3 * faces.size());
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      if (a != b) half.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(half.begin(), half.end());
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (size_t i = 0; i < half.size();) {
    size_t j = i + 1;
    while (j < half.size() && half[j] == half[i]) ++j;
    edges.push_back(half[i]);
    i = j;
  }
  const Adjacency ring = compress(nv, edges);

  const std::vector<std::array<double, 3>> original = positions;
  std::vector<uint8_t> in(nv, 0), moved(nv, 0), face_in(mesh.number_of_faces(), 0);
  std::vector<uint32_t> region, next;
  std::vector<std::array<double, 3>> relaxed;
  std::vector<Mesh::Face_index> local;
  // Grows `set` (flags in `in`) by `rings` rings of neighbours.
  auto dilate = [&](std::vector<uint32_t>& set, int rings) {
    size_t begin = 0;
    for (int k = 0; k < rings; ++k) {
      const size_t end = set.size();
      for (size_t i = begin; i < end; ++i)
        for (uint32_t j = ring.from[set[i]]; j < ring.from[set[i] + 1]; ++j)
          if (!in[ring.at[j]]) in[ring.at[j]] = 1, set.push_back(ring.at[j]);
      begin = end;
    }
  };
  bool whole = true;  // `pairs` are the whole surface's, not only those around the region
  int round = 0;
  for (; round < max_rounds && !pairs.empty(); ++round) {
    region.clear();
    for (const auto& pr : pairs)
      for (const Mesh::Face_index f : {pr.first, pr.second})
        for (const Mesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
          if (!in[v]) in[v] = 1, region.push_back(uint32_t(v));
    dilate(region, std::min(1 + round / 2, 10));

    // Four Jacobi sweeps of the umbrella operator, half a step each; the vertices outside the
    // region hold it in place.
    for (int sweep = 0; sweep < 4; ++sweep) {
      relaxed.resize(region.size());
      for (size_t i = 0; i < region.size(); ++i) {
        const uint32_t v = region[i];
        std::array<double, 3> mean{0, 0, 0};
        for (uint32_t j = ring.from[v]; j < ring.from[v + 1]; ++j)
          for (int c = 0; c < 3; ++c) mean[size_t(c)] += positions[ring.at[j]][size_t(c)];
        const double w = 1.0 / double(ring.size(v));
        for (int c = 0; c < 3; ++c)
          relaxed[i][size_t(c)] = 0.5 * (positions[v][size_t(c)] + w * mean[size_t(c)]);
      }
      for (size_t i = 0; i < region.size(); ++i) positions[region[i]] = relaxed[i];
    }
    for (uint32_t v : region) {
      mesh.point(Mesh::Vertex_index(v)) = filePoint(positions[v]);
      moved[v] = 1;
    }

    // Recheck the faces around the region; the whole surface once those are clean.
    next = region;
    dilate(next, 2);
    local.clear();
    for (uint32_t v : next)
      for (const Mesh::Face_index f :
           CGAL::faces_around_target(mesh.halfedge(Mesh::Vertex_index(v)), mesh))
        if (f != Mesh::null_face() && !face_in[f]) face_in[f] = 1, local.push_back(f);
    for (uint32_t v : next) in[v] = 0;  // `next` holds `region`: all flags clear again
    for (const Mesh::Face_index f : local) face_in[f] = 0;
    pairs = crossingPairs(mesh, local);
    whole = pairs.empty();
    if (whole) pairs = crossingPairs(mesh, CGAL::faces(mesh));
  }
  // The rounds ran out on a local check: what is left anywhere.
  if (!whole) pairs = crossingPairs(mesh, CGAL::faces(mesh));
  r.rounds = round;
  r.pairs_left = pairs.size();
  if (crossing_left) {
    crossing_left->clear();
    for (const auto& pr : pairs)
      for (const Mesh::Face_index f : {pr.first, pr.second})
        crossing_left->push_back(face_index[size_t(f)]);
    std::sort(crossing_left->begin(), crossing_left->end());
    crossing_left->erase(std::unique(crossing_left->begin(), crossing_left->end()),
                         crossing_left->end());
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!moved[v]) continue;
    ++r.vertices_moved;
    double d2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = positions[v][size_t(c)] - original[v][size_t(c)];
      d2 += d * d;
    }
    r.max_move = std::max(r.max_move, std::sqrt(d2));
  }
  return r;
}

}  // namespace windworn
