// Charts on the base mesh (docs/design.md §2 step 4): the base's topology, then region growing into
// topological disks with a bounded normal deviation, compact (the frontier stays within a few
// radii of the disk of the chart's area), refined by a few Lloyd rounds (re-seed every chart at
// its innermost face, regrow all charts together by distance); then small charts are dissolved
// into their neighbours and "ears" (faces with two border edges against one chart) move over.
//
// Disk invariant: a chart starts as one triangle and only grows by faces that keep it a disk:
// a face sharing exactly one edge with the chart whose third vertex the chart does not touch
// (adds an ear), or a face sharing two edges (fills a notch; on a 2-manifold the two edges are
// consecutive on the chart's simple boundary loop). A face sharing one edge whose third vertex
// the chart already touches would pinch the boundary or enclose a hole; one sharing three
// edges would close the surface. buildChartMesh checks the result (one loop, Euler
// characteristic 1) all the same.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <queue>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "atlas/internal.h"
#include "common/bake_directions.h"
#include "windworn/error.h"

namespace windworn::atlas {

BaseTopology buildBaseTopology(const TriMesh& base,
                               const std::vector<std::array<double, 3>>& directions) {
  BaseTopology t;
  const size_t nv = base.positions.size(), nf = base.faces.size();
  if (nv < 4 || nf < 4)
    throw Error(fmt::format("base mesh too small ({} vertices, {} faces)", nv, nf));
  t.position.resize(nv);
  double extent = 0;
  for (size_t i = 0; i < nv; ++i) {
    const auto& p = base.positions[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw Error(fmt::format("base mesh vertex {} is not finite", i));
    t.position[i] = toDvec3(p);
    extent = std::max({extent, std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
  }
  t.face = base.faces;
  t.adjacent.assign(nf, {-1, -1, -1});
  t.adjacent_edge.assign(nf, {-1, -1, -1});
  t.face_normal.resize(nf);
  t.face_area.resize(nf);
  std::unordered_map<uint64_t, uint32_t> half_edges;  // (a << 32 | b) -> 3 * face + edge
  half_edges.reserve(3 * nf);
  const double tiny = 1e-24 * std::max(extent * extent, 1e-300);
  for (size_t f = 0; f < nf; ++f) {
    const auto& F = t.face[f];
    for (int k = 0; k < 3; ++k)
      if (F[size_t(k)] >= nv) throw Error(fmt::format("base face {} has a bad vertex index", f));
    if (F[0] == F[1] || F[1] == F[2] || F[0] == F[2])
      throw Error(fmt::format("base face {} repeats a vertex", f));
    const glm::dvec3 n =
        glm::cross(t.position[F[1]] - t.position[F[0]], t.position[F[2]] - t.position[F[0]]);
    const double a2 = glm::dot(n, n);
    if (!(a2 > tiny)) throw Error(fmt::format("base face {} is degenerate (zero area)", f));
    t.face_area[f] = 0.5 * std::sqrt(a2);
    t.face_normal[f] = normalizeOrZero(n);
    t.total_area += t.face_area[f];
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = F[size_t(k)], b = F[size_t((k + 1) % 3)];
      if (!half_edges.emplace((a << 32) | b, uint32_t(3 * f + size_t(k))).second)
        throw Error(fmt::format(
            "base mesh edge ({}, {}) is non-manifold or inconsistently oriented", a, b));
    }
  }
  for (size_t f = 0; f < nf; ++f) {
    const auto& F = t.face[f];
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = F[size_t(k)], b = F[size_t((k + 1) % 3)];
      auto it = half_edges.find((b << 32) | a);
      if (it == half_edges.end()) {
        ++t.boundary_edges;
        continue;
      }
      t.adjacent[f][size_t(k)] = int32_t(it->second / 3);
      t.adjacent_edge[f][size_t(k)] = int8_t(it->second % 3);
    }
  }
  // N_B: the bake direction field (angle-weighted vertex normals, smoothed over the base).
  if (directions.empty()) {
    t.vertex_normal = detail::bakeDirections(base, 0);
  } else {
    if (directions.size() != nv)
      throw Error(fmt::format("{} base directions for {} base vertices", directions.size(), nv));
    t.vertex_normal.resize(nv);
    for (size_t v = 0; v < nv; ++v) t.vertex_normal[v] = normalizeOrZero(toDvec3(directions[v]));
  }
  for (size_t v = 0; v < nv; ++v) {
    if (glm::length(t.vertex_normal[v]) == 0)
      throw Error(fmt::format("base vertex {} has no normal (unused or folded)", v));
  }
  return t;
}

namespace {

/// Region growing with the disk invariant, for one or many charts at once.
class Grower {
 public:
  Grower(const BaseTopology& topo, const AtlasOptions& o)
      : topo_(topo),
        cos_max_(std::cos(o.chart_max_normal_deviation * std::numbers::pi / 180.0)),
        area_max_(o.chart_max_area_fraction * topo.total_area),
        elongation_(o.chart_max_elongation),
        face_chart_(topo.face.size(), -1),
        vertex_charts_(topo.position.size()) {
    centroid_.resize(topo.face.size());
    double steps = 0;
    size_t count = 0;
    for (size_t f = 0; f < topo.face.size(); ++f) {
      const auto& F = topo.face[f];
      centroid_[f] =
          (1.0 / 3.0) * (topo.position[F[0]] + topo.position[F[1]] + topo.position[F[2]]);
    }
    for (size_t f = 0; f < topo.face.size(); ++f)
      for (const int32_t nb : topo.adjacent[f])
        if (nb >= 0) {
          steps += glm::length(centroid_[size_t(nb)] - centroid_[f]);
          ++count;
        }
    slack_ = count ? 2.0 * steps / double(count) : 0.0;
  }

  const std::vector<int32_t>& faceChart() const { return face_chart_; }
  int chartCount() const { return int(axis_.size()); }

  /// Starts a chart at `seed` with cone axis `axis`; returns its id.
  int addSeed(uint32_t seed, glm::dvec3 axis) {
    const int c = int(axis_.size());
    axis_.push_back(axis);
    area_.push_back(0);
    assign(seed, c);
    pushNeighbours(seed, c, 0.0, 0.0);
    return c;
  }

  /// Grows every chart from the queue until no face can join.
  void grow() {
    while (!queue_.empty()) {
      const Item it = queue_.top();
      queue_.pop();
      if (face_chart_[it.face] >= 0) continue;
      if (!canJoin(it.face, it.chart, it.distance)) continue;
      assign(it.face, it.chart);
      pushNeighbours(it.face, it.chart, it.cost, it.distance);
    }
  }

  /// Faces of each chart.
  std::vector<std::vector<uint32_t>> charts() const {
    std::vector<std::vector<uint32_t>> out(axis_.size());
    for (size_t f = 0; f < face_chart_.size(); ++f)
      if (face_chart_[f] >= 0) out[size_t(face_chart_[f])].push_back(uint32_t(f));
    return out;
  }

 private:
  struct Item {
    double cost;      // priority: path length with a normal-deviation penalty
    double distance;  // path length from the seed (centroid to centroid)
    uint32_t face;
    int chart;
    bool operator<(const Item& o) const {  // min-heap on cost, ties by face then chart
      if (cost != o.cost) return cost > o.cost;
      if (face != o.face) return face > o.face;
      return chart > o.chart;
    }
  };

  bool touches(uint32_t v, int c) const {
    const auto& list = vertex_charts_[v];
    return std::find(list.begin(), list.end(), c) != list.end();
  }

  bool canJoin(uint32_t f, int c, double distance) const {
    if (glm::dot(topo_.face_normal[f], axis_[size_t(c)]) < cos_max_) return false;
    const double area = area_[size_t(c)] + topo_.face_area[f];
    if (area > area_max_) return false;
    // Compactness: the frontier stays within `elongation` radii of the disk of the chart's area.
    if (distance > elongation_ * std::sqrt(area / std::numbers::pi) + slack_) return false;
    int shared = 0, edge = -1;
    for (int k = 0; k < 3; ++k) {
      const int32_t nb = topo_.adjacent[f][size_t(k)];
      if (nb >= 0 && face_chart_[size_t(nb)] == c) {
        ++shared;
        edge = k;
      }
    }
    if (shared == 1) return !touches(topo_.face[f][size_t((edge + 2) % 3)], c);
    return shared == 2;
  }

  void assign(uint32_t f, int c) {
    face_chart_[f] = c;
    area_[size_t(c)] += topo_.face_area[f];
    for (const uint32_t v : topo_.face[f])
      if (!touches(v, c)) vertex_charts_[v].push_back(c);
  }

  void pushNeighbours(uint32_t f, int c, double cost, double distance) {
    for (int k = 0; k < 3; ++k) {
      const int32_t nb = topo_.adjacent[f][size_t(k)];
      if (nb < 0 || face_chart_[size_t(nb)] >= 0) continue;
      const double deviation = 1.0 - glm::dot(topo_.face_normal[size_t(nb)], axis_[size_t(c)]);
      const double step = glm::length(centroid_[size_t(nb)] - centroid_[f]);
      queue_.push({cost + step * (1.0 + 4.0 * deviation), distance + step, uint32_t(nb), c});
    }
  }

  const BaseTopology& topo_;
  double cos_max_, area_max_, elongation_, slack_ = 0;
  std::vector<glm::dvec3> centroid_;
  std::vector<int32_t> face_chart_;
  std::vector<std::vector<int32_t>> vertex_charts_;
  std::vector<glm::dvec3> axis_;
  std::vector<double> area_;
  std::priority_queue<Item> queue_;
};

/// Area-weighted mean normal of a chart's faces (unit; the first face's normal if it cancels).
glm::dvec3 meanNormal(const BaseTopology& topo, const std::vector<uint32_t>& faces) {
  glm::dvec3 n{};
  for (const uint32_t f : faces) n = n + topo.face_area[f] * topo.face_normal[f];
  const glm::dvec3 u = normalizeOrZero(n);
  return glm::length(u) > 0 ? u : topo.face_normal[faces.front()];
}

/// The innermost face of a chart: the largest centroid-path distance from the chart's border
/// (multi-source Dijkstra inside the chart), ties by face index.
uint32_t innermostFace(const BaseTopology& topo, const std::vector<uint32_t>& faces,
                       const std::vector<int32_t>& face_chart, int c) {
  std::unordered_map<uint32_t, double> dist;
  using Entry = std::pair<double, uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  auto centroid = [&](uint32_t f) {
    const auto& F = topo.face[f];
    return (1.0 / 3.0) * (topo.position[F[0]] + topo.position[F[1]] + topo.position[F[2]]);
  };
  for (const uint32_t f : faces) {
    bool border = false;
    for (int k = 0; k < 3; ++k) {
      const int32_t nb = topo.adjacent[f][size_t(k)];
      border = border || nb < 0 || face_chart[size_t(nb)] != c;
    }
    if (border) {
      dist[f] = 0;
      queue.push({0.0, f});
    }
  }
  while (!queue.empty()) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > dist[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t nb = topo.adjacent[f][size_t(k)];
      if (nb < 0 || face_chart[size_t(nb)] != c) continue;
      const double nd = d + glm::length(centroid(uint32_t(nb)) - centroid(f));
      auto it = dist.find(uint32_t(nb));
      if (it == dist.end() || nd < it->second) {
        dist[uint32_t(nb)] = nd;
        queue.push({nd, uint32_t(nb)});
      }
    }
  }
  uint32_t best = faces.front();
  double best_d = -1;
  for (const uint32_t f : faces) {
    const double d = dist.count(f) ? dist[f] : 0.0;
    if (d > best_d || (d == best_d && f < best)) {
      best_d = d;
      best = f;
    }
  }
  return best;
}

/// Seeds new charts at unassigned faces (in index order) until every face has a chart.
void coverRemaining(const BaseTopology& topo, Grower& grower) {
  for (size_t f = 0; f < topo.face.size(); ++f) {
    if (grower.faceChart()[f] >= 0) continue;
    grower.addSeed(uint32_t(f), topo.face_normal[f]);
    grower.grow();
  }
}

/// Boundary smoothing: an "ear" of chart A (a face with two edges on A's border, both against
/// the same chart B) would become a sliver between two consecutive boundary vertices on the
/// parameterization's circle (stretch ~10). Moving it to B removes an ear from A (its apex
/// touches no other face of A on a disk) and fills a notch of B (two shared edges), so both stay
/// disks. B's normal cone is relaxed by half for these moves; they repeat until none applies.
void removeEars(const BaseTopology& topo, const AtlasOptions& options,
                std::vector<std::vector<uint32_t>>& charts) {
  std::vector<int32_t> face_chart(topo.face.size(), -1);
  for (size_t c = 0; c < charts.size(); ++c)
    for (const uint32_t f : charts[c]) face_chart[f] = int32_t(c);
  std::vector<glm::dvec3> axis(charts.size());
  std::vector<size_t> size(charts.size());
  for (size_t c = 0; c < charts.size(); ++c) {
    axis[c] = meanNormal(topo, charts[c]);
    size[c] = charts[c].size();
  }
  const double cos_relaxed =
      std::cos(std::min(89.0, 1.5 * options.chart_max_normal_deviation) * std::numbers::pi / 180.0);
  for (int pass = 0; pass < 32; ++pass) {
    size_t moved = 0;
    for (size_t f = 0; f < topo.face.size(); ++f) {
      const int32_t a = face_chart[f];
      if (size[size_t(a)] <= 1) continue;
      int inside = 0, other = -1;
      bool same = true;
      for (int k = 0; k < 3; ++k) {
        const int32_t nb = topo.adjacent[f][size_t(k)];
        if (nb < 0) {
          same = false;
          continue;
        }
        const int32_t c = face_chart[size_t(nb)];
        if (c == a) {
          ++inside;
        } else if (other < 0) {
          other = c;
        } else if (other != c) {
          same = false;
        }
      }
      if (inside != 1 || !same || other < 0) continue;
      if (glm::dot(topo.face_normal[f], axis[size_t(other)]) < cos_relaxed) continue;
      face_chart[f] = other;
      --size[size_t(a)];
      ++size[size_t(other)];
      ++moved;
    }
    if (moved == 0) break;
  }
  for (auto& c : charts) c.clear();
  for (size_t f = 0; f < topo.face.size(); ++f)
    charts[size_t(face_chart[f])].push_back(uint32_t(f));
  charts.erase(
      std::remove_if(charts.begin(), charts.end(), [](const auto& c) { return c.empty(); }),
      charts.end());
}

/// Dissolves small charts (a tenth of the mean chart area, or at most two faces) into their
/// neighbours, face by face through the disk rule with a relaxed normal cone (75 degrees from
/// the receiving chart's mean normal). A chart is dissolved only when all its faces find a
/// home; otherwise it stays as it was. Tiny charts cost a full gutter ring each and may hold no
/// texel centre at all.
void mergeSmallCharts(const BaseTopology& topo, std::vector<std::vector<uint32_t>>& charts) {
  const size_t nc = charts.size();
  if (nc < 2) return;
  std::vector<int32_t> face_chart(topo.face.size(), -1);
  std::vector<double> area(nc, 0.0);
  std::vector<glm::dvec3> axis(nc);
  for (size_t c = 0; c < nc; ++c) {
    for (const uint32_t f : charts[c]) {
      face_chart[f] = int32_t(c);
      area[c] += topo.face_area[f];
    }
    axis[c] = meanNormal(topo, charts[c]);
  }
  // Faces of each chart around each vertex.
  std::vector<std::vector<std::pair<int32_t, int>>> around(topo.position.size());
  auto count = [&](uint32_t v, int32_t c) -> int& {
    for (auto& [chart, n] : around[v])
      if (chart == c) return n;
    around[v].push_back({c, 0});
    return around[v].back().second;
  };
  for (size_t f = 0; f < topo.face.size(); ++f)
    for (const uint32_t v : topo.face[f]) ++count(v, face_chart[f]);
  const double mean_area = topo.total_area / double(nc);
  const double cos_relaxed = std::cos(75.0 * std::numbers::pi / 180.0);
  std::vector<size_t> order(nc);
  for (size_t c = 0; c < nc; ++c) order[c] = c;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return area[a] < area[b]; });
  for (const size_t small : order) {
    if (charts[small].empty()) continue;
    if (area[small] >= 0.1 * mean_area && charts[small].size() > 2) break;
    std::vector<uint32_t> left = charts[small];
    std::vector<std::pair<uint32_t, int32_t>> moved;  // (face, to)
    bool progress = true;
    while (!left.empty() && progress) {
      progress = false;
      for (size_t i = 0; i < left.size();) {
        const uint32_t f = left[i];
        int32_t target = -1;
        for (int k = 0; k < 3 && target < 0; ++k) {
          const int32_t nb = topo.adjacent[f][size_t(k)];
          if (nb < 0) continue;
          const int32_t b = face_chart[size_t(nb)];
          if (b == int32_t(small) || charts[size_t(b)].empty()) continue;
          if (glm::dot(topo.face_normal[f], axis[size_t(b)]) < cos_relaxed) continue;
          int shared = 0, edge = -1;
          for (int q = 0; q < 3; ++q) {
            const int32_t n2 = topo.adjacent[f][size_t(q)];
            if (n2 >= 0 && face_chart[size_t(n2)] == b) {
              ++shared;
              edge = q;
            }
          }
          const bool ok =
              shared == 2 || (shared == 1 && count(topo.face[f][size_t((edge + 2) % 3)], b) == 0);
          if (ok) target = b;
        }
        if (target < 0) {
          ++i;
          continue;
        }
        for (const uint32_t v : topo.face[f]) {
          --count(v, int32_t(small));
          ++count(v, target);
        }
        face_chart[f] = target;
        moved.push_back({f, target});
        left[i] = left.back();
        left.pop_back();
        progress = true;
      }
    }
    if (!left.empty()) {  // roll back
      for (auto it = moved.rbegin(); it != moved.rend(); ++it) {
        for (const uint32_t v : topo.face[it->first]) {
          --count(v, it->second);
          ++count(v, int32_t(small));
        }
        face_chart[it->first] = int32_t(small);
      }
      continue;
    }
    for (const auto& [f, to] : moved) {
      charts[size_t(to)].push_back(f);
      area[size_t(to)] += topo.face_area[f];
    }
    charts[small].clear();
    area[small] = 0;
  }
  charts.erase(
      std::remove_if(charts.begin(), charts.end(), [](const auto& c) { return c.empty(); }),
      charts.end());
  for (auto& c : charts) std::sort(c.begin(), c.end());
}

}  // namespace

std::vector<std::vector<uint32_t>> segmentCharts(const BaseTopology& topo,
                                                 const AtlasOptions& options) {
  // Greedy pass: one chart at a time.
  std::vector<std::vector<uint32_t>> charts;
  {
    Grower grower(topo, options);
    coverRemaining(topo, grower);
    charts = grower.charts();
  }
  // Lloyd rounds: re-seed at the innermost face with the chart's mean normal as the cone axis,
  // regrow all charts together; keep the round if it does not add charts.
  constexpr int kRounds = 3;
  for (int round = 0; round < kRounds; ++round) {
    std::vector<int32_t> face_chart(topo.face.size(), -1);
    for (size_t c = 0; c < charts.size(); ++c)
      for (const uint32_t f : charts[c]) face_chart[f] = int32_t(c);
    Grower grower(topo, options);
    for (size_t c = 0; c < charts.size(); ++c) {
      const uint32_t seed = innermostFace(topo, charts[c], face_chart, int(c));
      glm::dvec3 axis = meanNormal(topo, charts[c]);
      if (glm::dot(axis, topo.face_normal[seed]) <
          std::cos(options.chart_max_normal_deviation * std::numbers::pi / 180.0))
        axis = topo.face_normal[seed];
      grower.addSeed(seed, axis);
    }
    grower.grow();
    coverRemaining(topo, grower);
    auto next = grower.charts();
    next.erase(std::remove_if(next.begin(), next.end(), [](const auto& c) { return c.empty(); }),
               next.end());
    if (next.size() > charts.size()) break;
    charts = std::move(next);
  }
  mergeSmallCharts(topo, charts);
  removeEars(topo, options, charts);
  return charts;
}

bool buildChartMesh(const BaseTopology& topo, Chart& chart) {
  chart.vertices.clear();
  chart.local_faces.clear();
  chart.boundary.clear();
  chart.area = 0;
  std::unordered_map<uint32_t, uint32_t> local;
  std::unordered_map<uint32_t, int> in_chart;  // base face -> 1
  for (const uint32_t f : chart.faces) in_chart[f] = 1;
  for (const uint32_t f : chart.faces) {
    std::array<uint32_t, 3> lf{};
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = topo.face[f][size_t(k)];
      auto [it, inserted] = local.emplace(v, uint32_t(chart.vertices.size()));
      if (inserted) chart.vertices.push_back(v);
      lf[size_t(k)] = it->second;
    }
    chart.local_faces.push_back(lf);
    chart.area += topo.face_area[f];
  }
  // Boundary half-edges (interior on their left, as the faces are counter-clockwise).
  const uint32_t none = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> next(chart.vertices.size(), none);
  size_t boundary_edges = 0;
  for (size_t i = 0; i < chart.faces.size(); ++i) {
    const uint32_t f = chart.faces[i];
    for (int k = 0; k < 3; ++k) {
      const int32_t nb = topo.adjacent[f][size_t(k)];
      if (nb >= 0 && in_chart.count(uint32_t(nb))) continue;
      const uint32_t a = chart.local_faces[i][size_t(k)],
                     b = chart.local_faces[i][size_t((k + 1) % 3)];
      if (next[a] != none) return false;  // pinched: two boundary edges leave a
      next[a] = b;
      ++boundary_edges;
    }
  }
  if (boundary_edges < 3) return false;
  uint32_t start = none;
  for (uint32_t v = 0; v < next.size(); ++v)
    if (next[v] != none) {
      start = v;
      break;
    }
  uint32_t v = start;
  do {
    chart.boundary.push_back(v);
    v = next[v];
    if (v == none || chart.boundary.size() > boundary_edges) return false;
  } while (v != start);
  if (chart.boundary.size() != boundary_edges) return false;  // more than one loop
  // Euler characteristic V - E + F = 1 with E = (3F + boundary) / 2.
  const int64_t F = int64_t(chart.faces.size());
  const int64_t E = (3 * F + int64_t(boundary_edges)) / 2;
  return int64_t(chart.vertices.size()) - E + F == 1;
}

}  // namespace windworn::atlas
