// The bake direction field N_B of a base mesh: the direction of the ray B - t N_B that every
// stage casts from the base (the shell and base checks, the bake) and that the simulation and
// the renderer displace along. One function, so that what is checked is what is baked.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "common/vec.h"
#include "windworn/mesh_types.h"

namespace windworn::detail {

/// Unit vertex directions of `base` (a closed, consistently oriented triangle mesh): the
/// angle-weighted mean of the face normals around each vertex, then, when `length` > 0,
/// diffused over the base's edge graph for a Gaussian kernel of standard deviation `length` / 2
/// (model units) and renormalized.
///
/// Why smooth: the rays of the angle-weighted field from a sharply curved part of the base (a
/// thin rim, a cube's edge) converge at a focal surface about one base triangle deep; past it
/// neighbouring rays have crossed, so a surface eroded deeper than that is no longer a height
/// field over the base and its map from texels folds. Spreading the turn of the directions over
/// `length` moves the focal surface to about `length` / 2 deep (docs/simulation.md).
/// Each iteration is v <- v + tau_v sum_u w_uv (u - v), w_uv = 1 / |uv|^2 (isotropic in model
/// units) with one tau for every vertex except where that would be unstable. `reach` (per vertex,
/// model units, optional) narrows the kernel where the solid is thin: its standard deviation
/// stays within about reach[v] (the rays from the two sides of a thin part must meet at its
/// middle, not cross before it).
inline std::vector<glm::dvec3> bakeDirections(const TriMesh& base, double length,
                                              const std::vector<double>* reach = nullptr) {
  const size_t nv = base.positions.size();
  std::vector<glm::dvec3> n(nv, glm::dvec3{0, 0, 0});
  for (const auto& f : base.faces) {
    const glm::dvec3 p[3] = {toDvec3(base.positions[f[0]]), toDvec3(base.positions[f[1]]),
                             toDvec3(base.positions[f[2]])};
    const glm::dvec3 fn = normalizeOrZero(glm::cross(p[1] - p[0], p[2] - p[0]));
    for (int k = 0; k < 3; ++k)
      n[f[size_t(k)]] += cornerAngle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]) * fn;
  }
  for (auto& x : n) x = normalizeOrZero(x);
  if (!(length > 0) || nv == 0) return n;

  // Undirected edges (each once), as compressed adjacency with weights 1 / |e|^2.
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(3 * base.faces.size());
  for (const auto& f : base.faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<uint32_t> start(nv + 1, 0);
  for (const auto& [a, b] : edges) {
    ++start[a + 1];
    ++start[b + 1];
  }
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> nbr(start[nv]), fill(start.begin(), start.end() - 1);
  std::vector<double> w(start[nv]), sum_w(nv, 0.0);  // sum_w: of the unscaled weights
  for (const auto& [a, b] : edges) {
    const glm::dvec3 e = toDvec3(base.positions[a]) - toDvec3(base.positions[b]);
    const double wt = 1.0 / std::max(glm::dot(e, e), 1e-300);
    // Where the solid is thin the kernel narrows to its reach: a conductance (2 r / length)^2
    // on the edge gives a variance of about r^2 there.
    const double r = reach ? std::min((*reach)[a], (*reach)[b]) : length;
    const double cond = std::min(1.0, (2 * r / length) * (2 * r / length));
    sum_w[a] += wt;
    sum_w[b] += wt;
    nbr[fill[a]] = b;
    w[fill[a]++] = wt * cond;
    nbr[fill[b]] = a;
    w[fill[b]++] = wt * cond;
  }
  // tau at the 90th percentile of sum w (the 10 % of vertices with the shortest edges take the
  // largest stable step instead). A step adds a variance of tau * (sum_u w |uv|^2) / 2 =
  // tau * degree / 2 per tangent axis.
  std::vector<double> sorted = sum_w;
  const size_t q = std::min(nv - 1, size_t(0.9 * double(nv)));
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(q), sorted.end());
  const double tau = 0.5 / std::max(sorted[q], 1e-300);
  const double degree = double(start[nv]) / double(nv);
  const double variance = 0.25 * length * length;
  const int iterations =
      int(std::min(4000.0, std::ceil(variance / std::max(tau * degree / 2, 1e-300))));
  std::vector<glm::dvec3> next(nv);
  for (int it = 0; it < iterations; ++it) {
    for (size_t v = 0; v < nv; ++v) {
      glm::dvec3 lap{0, 0, 0};
      for (uint32_t i = start[v]; i < start[v + 1]; ++i) lap += w[i] * (n[nbr[i]] - n[v]);
      next[v] = n[v] + std::min(tau, 0.5 / std::max(sum_w[v], 1e-300)) * lap;
    }
    n.swap(next);
  }
  for (auto& x : n) x = normalizeOrZero(x);
  return n;
}

}  // namespace windworn::detail
