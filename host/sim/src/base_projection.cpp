// Texel <-> base-mesh projection (see base_projection.h): welding, rasterizing the base
// triangles in texel space, the restriction CSR and the smoother's adjacency.
#include "windworn/base_projection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include <glm/geometric.hpp>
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

}  // namespace

BaseProjection buildBaseProjection(const ModelBundle& model) {
  BaseProjection out;
  const BaseMesh& mesh = model.base_mesh;
  const int w = model.width, h = model.height;
  const size_t texels = size_t(w) * size_t(h);
  const std::vector<uint32_t> ids = weld(mesh, 1e-6 * model.diagonal(), out.vertex_count);

  // Rasterize every base triangle in texel space: texel centre (x, y) sits at uv * size - 0.5.
  out.texel_vertices.assign(3 * texels, 0);
  out.texel_weights.assign(3 * texels, 0.0f);
  std::vector<uint8_t> covered(texels, 0);
  std::vector<int32_t> texel_triangle(texels, -1);
  for (size_t f = 0; f < mesh.position_indices.size(); ++f) {
    double tx[3], ty[3];
    for (int k = 0; k < 3; ++k) {
      const auto& uv = mesh.uvs[mesh.uv_indices[f][size_t(k)]];
      tx[k] = uvToTexel(uv[0], w);
      ty[k] = uvToTexel(uv[1], h);
    }
    rasterizeTriangle(tx, ty, w, h, [&](int x, int y, const std::array<double, 3>& b) {
      const size_t i = size_t(y) * w + x;
      if (covered[i]) return;
      covered[i] = 1;
      texel_triangle[i] = int32_t(f);
      for (int k = 0; k < 3; ++k) {
        out.texel_vertices[3 * i + k] = ids[mesh.position_indices[f][size_t(k)]];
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

  // Restriction CSR: vertex -> (texel, weight), over valid texels only.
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
          out.restrict_weights[cursor[v]] = out.texel_weights[3 * i + k];
          ++cursor[v];
        }

  // Adjacency from the triangles' edges (welded), and the median edge length.
  std::vector<std::set<uint32_t>> neighbours(out.vertex_count);
  std::vector<double> edges;
  for (const auto& tri : mesh.position_indices)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = ids[tri[size_t(k)]], b = ids[tri[size_t((k + 1) % 3)]];
      if (a == b) continue;
      if (neighbours[a].insert(b).second) {
        neighbours[b].insert(a);
        const auto& p = mesh.positions[tri[size_t(k)]];
        const auto& q = mesh.positions[tri[size_t((k + 1) % 3)]];
        edges.push_back(std::hypot(double(p[0] - q[0]), double(p[1] - q[1]), double(p[2] - q[2])));
      }
    }
  // Welded positions (first occurrence) for the edge weights.
  std::vector<glm::dvec3> welded(out.vertex_count);
  for (size_t i = mesh.positions.size(); i-- > 0;)
    welded[ids[i]] = {mesh.positions[i][0], mesh.positions[i][1], mesh.positions[i][2]};
  out.adjacency_offsets.assign(out.vertex_count + 1, 0);
  std::vector<double> variances;
  for (uint32_t v = 0; v < out.vertex_count; ++v) {
    out.adjacency_offsets[v + 1] = out.adjacency_offsets[v] + uint32_t(neighbours[v].size());
    double sum = 0;
    for (uint32_t u : neighbours[v]) {
      const glm::dvec3 d = welded[v] - welded[u];
      const double len2 = glm::dot(d, d);
      const double weight = 1.0 / std::max(len2, 1e-30);
      out.adjacency.push_back(u);
      out.adjacency_weights.push_back(float(weight));
      sum += weight;
    }
    // v <- v + lambda (weighted mean - v) adds a variance of about 2 lambda / sum(weights).
    if (sum > 0) variances.push_back(2.0 * kSmoothingLambda / sum);
  }
  WINDWORN_CHECK(!edges.empty() && !variances.empty());
  std::nth_element(edges.begin(), edges.begin() + ptrdiff_t(edges.size() / 2), edges.end());
  out.median_edge = edges[edges.size() / 2];
  std::nth_element(variances.begin(), variances.begin() + ptrdiff_t(variances.size() / 10),
                   variances.end());
  out.iteration_variance = variances[variances.size() / 10];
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
