// Topology helpers shared by the mesh pipeline's stages (mesh/, shell/, atlas/, export/): the
// face normal, edge uses and counts of a TriMesh, and its open parts; with common/vec.h (GLM) and
// common/parallel_for.h. No CGAL here, so including it costs nothing.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/parallel_for.h"
#include "common/vec.h"
#include "windworn/mesh_types.h"

namespace windworn::detail {

/// Twice-area normal of face f (cross product of two edges, counter-clockwise).
inline glm::dvec3 faceCross(const TriMesh& m, size_t f) {
  const auto& t = m.faces[f];
  const glm::dvec3 a = toDvec3(m.positions[t[0]]);
  return glm::cross(toDvec3(m.positions[t[1]]) - a, toDvec3(m.positions[t[2]]) - a);
}

/// One directed use of an undirected edge by a face.
struct EdgeUse {
  uint64_t key;    // (min << 32) | max
  uint32_t face;   // face index
  uint8_t corner;  // the edge runs from corner to corner + 1 (mod 3)
  bool forward;    // true when that direction is min -> max
};

/// All edge uses of a mesh, sorted by edge key (uses of one edge are consecutive).
inline std::vector<EdgeUse> edgeUses(const TriMesh& m) {
  std::vector<EdgeUse> uses;
  uses.reserve(m.faces.size() * 3);
  for (uint32_t f = 0; f < m.faces.size(); ++f)
    for (uint8_t c = 0; c < 3; ++c) {
      const uint32_t a = m.faces[f][c], b = m.faces[f][(c + 1) % 3];
      const uint32_t lo = std::min(a, b), hi = std::max(a, b);
      uses.push_back({(uint64_t(lo) << 32) | hi, f, c, a < b});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  return uses;
}

/// Edge counts of a mesh: edges with one face (boundary) and with more than two (non-manifold).
struct EdgeCounts {
  size_t edges = 0, boundary = 0, non_manifold = 0, inconsistent = 0;
};
inline EdgeCounts countEdges(const std::vector<EdgeUse>& uses) {
  EdgeCounts c;
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    ++c.edges;
    if (j - i == 1) ++c.boundary;
    if (j - i > 2) ++c.non_manifold;
    if (j - i == 2 && uses[i].forward == uses[i + 1].forward) ++c.inconsistent;
    i = j;
  }
  return c;
}

/// The open parts of a mesh: `rim` marks vertices on a boundary or non-manifold edge, `open`
/// the faces of components (connected through manifold edges) that have such an edge. Either
/// side of an open component may face the shell that wraps it.
struct OpenParts {
  std::vector<uint8_t> open;  // per face
  std::vector<uint8_t> rim;   // per vertex
  bool any = false;
};
inline OpenParts openParts(const TriMesh& m) {
  const size_t nf = m.faces.size();
  OpenParts o;
  o.open.assign(nf, 0);
  o.rim.assign(m.positions.size(), 0);
  std::vector<uint32_t> parent(nf);
  for (uint32_t f = 0; f < nf; ++f) parent[f] = f;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const std::vector<EdgeUse> uses = edgeUses(m);
  std::vector<uint8_t> open_face(nf, 0);
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2) {
      parent[find(uses[i].face)] = find(uses[i + 1].face);
    } else {
      for (size_t k = i; k < j; ++k) open_face[uses[k].face] = 1;
      o.rim[uint32_t(uses[i].key >> 32)] = o.rim[uint32_t(uses[i].key & 0xffffffffu)] = 1;
      o.any = true;
    }
    i = j;
  }
  std::vector<uint8_t> open_root(nf, 0);
  for (uint32_t f = 0; f < nf; ++f)
    if (open_face[f]) open_root[find(f)] = 1;
  for (uint32_t f = 0; f < nf; ++f) o.open[f] = open_root[find(f)];
  return o;
}

/// Faces turned over against the surface around them: the face's normal points more than 120
/// degrees away both from the sum of the unit normals of the other faces that share a vertex
/// with it and from a neighbour across one of its edges (a fold). Such a face lies folded back
/// over its surroundings, a local self-intersection of the input (a vertex moved across its
/// one-ring): from outside its back is seen where its front should be. (A face of a closed input
/// that does not cross itself is never seen from behind first, so where the test is wrong, as
/// it can be on the long fans of a CAD model, treating the face as seen from behind changes
/// nothing.)
inline std::vector<uint8_t> turnedOverFaces(const TriMesh& m) {
  const size_t nf = m.faces.size(), nv = m.positions.size();
  std::vector<glm::dvec3> n(nf);
  std::vector<glm::dvec3> vertex_sum(nv, glm::dvec3{});
  for (size_t f = 0; f < nf; ++f) {
    n[f] = normalizeOrZero(faceCross(m, f));
    for (uint32_t v : m.faces[f]) vertex_sum[v] += n[f];
  }
  // Faces sharing a vertex with f, each once: the three vertex sums count f three times and
  // the faces across its edges twice; those corrections need the edge neighbours.
  std::vector<glm::dvec3> edge_sum(nf, glm::dvec3{});
  std::vector<uint8_t> folded(nf, 0);
  const std::vector<EdgeUse> uses = edgeUses(m);
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    for (size_t a = i; a < j; ++a)
      for (size_t b = i; b < j; ++b)
        if (a != b) {
          edge_sum[uses[a].face] += n[uses[b].face];
          if (glm::dot(n[uses[a].face], n[uses[b].face]) < -0.5) folded[uses[a].face] = 1;
        }
    i = j;
  }
  std::vector<uint8_t> turned(nf, 0);
  parallelFor(nf, [&](size_t f) {
    glm::dvec3 around{};
    for (uint32_t v : m.faces[f]) around += vertex_sum[v];
    around -= 3.0 * n[f] + edge_sum[f];
    const double l = glm::length(around);
    turned[f] = folded[f] && l > 0 && glm::dot(n[f], around) < -0.5 * l;
  });
  return turned;
}

}  // namespace windworn::detail
