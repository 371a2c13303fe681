// buildDisplacedModel (atlas.h): charts -> parameterization -> packing and seams -> bake ->
// thickness -> derivatives and metrics -> the model bundle, mirroring the parametric producer's
// maps.
//
// Bake: every valid texel's base point B (barycentric in its base triangle, double) and
// N_B = normalizeOrZero(interpolated vertex normals) cast the ray B - t N_B against the original
// (OriginalMesh, bake.cpp); d0 = t, the original's normal at the hit (corner normals
// averaged within the crease angle, interpolated), the hit face's material. Gutter texels cast
// from their unfolded base point on the neighbouring triangle, so the rest surface
// S = B - d0 N_B continues across the seam exactly; where that ray finds no hit, d0 is the
// partner taps' bilinear d0. Misses fall back to an outward hit (d0 = 0) or the closest point.
// S is kept in double for the surface derivatives (central differences per texel step).
// The original may carry hole fills (fillHoles): they are surface like the rest, and
// fill_texel_fraction says how many valid texels landed on one.
// Thickness: from S along -N_B to where that ray leaves the original (OriginalMesh::exitAlong),
// for valid and gutter texels; unknown where the ray escapes or first enters the solid.
// Metrics: ray_hit_fraction (valid texels with a front-facing inward hit, or a hit on either
// side of an open sheet), heightfield violations (grazing hits off rims; back-face hits on a
// closed original), atlas coverage, and the
// two-sided Hausdorff distance between the displaced surface sampled at the texels and the
// original, relative to the bbox diagonal.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "atlas/internal.h"
#include "common/thickness.h"
#include "mesh/mesh_topology.h"
#include "windworn/atlas.h"
#include "windworn/error.h"
#include "windworn/surface_derivatives.h"

namespace windworn {

using namespace atlas;

namespace {

using Clock = std::chrono::steady_clock;

void validateOptions(const AtlasOptions& o) {
  const std::string& s = o.source;
  auto range = [&](double v, double lo, double hi, const char* name, bool open_lo = false) {
    if (!std::isfinite(v) || v > hi || (open_lo ? v <= lo : v < lo))
      throw InputError(
          s, fmt::format("{} {} outside {}{}, {}]", name, v, open_lo ? "(" : "[", lo, hi));
  };
  if (o.resolution < 64 || o.resolution > 8192)
    throw InputError(s, fmt::format("resolution {} outside [64, 8192]", o.resolution));
  if (o.gutter < 2 || o.gutter > 64)
    throw InputError(s, fmt::format("gutter {} outside [2, 64]", o.gutter));
  range(o.chart_max_normal_deviation, 0, 89.9, "chart_max_normal_deviation", true);
  range(o.chart_max_area_fraction, 0, 1, "chart_max_area_fraction", true);
  range(o.chart_max_elongation, 1, 10, "chart_max_elongation");
  if (o.stretch_iterations < 0 || o.stretch_iterations > 1000)
    throw InputError(s,
                     fmt::format("stretch_iterations {} outside [0, 1000]", o.stretch_iterations));
  range(o.stretch_exponent, 0, 2, "stretch_exponent", true);
  range(o.grazing_angle, 0, 45, "grazing_angle");
  range(o.crease_angle, 0, 180, "crease_angle");
  range(o.displacement_margin, 0, 10, "displacement_margin");
  if (o.threads < 0 || o.threads > 256)
    throw InputError(s, fmt::format("threads {} outside [0, 256]", o.threads));
}

void validateOriginal(const TriMesh& m, const std::string& source) {
  if (m.faces.empty() || m.positions.empty()) throw InputError(source, "the mesh has no triangles");
  for (const auto& p : m.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(source, "the mesh has non-finite coordinates");
  for (const auto& f : m.faces)
    for (const uint32_t v : f)
      if (v >= m.positions.size()) throw InputError(source, "a face has a bad vertex index");
  if (!m.face_material.empty() && m.face_material.size() != m.faces.size())
    throw Error("original mesh: face_material size differs from the face count");
}

/// Per-corner normals of the original: angle-weighted face normals around the vertex, over the
/// faces within `crease` degrees of the corner's face.
std::vector<std::array<glm::dvec3, 3>> cornerNormals(const TriMesh& m, double crease) {
  const size_t nf = m.faces.size(), nv = m.positions.size();
  std::vector<glm::dvec3> fn(nf);
  std::vector<std::array<double, 3>> angle(nf);
  for (size_t f = 0; f < nf; ++f) {
    const auto& F = m.faces[f];
    glm::dvec3 p[3]{};
    for (int k = 0; k < 3; ++k) p[k] = toDvec3(m.positions[F[size_t(k)]]);
    fn[f] = normalizeOrZero(glm::cross(p[1] - p[0], p[2] - p[0]));
    for (int k = 0; k < 3; ++k)
      angle[f][size_t(k)] = cornerAngle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
  }
  std::vector<std::array<glm::dvec3, 3>> out(nf);
  if (crease <= 0) {
    for (size_t f = 0; f < nf; ++f) out[f] = {fn[f], fn[f], fn[f]};
    return out;
  }
  std::vector<uint32_t> offset(nv + 1, 0), list;
  for (const auto& F : m.faces)
    for (const uint32_t v : F) ++offset[v + 1];
  for (size_t v = 0; v < nv; ++v) offset[v + 1] += offset[v];
  list.resize(offset.back());
  std::vector<uint32_t> cursor(offset.begin(), offset.end() - 1);
  for (size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) list[cursor[m.faces[f][size_t(k)]]++] = uint32_t(3 * f + size_t(k));
  const double cos_crease = std::cos(crease * std::numbers::pi / 180.0);
  for (size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = m.faces[f][size_t(k)];
      glm::dvec3 n{};
      for (uint32_t i = offset[v]; i < offset[v + 1]; ++i) {
        const uint32_t g = list[i] / 3, corner = list[i] % 3;
        if (g != f && glm::dot(fn[g], fn[f]) < cos_crease) continue;
        n = n + angle[g][corner] * fn[g];
      }
      const glm::dvec3 u = normalizeOrZero(n);
      out[f][size_t(k)] = glm::length(u) > 0 ? u : fn[f];
    }
  return out;
}

/// Barycentric coordinates of the projection of p onto the triangle (a, b, c), clamped.
std::array<double, 3> pointBarycentric(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  std::array<double, 3> l = barycentric(p, a, b, c);
  for (double& x : l) x = std::max(x, 0.0);
  const double s = l[0] + l[1] + l[2];
  return {l[0] / s, l[1] / s, l[2] / s};
}

/// Distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
double pointTriangleDistance(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return glm::length(p - a);
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return glm::length(p - b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return glm::length(p - (a + (d1 / (d1 - d3)) * ab));
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return glm::length(p - c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return glm::length(p - (a + (d2 / (d2 - d6)) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return glm::length(p - (b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)));
  const double den = 1.0 / (va + vb + vc);
  const double v = vb * den, w = vc * den;
  return glm::length(p - (a + v * ab + w * ac));
}

/// Points of the displaced surface (valid texels) in a sorted uniform grid, for the
/// original -> displaced half of the Hausdorff distance.
class TexelGrid {
 public:
  TexelGrid(const std::vector<glm::dvec3>& points, const std::vector<uint32_t>& ids, double cell)
      : points_(points), cell_(cell) {
    glm::dvec3 lo{1e300, 1e300, 1e300};
    for (const uint32_t i : ids) {
      lo.x = std::min(lo.x, points[i].x);
      lo.y = std::min(lo.y, points[i].y);
      lo.z = std::min(lo.z, points[i].z);
    }
    origin_ = lo - glm::dvec3{cell, cell, cell};
    entries_.reserve(ids.size());
    for (const uint32_t i : ids) entries_.push_back({key(cellOf(points[i])), i});
    std::sort(entries_.begin(), entries_.end());
  }
  /// Nearest point id within `max_rings` cells (false when none).
  bool nearest(glm::dvec3 p, int max_rings, uint32_t& best, double& best_d) const {
    const std::array<int64_t, 3> c = cellOf(p);
    best_d = std::numeric_limits<double>::max();
    bool found = false;
    for (int r = 0; r <= max_rings; ++r) {
      for (int64_t dz = -r; dz <= r; ++dz)
        for (int64_t dy = -r; dy <= r; ++dy)
          for (int64_t dx = -r; dx <= r; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
            const uint64_t k = key({c[0] + dx, c[1] + dy, c[2] + dz});
            auto it =
                std::lower_bound(entries_.begin(), entries_.end(), std::make_pair(k, uint32_t(0)));
            for (; it != entries_.end() && it->first == k; ++it) {
              const double d = glm::length(points_[it->second] - p);
              if (d < best_d) {
                best_d = d;
                best = it->second;
                found = true;
              }
            }
          }
      if (found && best_d <= r * cell_) return true;
    }
    return found;
  }

 private:
  std::array<int64_t, 3> cellOf(glm::dvec3 p) const {
    return {int64_t(std::floor((p.x - origin_.x) / cell_)),
            int64_t(std::floor((p.y - origin_.y) / cell_)),
            int64_t(std::floor((p.z - origin_.z) / cell_))};
  }
  static uint64_t key(std::array<int64_t, 3> c) {
    auto part = [](int64_t v) { return uint64_t(v + (1 << 20)) & 0x1fffff; };
    return (part(c[0]) << 42) | (part(c[1]) << 21) | part(c[2]);
  }
  const std::vector<glm::dvec3>& points_;
  double cell_;
  glm::dvec3 origin_{};
  std::vector<std::pair<uint64_t, uint32_t>> entries_;
};

}  // namespace

ModelBundle buildDisplacedModel(const TriMesh& original, const TriMesh& base,
                                const AtlasOptions& options, PreprocessReport* report) {
  validateOptions(options);
  validateOriginal(original, options.source);
  const auto t_begin = Clock::now();
  auto stage_start = t_begin;
  std::vector<std::pair<std::string, double>> seconds;
  auto endStage = [&](const char* name, const std::string& detail) {
    const auto now = Clock::now();
    seconds.emplace_back(name, std::chrono::duration<double>(now - stage_start).count());
    stage_start = now;
    if (options.progress)
      std::fprintf(stderr, "windworn: %-13s %6.2f s  %s\n", name, seconds.back().second,
                   detail.c_str());
  };
  const int workers = options.threads;  // 0: all cores (or what tbb::global_control allows)
  const int W = options.resolution, H = options.resolution, g = options.gutter;
  const size_t texels = size_t(W) * H;

  glm::dvec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& f : original.faces)
    for (const uint32_t v : f) {
      const glm::dvec3 p = toDvec3(original.positions[v]);
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
  const double diagonal = glm::length(hi - lo);
  if (!(diagonal > 0)) throw InputError(options.source, "the mesh has zero extent");

  // Charts.
  BaseTopology topo = buildBaseTopology(base, options.base_directions);
  std::vector<Chart> charts;
  for (auto& faces : segmentCharts(topo, options)) {
    Chart c;
    c.faces = faces;
    if (buildChartMesh(topo, c)) {
      charts.push_back(std::move(c));
      continue;
    }
    for (const uint32_t f : faces) {  // not a disk (should not happen): one chart per face
      Chart single;
      single.faces = {f};
      WINDWORN_CHECK(buildChartMesh(topo, single));
      charts.push_back(std::move(single));
    }
  }
  std::vector<int32_t> face_chart(topo.face.size(), -1);
  std::vector<uint32_t> face_local(topo.face.size(), 0);
  for (size_t c = 0; c < charts.size(); ++c)
    for (size_t t = 0; t < charts[c].faces.size(); ++t) {
      WINDWORN_CHECK(face_chart[charts[c].faces[t]] < 0);
      face_chart[charts[c].faces[t]] = int32_t(c);
      face_local[charts[c].faces[t]] = uint32_t(t);
    }
  for (const int32_t c : face_chart) WINDWORN_CHECK(c >= 0);
  endStage("charts", fmt::format("{} charts on {} base faces", charts.size(), topo.face.size()));

  // Parameterization.
  parallelFor(
      int(charts.size()), [&](int c) { parameterizeChart(topo, charts[size_t(c)], options); }, 1,
      workers);
  double stretch_sum = 0, stretch_initial_sum = 0, stretch_max = 0;
  for (const Chart& c : charts) {
    if (!c.one_to_one)
      throw Error(fmt::format("chart of {} faces folded in the parameterization", c.faces.size()));
    stretch_sum += c.area * c.stretch * c.stretch;
    stretch_initial_sum += c.area * c.stretch_initial * c.stretch_initial;
    stretch_max = std::max(stretch_max, c.stretch_max);
  }
  const double stretch = std::sqrt(stretch_sum / topo.total_area);
  const double stretch_initial = std::sqrt(stretch_initial_sum / topo.total_area);
  endStage("parameterize", fmt::format("L2 stretch {:.4f} (mean-value {:.4f}), max {:.3f}", stretch,
                                       stretch_initial, stretch_max));

  // Packing and seams.
  const AtlasLayout layout = packAtlas(topo, charts, options, face_chart, workers);
  endStage("pack", fmt::format("{:.1f} texels per unit, {} seam entries{}", layout.density,
                               layout.seams.size(),
                               layout.margin > g ? " (packed twice: uv rounding)" : ""));

  // Bake.
  detail::OpenParts open = detail::openParts(original);
  const bool closed = !open.any;
  // Faces touching a rim (a boundary or non-manifold edge): the shell wraps around the rim, so
  // rays meet them at every angle there; grazing hits on them are inherent, not violations.
  std::vector<uint8_t> rim_face(original.faces.size(), 0);
  for (size_t f = 0; f < original.faces.size(); ++f)
    for (uint32_t v : original.faces[f]) rim_face[f] |= open.rim[v];
  const std::vector<uint8_t> rim_vertex = open.rim;
  // Faces turned over against their surroundings are seen from behind: a hit on their back is
  // the surface there, not a ray that entered the solid.
  std::vector<uint8_t> turned = detail::turnedOverFaces(original);
  const size_t turned_over = size_t(std::count(turned.begin(), turned.end(), uint8_t(1)));
  const OriginalMesh mesh(original, std::move(open.open), std::move(turned));
  const auto corner_normal = cornerNormals(original, options.crease_angle);
  const double sin_grazing = std::sin(options.grazing_angle * std::numbers::pi / 180.0);
  const double outward_limit = 0.01 * diagonal;

  // The model's maps, written by the bake as it goes; per texel it keeps S in double for the
  // derivatives, d0 for the gutter fallback, and what the ray found.
  ModelBundle m = allocateModel(W, H, g);
  m.valid = layout.valid;
  m.seams = layout.seams;
  auto put = [](PlanarImage& img, size_t idx, glm::dvec3 v, int c0 = 0) {
    img.plane(c0)[idx] = float(v.x);
    img.plane(c0 + 1)[idx] = float(v.y);
    img.plane(c0 + 2)[idx] = float(v.z);
  };
  struct Sample {
    double d = 0;
    OriginalMesh::Kind kind = OriginalMesh::Kind::kClosest;
    bool back = false, grazing = false, fill = false;
    bool rim = false;   // no hit, and the closest point lies on a rim of an open part
    uint32_t face = 0;  // the original face of the point found
  };
  std::vector<Sample> sample(texels);
  std::vector<glm::dvec3> surface(texels, glm::dvec3{});  // S = B - d0 N_B, in double
  auto bake = [&](size_t idx, const BasePoint& bp, bool closest_only = false) {
    const auto& F = topo.face[size_t(bp.face)];
    glm::dvec3 b{}, nb{};
    for (int k = 0; k < 3; ++k) {
      b = b + bp.bary[k] * topo.position[F[size_t(k)]];
      nb = nb + bp.bary[k] * topo.vertex_normal[F[size_t(k)]];
    }
    nb = normalizeOrZero(nb);
    Sample& s = sample[idx];
    const OriginalMesh::Query q =
        closest_only ? mesh.closestOnRay(b, nb) : mesh.castInward(b, nb, outward_limit);
    s.kind = q.kind;
    s.back = q.back_face;
    s.fill = !original.face_fill.empty() && original.face_fill[q.face];
    s.d = q.t;
    s.face = q.face;
    const auto& G = original.faces[q.face];
    const glm::dvec3 p0 = toDvec3(original.positions[G[0]]), p1 = toDvec3(original.positions[G[1]]),
                     p2 = toDvec3(original.positions[G[2]]);
    const auto l = pointBarycentric(q.point, p0, p1, p2);
    // Beside the rim of an open sheet the shell wraps around the sheet's edge: rays there pass
    // the edge by construction, and the closest point on the rim is the sheet's edge itself.
    // Only where the ray passes the rim closely (one over the middle of a hole is a miss).
    s.rim = false;
    const glm::dvec3 off = q.point - b;
    if (q.kind != OriginalMesh::Kind::kHit && rim_face[q.face] &&
        glm::length(off - glm::dot(off, nb) * nb) <= outward_limit)
      for (int k = 0; k < 3; ++k)
        if (l[size_t(k)] < 1e-9 && rim_vertex[G[size_t((k + 1) % 3)]] &&
            rim_vertex[G[size_t((k + 2) % 3)]])
          s.rim = true;
    const auto& cn = corner_normal[q.face];
    s.grazing = false;
    if (q.kind == OriginalMesh::Kind::kHit && !rim_face[q.face])
      s.grazing =
          std::abs(glm::dot(normalizeOrZero(glm::cross(p1 - p0, p2 - p0)), nb)) < sin_grazing;
    put(m.base_position, idx, b);
    put(m.base_normal, idx, nb);
    const glm::dvec3 n = normalizeOrZero(l[0] * cn[0] + l[1] * cn[1] + l[2] * cn[2]);
    put(m.original_normal, idx, q.flipped ? -1.0 * n : n);
    m.material[idx] = original.face_material.empty() ? 0 : original.face_material[q.face];
    return std::make_pair(b, nb);
  };
  const int rows_per_task = 4;
  struct BakeCounts {
    size_t valid = 0, hits = 0, violations = 0, outward = 0, closest = 0, back = 0, fill = 0,
           rim = 0;
    double max_d = 0;
  };
  std::vector<size_t> spikes;
  // Every texel from the current direction field: valid texels, spikes, then gutters.
  auto bakeAll = [&]() {
    spikes.clear();
    parallelFor((H + rows_per_task - 1) / rows_per_task,
                [&](int task) {
                  for (int y = task * rows_per_task; y < std::min(H, (task + 1) * rows_per_task);
                       ++y)
                    for (int x = 0; x < W; ++x) {
                      const size_t idx = size_t(y) * W + x;
                      if (!layout.valid[idx]) continue;
                      const auto [b, nb] = bake(idx, layout.valid_point[idx]);
                      Sample& s = sample[idx];
                      surface[idx] = b - s.d * nb;
                      m.displacement.plane(0)[idx] = float(s.d);
                    }
                },
                1, workers);
    // Spikes: a ray that ran through a gap to a far part of the model (the corpus armadillo had
    // 17 texels 2-75% of the diagonal deep, where the 99th percentile is 0.27%) leaves a needle
    // in the displaced surface and sets max_displacement. A valid texel deeper than the median of
    // its valid same-chart neighbours (at least three of the eight) by more than kSpike of the
    // diagonal takes the last resort of the bake instead: the point of its ray closest to the
    // mesh, which lies near the gap's entrance rather than across it.
    constexpr double kSpike = 0.02;
    constexpr int kSpikePasses = 3;  // a cluster of such texels goes from its rim inwards
    for (int pass = 0; pass < kSpikePasses; ++pass) {
      std::vector<size_t> found;
      for (int y = 1; y + 1 < H; ++y)
        for (int x = 1; x + 1 < W; ++x) {
          const size_t idx = size_t(y) * W + x;
          if (!layout.valid[idx] || sample[idx].kind != OriginalMesh::Kind::kHit) continue;
          double around[8];
          int count = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const size_t j = size_t(y + dy) * W + size_t(x + dx);
              if (j != idx && layout.valid[j] && layout.chart_of[j] == layout.chart_of[idx])
                around[count++] = sample[j].d;
            }
          if (count < 3) continue;
          std::nth_element(around, around + count / 2, around + count);
          if (sample[idx].d > around[count / 2] + kSpike * diagonal) found.push_back(idx);
        }
      if (found.empty()) break;
      for (const size_t idx : found) {
        const auto [b, nb] = bake(idx, layout.valid_point[idx], true);
        Sample& s = sample[idx];
        surface[idx] = b - s.d * nb;
        m.displacement.plane(0)[idx] = float(s.d);
      }
      spikes.insert(spikes.end(), found.begin(), found.end());
    }
    parallelFor(
        int(layout.gutters.size()),
        [&](int k) {
          const GutterTexel& gt = layout.gutters[size_t(k)];
          const auto [b, nb] = bake(gt.texel, gt.point);
          Sample& s = sample[gt.texel];
          if (s.kind != OriginalMesh::Kind::kHit) {  // continue the partner's d0 instead
            const SeamEntry& e = layout.seams[size_t(k)];
            double d = 0;
            for (int t = 0; t < 4; ++t) d += double(e.weight[t]) * sample[e.src[t]].d;
            s.d = d;
          }
          surface[gt.texel] = b - s.d * nb;
          m.displacement.plane(0)[gt.texel] = float(s.d);
        },
        1, workers);
    BakeCounts n;
    for (size_t idx = 0; idx < texels; ++idx) {
      if (layout.chart_of[idx] < 0) continue;
      const Sample& s = sample[idx];
      n.max_d = std::max(n.max_d, s.d);
      if (!layout.valid[idx]) continue;
      ++n.valid;
      n.hits += s.kind == OriginalMesh::Kind::kHit;
      n.rim += s.rim;
      n.outward += s.kind == OriginalMesh::Kind::kOutward;
      n.closest += s.kind == OriginalMesh::Kind::kClosest;
      n.back += s.back;
      n.fill += s.fill;
      n.violations += s.grazing || (s.back && closed);
    }
    return n;
  };
  BakeCounts counts = bakeAll();
  // Direction repair (docs/design.md, bake): a grazing hit is an original point whose normal is
  // perpendicular to N_B, what the base must not have (a wall parallel to the rays beside a
  // sharp edge of a CAD model). The base vertices of each such texel's face turn their N_B
  // towards the hit face's normal and every texel is baked again; kept while the violations
  // fall and the hits stay (within 1e-4 of the texels).
  constexpr int kDirectionRepairRounds = 4;
  constexpr double kRepairTurnDeg = 10.0;     // per round
  constexpr double kRepairMaxTurnDeg = 30.0;  // from the field the atlas was given
  size_t repaired_vertices = 0;
  int repair_rounds = 0;
  if (counts.violations > 0) {
    const double tilt = std::tan(kRepairTurnDeg * std::numbers::pi / 180.0);
    const double cos_limit = std::cos(kRepairMaxTurnDeg * std::numbers::pi / 180.0);
    const std::vector<glm::dvec3> initial = topo.vertex_normal;
    for (int round = 0; round < kDirectionRepairRounds; ++round) {
      std::vector<glm::dvec3> push(topo.position.size(), glm::dvec3{});
      for (size_t idx = 0; idx < texels; ++idx) {
        if (!layout.valid[idx] || !sample[idx].grazing) continue;
        const glm::dvec3 nf = normalizeOrZero(detail::faceCross(original, sample[idx].face));
        const glm::dvec3 nb{m.base_normal.plane(0)[idx], m.base_normal.plane(1)[idx],
                            m.base_normal.plane(2)[idx]};  // as the last pass baked it
        const auto& F = topo.face[size_t(layout.valid_point[idx].face)];
        const double side = glm::dot(nf, nb) < 0 ? -1.0 : 1.0;  // towards the face's hit side
        for (int k = 0; k < 3; ++k) push[F[size_t(k)]] = push[F[size_t(k)]] + side * nf;
      }
      const std::vector<glm::dvec3> previous = topo.vertex_normal;
      size_t moved = 0;
      for (size_t v = 0; v < push.size(); ++v) {
        const glm::dvec3 u = normalizeOrZero(push[v]);
        if (glm::length(u) == 0) continue;
        const glm::dvec3 rotated = normalizeOrZero(topo.vertex_normal[v] + tilt * u);
        if (glm::dot(rotated, initial[v]) < cos_limit) continue;
        topo.vertex_normal[v] = rotated;
        ++moved;
      }
      if (moved == 0) break;
      const BakeCounts next = bakeAll();
      // Turned rays may pass a few texels beside the input (then read from the closest point):
      // a round may cost at most 1e-4 of the valid texels' hits.
      if (next.violations < counts.violations &&
          next.hits + next.rim + next.valid / 10000 >= counts.hits + counts.rim) {
        counts = next;
        repaired_vertices += moved;
        ++repair_rounds;
        if (counts.violations == 0) break;
        continue;
      }
      topo.vertex_normal = previous;  // worse: back to the last field, baked again
      counts = bakeAll();
      break;
    }
  }
  const size_t valid_count = counts.valid, hits = counts.hits, violations = counts.violations,
               outward = counts.outward, closest = counts.closest, back = counts.back,
               fill = counts.fill, rim = counts.rim;
  const double max_d = counts.max_d;
  m.max_displacement = float(max_d + options.displacement_margin * diagonal);
  // Rim texels count as hits: their value, the sheet's edge, is exact (docs/design.md, bake).
  const double hit_fraction = valid_count ? double(hits + rim) / double(valid_count) : 0.0;
  const double fill_fraction = valid_count ? double(fill) / double(valid_count) : 0.0;
  endStage(
      "bake",
      fmt::format(
          "{} valid texels, hit fraction {:.5f}{}, {} violations, {} spikes{}{}", valid_count,
          hit_fraction, rim ? fmt::format(" ({} beside open rims)", rim) : std::string(),
          violations, spikes.size(),
          repair_rounds
              ? fmt::format(", N_B of {} base vertices turned off "
                            "grazing hits ({} round{})",
                            repaired_vertices, repair_rounds, repair_rounds > 1 ? "s" : "")
              : std::string(),
          turned_over ? fmt::format(", {} input faces turned over (seen from behind)", turned_over)
                      : std::string()));

  // Thickness (docs/bundles.md, thickness.exr): every texel with surface data casts from S
  // along -N_B (the stored base normal) to where the ray leaves the original. A ray whose first
  // crossing enters the solid started outside it (S off the original, the back of an open
  // sheet) and one that escapes found no exit: both stay kUnknownThickness.
  const double thickness_epsilon = kThicknessEpsilonRel * diagonal;
  std::vector<uint8_t> crossing(texels, uint8_t(OriginalMesh::Crossing::kEscape));
  parallelFor((H + rows_per_task - 1) / rows_per_task,
              [&](int task) {
                for (int y = task * rows_per_task; y < std::min(H, (task + 1) * rows_per_task); ++y)
                  for (int x = 0; x < W; ++x) {
                    const size_t idx = size_t(y) * W + x;
                    if (layout.chart_of[idx] < 0) continue;
                    const glm::dvec3 nb =
                        normalizeOrZero({m.base_normal.plane(0)[idx], m.base_normal.plane(1)[idx],
                                         m.base_normal.plane(2)[idx]});
                    if (glm::length(nb) == 0) continue;
                    const OriginalMesh::Thickness e =
                        mesh.exitAlong(surface[idx], -1.0 * nb, thickness_epsilon);
                    crossing[idx] = uint8_t(e.crossing);
                    if (e.crossing == OriginalMesh::Crossing::kExit)
                      m.thickness.plane(0)[idx] = float(e.t);
                  }
              },
              1, workers);
  size_t escaped = 0, entered = 0;
  for (size_t idx = 0; idx < texels; ++idx) {
    if (!layout.valid[idx]) continue;
    escaped += crossing[idx] == uint8_t(OriginalMesh::Crossing::kEscape);
    entered += crossing[idx] == uint8_t(OriginalMesh::Crossing::kEntry);
  }
  nlohmann::json thickness = thicknessSummary(m.thickness, layout.valid, diagonal);
  thickness["escaped"] = escaped;
  thickness["entered"] = entered;
  endStage("thickness",
           fmt::format("unknown fraction {:.5f} ({} escaped, {} entered), median {:.4f} of the "
                       "diagonal",
                       thickness["unknown_fraction"].get<double>(), escaped, entered,
                       thickness.value("median_rel", 0.0)));

  // Surface derivatives: central differences of S in double at valid texels; every neighbour
  // is a valid or gutter texel of the same chart.
  std::vector<uint32_t> inverted(size_t(H), 0);
  parallelFor(
      H,
      [&](int y) {
        for (int x = 0; x < W; ++x) {
          const size_t idx = size_t(y) * W + x;
          const int32_t c = layout.chart_of[idx];
          if (c < 0 || !layout.valid[idx]) continue;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              WINDWORN_CHECK(layout.chart_of[size_t(y + dy) * W + (x + dx)] == c);
          const SurfaceDerivatives d = surfaceDerivatives(surface.data(), W, x, y);
          storeSurfaceDerivatives(m.surface_derivatives, idx, d);
          const glm::dvec3 nb{m.base_normal.plane(0)[idx], m.base_normal.plane(1)[idx],
                              m.base_normal.plane(2)[idx]};
          if (glm::dot(glm::cross(d.su, d.sv), nb) <= 0) ++inverted[size_t(y)];
        }
      },
      1, workers);

  // Hausdorff distance, both ways, between the displaced surface at the texels (from the
  // stored float maps) and the original.
  std::vector<glm::dvec3> displaced(texels);
  std::vector<uint32_t> valid_ids;
  for (size_t idx = 0; idx < texels; ++idx) {
    if (layout.chart_of[idx] < 0) continue;
    const glm::dvec3 b{m.base_position.plane(0)[idx], m.base_position.plane(1)[idx],
                       m.base_position.plane(2)[idx]};
    const glm::dvec3 n{m.base_normal.plane(0)[idx], m.base_normal.plane(1)[idx],
                       m.base_normal.plane(2)[idx]};
    displaced[idx] = b - double(m.displacement.plane(0)[idx]) * n;
    if (layout.valid[idx]) valid_ids.push_back(uint32_t(idx));
  }
  std::vector<double> forward(valid_ids.size(), 0.0);
  parallelFor(
      int(valid_ids.size() + 1023) / 1024,
      [&](int task) {
        const size_t end = std::min(valid_ids.size(), size_t(task + 1) * 1024);
        for (size_t i = size_t(task) * 1024; i < end; ++i) {
          const uint32_t idx = valid_ids[i];
          // A hit's S lies on the original: the distance is at most the float rounding.
          forward[i] = sample[idx].kind == OriginalMesh::Kind::kHit
                           ? glm::length(displaced[idx] - surface[idx])
                           : mesh.distance(displaced[idx]);
        }
      },
      1, workers);
  double hausdorff_forward = 0;
  for (const double d : forward) hausdorff_forward = std::max(hausdorff_forward, d);

  // Original -> displaced: every vertex and face centroid of the original, against the texel
  // quads (two triangles each, corners of one chart) around the nearest valid texel.
  std::vector<glm::dvec3> probes;
  probes.reserve(original.positions.size() + original.faces.size());
  {
    std::vector<uint8_t> used(original.positions.size(), 0);
    for (const auto& F : original.faces) {
      glm::dvec3 c{};
      for (const uint32_t v : F) {
        c = c + (1.0 / 3.0) * toDvec3(original.positions[v]);
        if (!used[v]) probes.push_back(toDvec3(original.positions[v]));
        used[v] = 1;
      }
      probes.push_back(c);
    }
  }
  const double cell = 2.0 / layout.density;
  constexpr int kMaxRings = 32;
  const TexelGrid grid(displaced, valid_ids, cell);
  std::vector<double> backward(probes.size(), 0.0);
  parallelFor(
      int(probes.size() + 1023) / 1024,
      [&](int task) {
        const size_t end = std::min(probes.size(), size_t(task + 1) * 1024);
        for (size_t i = size_t(task) * 1024; i < end; ++i) {
          const glm::dvec3 p = probes[i];
          uint32_t near = 0;
          double d = 0;
          if (!grid.nearest(p, kMaxRings, near, d)) {
            backward[i] = kMaxRings * cell;
            continue;
          }
          const int x = int(near % uint32_t(W)), y = int(near / uint32_t(W));
          const int32_t c = layout.chart_of[near];
          auto has = [&](int xx, int yy) {
            return xx >= 0 && yy >= 0 && xx < W && yy < H &&
                   layout.chart_of[size_t(yy) * W + xx] == c;
          };
          for (int qy = y - 1; qy <= y; ++qy)
            for (int qx = x - 1; qx <= x; ++qx) {
              if (!has(qx, qy) || !has(qx + 1, qy) || !has(qx, qy + 1) || !has(qx + 1, qy + 1))
                continue;
              const glm::dvec3 p00 = displaced[size_t(qy) * W + qx],
                               p10 = displaced[size_t(qy) * W + qx + 1],
                               p01 = displaced[size_t(qy + 1) * W + qx],
                               p11 = displaced[size_t(qy + 1) * W + qx + 1];
              d = std::min({d, pointTriangleDistance(p, p00, p10, p11),
                            pointTriangleDistance(p, p00, p11, p01)});
            }
          backward[i] = d;
        }
      },
      1, workers);
  double hausdorff_backward = 0;
  for (const double d : backward) hausdorff_backward = std::max(hausdorff_backward, d);
  const double hausdorff_rel = std::max(hausdorff_forward, hausdorff_backward) / diagonal;
  size_t inverted_texels = 0;
  for (const uint32_t r : inverted) inverted_texels += r;
  endStage("metrics",
           fmt::format("Hausdorff {:.2e} of the diagonal (displaced->original "
                       "{:.2e}, original->displaced {:.2e})",
                       hausdorff_rel, hausdorff_forward / diagonal, hausdorff_backward / diagonal));

  // Base mesh with the atlas uvs.
  BaseMesh& bm = m.base_mesh;
  bm.positions.reserve(topo.position.size());
  bm.normals.reserve(topo.position.size());
  for (size_t v = 0; v < topo.position.size(); ++v) {
    const glm::dvec3 p = topo.position[v], n = topo.vertex_normal[v];
    bm.positions.push_back({float(p.x), float(p.y), float(p.z)});
    bm.normals.push_back({float(n.x), float(n.y), float(n.z)});
  }
  bm.uvs = layout.uvs;
  for (size_t f = 0; f < topo.face.size(); ++f) {
    const int32_t c = face_chart[f];
    const auto& lf = charts[size_t(c)].local_faces[face_local[f]];
    const uint32_t o = layout.uv_offset[size_t(c)];
    bm.position_indices.push_back(topo.face[f]);
    bm.uv_indices.push_back({o + lf[0], o + lf[1], o + lf[2]});
  }

  const double total = std::chrono::duration<double>(Clock::now() - t_begin).count();
  const double coverage = double(valid_count) / double(texels);
  nlohmann::json& j = m.manifest;
  j["format"] = "windworn-model";
  j["source"] = options.source;
  j["units"] = "model";
  j["bbox"] = {{"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}};
  j["atlas"] = {{"width", W}, {"height", H}, {"gutter", g}};
  j["charts"] = charts.size();
  j["base_faces"] = topo.face.size();
  j["base_vertices"] = topo.position.size();
  j["max_displacement"] = m.max_displacement;
  j["quality"] = {
      {"hausdorff_rel", hausdorff_rel},
      {"hausdorff_displaced_to_original_rel", hausdorff_forward / diagonal},
      {"hausdorff_original_to_displaced_rel", hausdorff_backward / diagonal},
      {"ray_hit_fraction", hit_fraction},
      {"rim_texels", rim},
      {"turned_over_faces", turned_over},
      {"direction_repair", {{"rounds", repair_rounds}, {"vertices", repaired_vertices}}},
      {"atlas_coverage", coverage},
      {"heightfield_violations", violations},
      {"despiked_texels", spikes.size()},
      {"base_faces", topo.face.size()},
      {"charts", charts.size()},
      {"texel_density", layout.density},
      {"stretch_l2", stretch},
      {"stretch_l2_mean_value", stretch_initial},
      {"stretch_max", stretch_max},
      {"seam_entries", layout.seams.size()},
      {"seam_walk_failures", layout.failed_walks},
      {"seam_clamped", layout.clamped_seams},
      {"misses", {{"outward", outward}, {"closest_point", closest}, {"back_face", back}}},
      {"inverted_texels", inverted_texels},
      {"fill_texel_fraction", fill_fraction},
      {"thickness", thickness},
      {"original_closed", closed}};
  nlohmann::json sec = nlohmann::json::object();
  for (const auto& [name, s] : seconds) sec[name] = s;
  sec["atlas_total"] = total;
  sec["total"] = total;
  j["seconds"] = sec;
  j["preprocess"] = {{"resolution", W},
                     {"gutter", g},
                     {"atlas",
                      {{"chart_max_normal_deviation", options.chart_max_normal_deviation},
                       {"chart_max_area_fraction", options.chart_max_area_fraction},
                       {"chart_max_elongation", options.chart_max_elongation},
                       {"stretch_iterations", options.stretch_iterations},
                       {"stretch_exponent", options.stretch_exponent},
                       {"grazing_angle", options.grazing_angle},
                       {"crease_angle", options.crease_angle},
                       {"displacement_margin", options.displacement_margin}}}};

  if (report) {
    report->hausdorff_rel = hausdorff_rel;
    report->ray_hit_fraction = hit_fraction;
    report->atlas_coverage = coverage;
    report->fill_texel_fraction = fill_fraction;
    report->heightfield_violations = violations;
    report->charts = charts.size();
    report->base_faces = topo.face.size();
    for (const auto& s : seconds) report->seconds.push_back(s);
  }
  return m;
}

}  // namespace windworn
