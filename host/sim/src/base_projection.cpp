// Texel <-> base-mesh projection (see base_projection.h): welding, rasterizing the base
// triangles in texel space, the restriction CSR and the smoother's adjacency.
#include "windworn/base_projection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "windworn/error.h"
#include "windworn/simulation_inputs.h"
#include "windworn/uv_raster.h"

namespace windworn {

namespace {

/// Welds positions on a grid of `tolerance`; returns the welded id of every position.
std::vector<uint32_t> weld(const BaseMesh& mesh, double tolerance, uint32_t& count) {
  std::map<std::tuple<int64_t, int64_t, int64_t>, uint32_t> cells;
  std::vector<uint32_t> ids(mesh.positions.size());
  count = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto& p = mesh.positions[i];
    const auto key = std::make_tuple(int64_t(std::llround(p[0] / tolerance)),
                                     int64_t(std::llround(p[1] / tolerance)),
                                     int64_t(std::llround(p[2] / tolerance)));
    auto [it, inserted] = cells.emplace(key, count);
    if (inserted) ++count;
    ids[i] = it->second;
  }
  return ids;
}

/// The smoothing graph: the base mesh's triangles, welded, with every edge longer than
/// `max_edge` split by longest-edge bisection (conformal: a split edge is split in every triangle
/// that has it). Each triangle keeps its corners' uvs interpolated in the base triangle it lies
/// in, so it rasterizes onto exactly the texels of that part of the base triangle.
struct SmoothingMesh {
  std::vector<glm::dvec3> positions;             // per graph vertex
  std::vector<std::array<uint32_t, 3>> corners;  // graph vertex ids, the base's orientation
  std::vector<std::array<glm::dvec2, 3>> uvs;    // per corner, atlas uv
};

SmoothingMesh smoothingMesh(const BaseMesh& mesh, const std::vector<uint32_t>& ids,
                            uint32_t welded_count, double max_edge, size_t max_triangles) {
  SmoothingMesh m;
  m.positions.resize(welded_count);
  for (size_t i = mesh.positions.size(); i-- > 0;)
    m.positions[ids[i]] = {mesh.positions[i][0], mesh.positions[i][1], mesh.positions[i][2]};
  for (size_t f = 0; f < mesh.position_indices.size(); ++f) {
    std::array<uint32_t, 3> c{};
    std::array<glm::dvec2, 3> uv{};
    for (size_t k = 0; k < 3; ++k) {
      c[k] = ids[mesh.position_indices[f][k]];
      const auto& t = mesh.uvs[mesh.uv_indices[f][k]];
      uv[k] = {t[0], t[1]};
    }
    m.corners.push_back(c);
    m.uvs.push_back(uv);
  }
  if (!(max_edge > 0)) return m;
  auto length2 = [&](uint32_t a, uint32_t b) {
    const glm::dvec3 d = m.positions[a] - m.positions[b];
    return glm::dot(d, d);
  };
  auto key = [](uint32_t a, uint32_t b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  // The edge of a triangle opposite corner k is (k + 1, k + 2); its longest edge, ties broken by
  // the vertex ids so that every triangle sharing the edge agrees.
  auto longest = [&](const std::array<uint32_t, 3>& c) {
    int best = 0;
    for (int k = 1; k < 3; ++k) {
      const auto e = key(c[size_t((k + 1) % 3)], c[size_t((k + 2) % 3)]);
      const auto b = key(c[size_t((best + 1) % 3)], c[size_t((best + 2) % 3)]);
      const double lk = length2(e.first, e.second), lb = length2(b.first, b.second);
      if (lk > lb || (lk == lb && e < b)) best = k;
    }
    return best;
  };
  const double limit2 = max_edge * max_edge;
  for (int pass = 0; pass < 16; ++pass) {
    // Mark the longest edge of every triangle whose longest edge is too long, then close: a
    // triangle with a marked edge has its longest edge marked too (Rivara), so every split is a
    // bisection of a longest edge and the angles stay bounded.
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> marked;  // edge -> midpoint (set below)
    for (const auto& c : m.corners) {
      const int k = longest(c);
      const auto e = key(c[size_t((k + 1) % 3)], c[size_t((k + 2) % 3)]);
      if (length2(e.first, e.second) > limit2) marked.emplace(e, 0);
    }
    if (marked.empty()) break;
    for (bool changed = true; changed;) {
      changed = false;
      for (const auto& c : m.corners) {
        bool any = false;
        for (int k = 0; k < 3 && !any; ++k)
          any = marked.count(key(c[size_t((k + 1) % 3)], c[size_t((k + 2) % 3)])) > 0;
        const int k = longest(c);
        if (any && marked.emplace(key(c[size_t((k + 1) % 3)], c[size_t((k + 2) % 3)]), 0).second)
          changed = true;
      }
    }
    if (m.corners.size() + 3 * marked.size() > max_triangles) break;
    for (auto& [e, mid] : marked) {
      mid = uint32_t(m.positions.size());
      m.positions.push_back(0.5 * (m.positions[e.first] + m.positions[e.second]));
    }
    SmoothingMesh next;
    next.positions = m.positions;
    // Splits triangle (c, uv) across the edge opposite corner k: corner k to the edge's midpoint.
    std::function<void(const std::array<uint32_t, 3>&, const std::array<glm::dvec2, 3>&)> split;
    split = [&](const std::array<uint32_t, 3>& c, const std::array<glm::dvec2, 3>& uv) {
      int k = -1;
      for (int j = 0; j < 3; ++j)
        if (marked.count(key(c[size_t((j + 1) % 3)], c[size_t((j + 2) % 3)]))) {
          // Split the longest marked edge first.
          if (k < 0 || j == longest(c)) k = j;
        }
      if (k < 0) {
        next.corners.push_back(c);
        next.uvs.push_back(uv);
        return;
      }
      const size_t a = size_t(k), b = size_t((k + 1) % 3), d = size_t((k + 2) % 3);
      const uint32_t mid = marked.at(key(c[b], c[d]));
      const glm::dvec2 uv_mid = 0.5 * (uv[b] + uv[d]);
      split({c[a], c[b], mid}, {uv[a], uv[b], uv_mid});
      split({c[a], mid, c[d]}, {uv[a], uv_mid, uv[d]});
    };
    for (size_t t = 0; t < m.corners.size(); ++t) split(m.corners[t], m.uvs[t]);
    m = std::move(next);
  }
  return m;
}

}  // namespace

BaseProjection buildBaseProjection(const ModelBundle& model, double max_edge) {
  BaseProjection out;
  const BaseMesh& mesh = model.base_mesh;
  const int w = model.width, h = model.height;
  const size_t texels = size_t(w) * size_t(h);
  uint32_t welded_count = 0;
  const std::vector<uint32_t> ids = weld(mesh, 1e-6 * model.diagonal(), welded_count);
  // At most a few graph triangles per texel: a finer graph resolves nothing more.
  const SmoothingMesh graph = smoothingMesh(mesh, ids, welded_count, max_edge,
                                            std::max(4 * texels, 4 * mesh.position_indices.size()));
  out.vertex_count = uint32_t(graph.positions.size());

  // Rasterize every graph triangle in texel space: texel centre (x, y) sits at uv * size - 0.5.
  out.texel_vertices.assign(3 * texels, 0);
  out.texel_weights.assign(3 * texels, 0.0f);
  std::vector<uint8_t> covered(texels, 0);
  for (size_t f = 0; f < graph.corners.size(); ++f) {
    double tx[3], ty[3];
    for (int k = 0; k < 3; ++k) {
      tx[k] = uvToTexel(float(graph.uvs[f][size_t(k)].x), w);
      ty[k] = uvToTexel(float(graph.uvs[f][size_t(k)].y), h);
    }
    rasterizeTriangle(tx, ty, w, h, [&](int x, int y, const std::array<double, 3>& b) {
      const size_t i = size_t(y) * w + x;
      if (covered[i]) return;
      covered[i] = 1;
      for (int k = 0; k < 3; ++k) {
        out.texel_vertices[3 * i + k] = graph.corners[f][size_t(k)];
        out.texel_weights[3 * i + k] = float(std::max(0.0, b[size_t(k)]));
      }
    });
  }
  // Valid texels no triangle covers (rounding at chart borders): take the nearest covered
  // neighbour's vertices and weights, growing outward one ring at a time.
  for (int ring = 0; ring < 4; ++ring) {
    std::vector<size_t> fill;
    for (int y = 1; y < h - 1; ++y)
      for (int x = 1; x < w - 1; ++x) {
        const size_t i = size_t(y) * w + x;
        if (covered[i] || !model.valid[i]) continue;
        for (const int d : {-1, 1, -w, w})
          if (covered[i + d]) {
            for (int k = 0; k < 3; ++k) {
              out.texel_vertices[3 * i + k] = out.texel_vertices[3 * (i + d) + k];
              out.texel_weights[3 * i + k] = out.texel_weights[3 * (i + d) + k];
            }
            fill.push_back(i);
            break;
          }
      }
    for (size_t i : fill) covered[i] = 1;
    out.uncovered_valid_texels += fill.size();
  }
  for (size_t i = 0; i < texels; ++i)
    if (model.valid[i] && !covered[i])
      throw InputError(model.source_dir.string(),
                       "base mesh uvs do not cover the atlas's valid texels");

  // Restriction CSR: vertex -> (texel, weight), over valid texels only. The weight is the hat
  // function times the texel's rest area |S_u x S_v|: restrict_to_base averages the current
  // surface's curvature integral over the rest surface's area.
  std::vector<float> rest_area(texels, 0.0f);
  {
    const PlanarImage& sd = model.surface_derivatives;
    for (size_t i = 0; i < texels; ++i) {
      const glm::dvec3 su(sd.plane(0)[i], sd.plane(1)[i], sd.plane(2)[i]);
      const glm::dvec3 sv(sd.plane(3)[i], sd.plane(4)[i], sd.plane(5)[i]);
      rest_area[i] = float(glm::length(glm::cross(su, sv)));
    }
  }
  std::vector<uint32_t> counts(out.vertex_count + 1, 0);
  for (size_t i = 0; i < texels; ++i)
    if (model.valid[i])
      for (int k = 0; k < 3; ++k)
        if (out.texel_weights[3 * i + k] > 0) ++counts[out.texel_vertices[3 * i + k] + 1];
  out.restrict_offsets.assign(out.vertex_count + 1, 0);
  for (uint32_t v = 0; v < out.vertex_count; ++v)
    out.restrict_offsets[v + 1] = out.restrict_offsets[v] + counts[v + 1];
  out.restrict_texels.resize(out.restrict_offsets.back());
  out.restrict_weights.resize(out.restrict_offsets.back());
  std::vector<uint32_t> cursor(out.restrict_offsets.begin(), out.restrict_offsets.end() - 1);
  for (size_t i = 0; i < texels; ++i)
    if (model.valid[i])
      for (int k = 0; k < 3; ++k)
        if (out.texel_weights[3 * i + k] > 0) {
          const uint32_t v = out.texel_vertices[3 * i + k];
          out.restrict_texels[cursor[v]] = uint32_t(i);
          out.restrict_weights[cursor[v]] = out.texel_weights[3 * i + k] * rest_area[i];
          ++cursor[v];
        }

  // Adjacency from the graph triangles' edges, and the median edge length.
  std::vector<std::set<uint32_t>> neighbours(out.vertex_count);
  std::vector<double> edges;
  for (const auto& tri : graph.corners)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tri[size_t(k)], b = tri[size_t((k + 1) % 3)];
      if (a == b) continue;
      if (neighbours[a].insert(b).second) {
        neighbours[b].insert(a);
        edges.push_back(glm::length(graph.positions[a] - graph.positions[b]));
      }
    }
  // Weights 1/|edge|^2 and the sums per vertex.
  const std::vector<glm::dvec3>& welded = graph.positions;
  std::vector<double> sums(out.vertex_count, 0.0);
  for (uint32_t v = 0; v < out.vertex_count; ++v)
    for (uint32_t u : neighbours[v]) {
      const glm::dvec3 d = welded[v] - welded[u];
      sums[v] += 1.0 / std::max(glm::dot(d, d), 1e-30);
    }
  // v <- v + lambda (weighted mean - v) adds a variance of about 2 lambda / sum(weights): more
  // where the edges are longer. One diffusion time for every vertex instead: a self weight s_v
  // makes the step v <- v + tau sum_u w_uv (u - v) with tau = lambda / (sum_v + s_v), the same
  // for all, chosen at the 90th percentile of the sums (the 10 % of vertices with the shortest
  // edges keep s = 0, the largest stable step). The added variance is then 2 tau everywhere, so
  // the kernel is as wide on a long-edged flat face as along a finely meshed crease.
  std::vector<double> sorted;
  for (double sum : sums)
    if (sum > 0) sorted.push_back(sum);
  WINDWORN_CHECK(!edges.empty() && !sorted.empty());
  const size_t at = sorted.size() - 1 - sorted.size() / 10;
  std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(at), sorted.end());
  const double sum_at = sorted[at];
  out.adjacency_offsets.assign(out.vertex_count + 1, 0);
  for (uint32_t v = 0; v < out.vertex_count; ++v) {
    const double self = std::max(0.0, sum_at - sums[v]);
    const bool with_self = sums[v] > 0 && self > 0;
    out.adjacency_offsets[v + 1] =
        out.adjacency_offsets[v] + uint32_t(neighbours[v].size()) + (with_self ? 1 : 0);
    for (uint32_t u : neighbours[v]) {
      const glm::dvec3 d = welded[v] - welded[u];
      out.adjacency.push_back(u);
      out.adjacency_weights.push_back(float(1.0 / std::max(glm::dot(d, d), 1e-30)));
    }
    if (with_self) {
      out.adjacency.push_back(v);
      out.adjacency_weights.push_back(float(self));
    }
  }
  std::nth_element(edges.begin(), edges.begin() + ptrdiff_t(edges.size() / 2), edges.end());
  out.median_edge = edges[edges.size() / 2];
  out.iteration_variance = 2.0 * kSmoothingLambda / sum_at;
  return out;
}

int smoothingIterations(double variance, const BaseProjection& projection) {
  // The restriction/prolongation pair contributes about h^2 / 6 of the shortest edges, a third
  // of one iteration's variance; each smoother iteration adds `iteration_variance`.
  if (!(projection.iteration_variance > 0)) return 0;
  const double remaining = variance - projection.iteration_variance / 3.0;
  if (remaining <= 0) return 0;
  return int(std::min<double>(kMaxSmoothingIterations,
                              std::ceil(remaining / projection.iteration_variance)));
}

}  // namespace windworn
