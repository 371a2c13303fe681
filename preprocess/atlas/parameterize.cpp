// Per-chart parameterization (docs/design.md §2 step 4, seed §3.2.2): the stretch-minimizing map of
// Yoshizawa, Belyaev & Seidel ("A fast and simple stretch-minimizing mesh parameterization",
// SMI 2004), seeded with Floater's mean-value coordinates.
//
// Every interior vertex is the weighted mean of its neighbours, sum_j w_ij (u_i - u_j) = 0, with
// the boundary fixed. Two boundaries are tried and the lower L2 stretch (Sander et al. 2001)
// wins:
//  (1) the unit circle (chord-length spacing; the apex of an "ear" triangle is laid out beyond
//      its base chord instead). With positive weights and a convex boundary the map is
//      one-to-one (Tutte/Floater); mean-value weights w_ij = (tan(a_ij / 2) + tan(b_ij / 2)) /
//      |x_i - x_j| are positive for any triangle shape.
//  (2) the chart's orthogonal projection onto the plane of its mean normal, when every face
//      faces that normal (so the projection is locally one-to-one) and the projected boundary
//      is a simple polygon (so it is one-to-one). Mean-value weights computed in that plane
//      reproduce the projection exactly (linear precision), so it is the seed map.
// The reweighting w_ij <- w_ij / sigma(v_j)^eta, with sigma(v) the area-weighted L2 stretch of
// the triangles around v, keeps the weights positive; an iterate that folds anyway (possible
// with the non-convex boundary of (2), or numerically), or that does not lower the chart's L2
// stretch, is rejected and ends the iteration, so the result is always one-to-one.
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "atlas/internal.h"
#include "windworn/error.h"

namespace windworn::atlas {

namespace {

struct Stretch {
  double total = 0;  // normalized L2 stretch of the chart
  double max = 0;    // largest per-triangle normalized L2 stretch
  bool folded = false;
  std::vector<double> triangle2;  // per triangle: normalized L2 stretch squared
};

/// Sander's L2 stretch of the map uv -> 3D per triangle, normalized so that the uv area
/// equals the 3D area (1 = isometric, larger = undersampled).
Stretch measure(const BaseTopology& topo, const Chart& c, const std::vector<glm::dvec2>& uv) {
  Stretch s;
  const size_t nt = c.local_faces.size();
  s.triangle2.resize(nt);
  double area_uv = 0, area_3d = 0;
  std::vector<double> raw(nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& lf = c.local_faces[t];
    const glm::dvec2 p0 = uv[lf[0]], p1 = uv[lf[1]], p2 = uv[lf[2]];
    const double a2 = orient(p0, p1, p2);  // twice the uv area
    if (!(a2 > 0) || !std::isfinite(a2)) {
      s.folded = true;
      return s;
    }
    const glm::dvec3 q0 = topo.position[c.vertices[lf[0]]], q1 = topo.position[c.vertices[lf[1]]],
                     q2 = topo.position[c.vertices[lf[2]]];
    const glm::dvec3 ss =
        (1.0 / a2) * ((p1.y - p2.y) * q0 + (p2.y - p0.y) * q1 + (p0.y - p1.y) * q2);
    const glm::dvec3 st =
        (1.0 / a2) * ((p2.x - p1.x) * q0 + (p0.x - p2.x) * q1 + (p1.x - p0.x) * q2);
    raw[t] = 0.5 * (glm::dot(ss, ss) + glm::dot(st, st));
    area_uv += 0.5 * a2;
    area_3d += topo.face_area[c.faces[t]];
  }
  const double norm = area_uv / area_3d;
  double sum = 0;
  for (size_t t = 0; t < nt; ++t) {
    s.triangle2[t] = raw[t] * norm;
    sum += topo.face_area[c.faces[t]] * s.triangle2[t];
    s.max = std::max(s.max, std::sqrt(s.triangle2[t]));
  }
  s.total = std::sqrt(sum / area_3d);
  if (!std::isfinite(s.total)) s.folded = true;
  return s;
}

/// True when the interiors of the 2D triangles a and b overlap (separating axes; touching
/// counts as apart).
bool trianglesOverlap(const std::array<glm::dvec2, 3>& a, const std::array<glm::dvec2, 3>& b) {
  const std::array<glm::dvec2, 3>* t[2] = {&a, &b};
  for (int s = 0; s < 2; ++s)
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2 p = (*t[s])[size_t(k)], q = (*t[s])[size_t((k + 1) % 3)];
      const glm::dvec2 n{q.y - p.y, p.x - q.x};
      double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
      for (int u = 0; u < 2; ++u)
        for (const glm::dvec2 v : *t[u]) {
          lo[u] = std::min(lo[u], glm::dot(n, v));
          hi[u] = std::max(hi[u], glm::dot(n, v));
        }
      const double eps = 1e-12 * (std::abs(lo[0]) + std::abs(hi[0]) + 1.0);
      if (hi[0] <= lo[1] + eps || hi[1] <= lo[0] + eps) return false;
    }
  return true;
}

/// Places the boundary loop: on the unit circle by chord length, counter-clockwise, except the
/// apices of "ears" (faces whose only neighbour in the chart is across one edge: the apex
/// touches no other chart face). On the circle an ear would be a sliver between three
/// consecutive boundary vertices; instead its base (a, b) becomes a chord and the apex is laid
/// out beyond it with the triangle's own shape, at the chord's scale. The rest of the chart is
/// then bounded by a convex polygon (one-to-one), and each ear lies on the far side of its
/// chord, so it overlaps nothing of the body; ears sharing a base vertex or overlapping each
/// other are not used (their apices stay on the circle).
void placeBoundary(const BaseTopology& topo, const Chart& c, std::vector<glm::dvec2>& uv) {
  const size_t nb = c.boundary.size(), nv = c.vertices.size();
  auto pos = [&](uint32_t local) { return topo.position[c.vertices[local]]; };
  std::vector<int> face_count(nv, 0);
  for (const auto& lf : c.local_faces)
    for (const uint32_t v : lf) ++face_count[v];
  std::vector<uint8_t> ear(nb, 0), endpoint(nv, 0);
  size_t ears = 0;
  for (size_t k = 0; k < nb; ++k) {
    const uint32_t v = c.boundary[k], a = c.boundary[(k + nb - 1) % nb],
                   b = c.boundary[(k + 1) % nb];
    if (face_count[v] != 1 || endpoint[a] || endpoint[b] || nb - ears <= 4) continue;
    if (k > 0 && ear[k - 1]) continue;
    if (k + 1 == nb && ear[0]) continue;
    ear[k] = 1;
    endpoint[a] = endpoint[b] = 1;
    ++ears;
  }
  for (;;) {
    // The reduced loop on the circle.
    std::vector<size_t> loop;
    for (size_t k = 0; k < nb; ++k)
      if (!ear[k]) loop.push_back(k);
    const size_t n = loop.size();
    std::vector<double> cumulative(n + 1, 0.0);
    for (size_t i = 0; i < n; ++i)
      cumulative[i + 1] = cumulative[i] + glm::length(pos(c.boundary[loop[(i + 1) % n]]) -
                                                      pos(c.boundary[loop[i]]));
    for (size_t i = 0; i < n; ++i) {
      const double phi = 2.0 * std::numbers::pi * cumulative[i] / cumulative[n];
      uv[c.boundary[loop[i]]] = {std::cos(phi), std::sin(phi)};
    }
    // Ear apices beyond their chords.
    std::vector<std::pair<size_t, std::array<glm::dvec2, 3>>> placed;
    for (size_t k = 0; k < nb; ++k) {
      if (!ear[k]) continue;
      const uint32_t v = c.boundary[k], a = c.boundary[(k + nb - 1) % nb],
                     b = c.boundary[(k + 1) % nb];
      const glm::dvec3 A = pos(a), B = pos(b), P = pos(v);
      const glm::dvec3 e = normalizeOrZero(B - A);
      const double x = glm::dot(P - A, e), y = glm::length(P - A - x * e);
      const glm::dvec2 chord = uv[b] - uv[a];
      const double lc = std::sqrt(glm::dot(chord, chord));
      const double scale = lc / glm::length(B - A);
      const glm::dvec2 t = (1.0 / lc) * chord, out{t.y, -t.x};  // the loop is CCW: outside is right
      uv[v] = uv[a] + scale * (x * t + y * out);
      placed.push_back({k, {uv[a], uv[v], uv[b]}});
    }
    size_t drop = nb;
    for (size_t i = 0; i < placed.size() && drop == nb; ++i)
      for (size_t j = i + 1; j < placed.size(); ++j)
        if (trianglesOverlap(placed[i].second, placed[j].second)) {
          drop = placed[j].first;
          break;
        }
    if (drop == nb) return;
    ear[drop] = 0;
  }
}

/// One flattening of a chart: its uvs and quality.
struct Candidate {
  std::vector<glm::dvec2> uv;
  double initial = std::numeric_limits<double>::infinity();  // stretch of the mean-value map
  double stretch = std::numeric_limits<double>::infinity();
  double max = 0;
  int iterations = 0;
  bool ok = false;
};

/// Mean-value map with the boundary fixed at `uv` (boundary entries set), mean-value weights
/// computed on `geometry` (the 3D chart, or its planar projection: then the map reproduces the
/// projection exactly), followed by the Yoshizawa-Belyaev-Seidel reweighting.
Candidate meanValueAndStretch(const BaseTopology& topo, const Chart& c,
                              const std::vector<glm::dvec3>& geometry, std::vector<glm::dvec2> uv,
                              const AtlasOptions& options) {
  Candidate out;
  const size_t nv = c.vertices.size();
  std::vector<int> unknown(nv, -1);
  std::vector<uint8_t> on_boundary(nv, 0);
  for (const uint32_t v : c.boundary) on_boundary[v] = 1;
  int ni = 0;
  for (size_t v = 0; v < nv; ++v)
    if (!on_boundary[v]) unknown[v] = ni++;
  if (ni == 0) {
    const Stretch st = measure(topo, c, uv);
    out.ok = !st.folded;
    out.initial = out.stretch = st.total;
    out.max = st.max;
    out.uv = std::move(uv);
    return out;
  }
  // Mean-value weights of the interior vertices: per corner, tan(theta / 2) / |x_i - x_j|
  // towards both other corners.
  std::vector<std::unordered_map<uint32_t, double>> wmap(static_cast<size_t>(ni));
  for (const auto& lf : c.local_faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = lf[size_t(k)], j = lf[size_t((k + 1) % 3)], l = lf[size_t((k + 2) % 3)];
      if (unknown[i] < 0) continue;
      const glm::dvec3 xi = geometry[i], xj = geometry[j], xl = geometry[l];
      const double t = std::tan(0.5 * cornerAngle(xi, xj, xl));
      wmap[size_t(unknown[i])][j] += t / glm::length(xj - xi);
      wmap[size_t(unknown[i])][l] += t / glm::length(xl - xi);
    }
  struct Edge {
    uint32_t i, j;
  };
  std::vector<Edge> edges;
  std::vector<double> weight;
  for (size_t v = 0; v < nv; ++v) {
    if (unknown[v] < 0) continue;
    std::vector<std::pair<uint32_t, double>> row(wmap[size_t(unknown[v])].begin(),
                                                 wmap[size_t(unknown[v])].end());
    std::sort(row.begin(), row.end());
    for (const auto& [j, w] : row) {
      edges.push_back({uint32_t(v), j});
      weight.push_back(std::isfinite(w) ? std::max(w, 1e-300) : 1e300);
    }
  }

  Eigen::SparseMatrix<double> A(ni, ni);
  Eigen::SparseLU<Eigen::SparseMatrix<double>> solver;
  bool analyzed = false;
  auto solve = [&](const std::vector<double>& w, std::vector<glm::dvec2>& result) {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(edges.size() + size_t(ni));
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(ni, 2);
    std::vector<double> diagonal(size_t(ni), 0.0);
    for (size_t e = 0; e < edges.size(); ++e) diagonal[size_t(unknown[edges[e].i])] += w[e];
    for (size_t e = 0; e < edges.size(); ++e) {
      const int r = unknown[edges[e].i];
      const double we = w[e] / diagonal[size_t(r)];  // rows normalized to sum 1
      const int col = unknown[edges[e].j];
      if (col >= 0) {
        triplets.emplace_back(r, col, -we);
      } else {
        rhs(r, 0) += we * uv[edges[e].j].x;
        rhs(r, 1) += we * uv[edges[e].j].y;
      }
    }
    for (int r = 0; r < ni; ++r) triplets.emplace_back(r, r, 1.0);
    A.setFromTriplets(triplets.begin(), triplets.end());
    A.makeCompressed();
    if (!analyzed) {
      solver.analyzePattern(A);
      analyzed = true;
    }
    solver.factorize(A);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::MatrixXd x = solver.solve(rhs);
    if (solver.info() != Eigen::Success) return false;
    result = uv;
    for (size_t v = 0; v < nv; ++v)
      if (unknown[v] >= 0) result[v] = {x(unknown[v], 0), x(unknown[v], 1)};
    return true;
  };

  std::vector<glm::dvec2> current;
  if (!solve(weight, current)) return out;
  Stretch st = measure(topo, c, current);
  if (st.folded) return out;
  out.initial = st.total;
  const double eta = options.stretch_exponent;
  for (int it = 0; it < options.stretch_iterations; ++it) {
    // Vertex stretch: area-weighted RMS of the surrounding triangles' stretch.
    std::vector<double> num(nv, 0.0), den(nv, 0.0);
    for (size_t t = 0; t < c.local_faces.size(); ++t) {
      const double a = topo.face_area[c.faces[t]];
      for (const uint32_t v : c.local_faces[t]) {
        num[v] += a * st.triangle2[t];
        den[v] += a;
      }
    }
    std::vector<double> w2(weight.size());
    for (size_t e = 0; e < edges.size(); ++e) {
      const double sigma = std::sqrt(num[edges[e].j] / den[edges[e].j]);
      w2[e] = weight[e] / std::pow(std::max(sigma, 1e-12), eta);
    }
    std::vector<glm::dvec2> trial;
    if (!solve(w2, trial)) break;
    const Stretch s2 = measure(topo, c, trial);
    if (s2.folded || !(s2.total < st.total * (1.0 - 1e-5))) break;  // reject; stop
    weight = std::move(w2);
    current = std::move(trial);
    st = s2;
    ++out.iterations;
  }
  out.ok = true;
  out.stretch = st.total;
  out.max = st.max;
  out.uv = std::move(current);
  return out;
}

/// True when the closed polygon (points in loop order) has no two non-adjacent edges that
/// touch or cross.
bool simplePolygon(const std::vector<glm::dvec2>& p) {
  const size_t n = p.size();
  auto segmentsMeet = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 c, glm::dvec2 d) {
    const double d1 = orient(c, d, a), d2 = orient(c, d, b), d3 = orient(a, b, c),
                 d4 = orient(a, b, d);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
      return true;
    auto on = [](glm::dvec2 s, glm::dvec2 t, glm::dvec2 q) {
      return std::min(s.x, t.x) <= q.x && q.x <= std::max(s.x, t.x) && std::min(s.y, t.y) <= q.y &&
             q.y <= std::max(s.y, t.y);
    };
    return (d1 == 0 && on(c, d, a)) || (d2 == 0 && on(c, d, b)) || (d3 == 0 && on(a, b, c)) ||
           (d4 == 0 && on(a, b, d));
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segmentsMeet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return false;
    }
  return true;
}

}  // namespace

void parameterizeChart(const BaseTopology& topo, Chart& c, const AtlasOptions& options) {
  const size_t nv = c.vertices.size();
  std::vector<glm::dvec2> uv(nv);
  auto pos = [&](uint32_t local) { return topo.position[c.vertices[local]]; };
  std::vector<glm::dvec3> geometry(nv);
  for (size_t v = 0; v < nv; ++v) geometry[v] = pos(uint32_t(v));

  if (c.local_faces.size() == 1) {
    // One triangle: its isometric layout.
    const glm::dvec3 a = pos(0), b = pos(1), d = pos(2);
    const glm::dvec3 e = normalizeOrZero(b - a);
    const glm::dvec3 w = normalizeOrZero(glm::cross(topo.face_normal[c.faces[0]], e));
    uv[0] = {0, 0};
    uv[1] = {glm::length(b - a), 0};
    uv[2] = {glm::dot(d - a, e), glm::dot(d - a, w)};
    const Stretch s = measure(topo, c, uv);
    c.stretch_initial = c.stretch = s.total;
    c.stretch_max = s.max;
    c.iterations = 0;
    c.one_to_one = !s.folded;
  } else {
    // (1) Boundary on the unit circle (ears beyond their chords): one-to-one by Floater.
    std::vector<glm::dvec2> circle(nv);
    placeBoundary(topo, c, circle);
    Candidate best = meanValueAndStretch(topo, c, geometry, circle, options);
    // (2) The orthogonal projection onto the plane of the mean normal, when every face faces
    // that normal (the projection is then locally one-to-one) and the projected boundary is a
    // simple polygon (so it is one-to-one): planar mean-value weights reproduce it, then the
    // same reweighting with that boundary fixed, rejecting any folding iterate.
    glm::dvec3 axis{};
    for (const uint32_t f : c.faces) axis = axis + topo.face_area[f] * topo.face_normal[f];
    axis = normalizeOrZero(axis);
    double min_cos = 1;
    for (const uint32_t f : c.faces)
      min_cos = std::min(min_cos, glm::dot(topo.face_normal[f], axis));
    if (min_cos > 0.1) {
      const glm::dvec3 e1 =
          normalizeOrZero(std::abs(axis.x) < 0.9 ? glm::cross(axis, glm::dvec3{1, 0, 0})
                                                 : glm::cross(axis, glm::dvec3{0, 1, 0}));
      const glm::dvec3 e2 = glm::cross(axis, e1);
      std::vector<glm::dvec2> projected(nv);
      std::vector<glm::dvec3> planar(nv);
      for (size_t v = 0; v < nv; ++v) {
        projected[v] = {glm::dot(geometry[v], e1), glm::dot(geometry[v], e2)};
        planar[v] = {projected[v].x, projected[v].y, 0.0};
      }
      std::vector<glm::dvec2> loop;
      for (const uint32_t v : c.boundary) loop.push_back(projected[v]);
      if (simplePolygon(loop)) {
        Candidate p = meanValueAndStretch(topo, c, planar, projected, options);
        if (p.ok && (!best.ok || p.stretch < best.stretch)) best = std::move(p);
      }
    }
    c.one_to_one = best.ok;
    c.stretch_initial = best.initial;
    c.stretch = best.stretch;
    c.stretch_max = best.max;
    c.iterations = best.iterations;
    if (best.ok) uv = std::move(best.uv);
  }
  if (!c.one_to_one) return;
  // Normalize: uv area = 3D area.
  double area_uv = 0;
  for (const auto& lf : c.local_faces) area_uv += 0.5 * orient(uv[lf[0]], uv[lf[1]], uv[lf[2]]);
  const double scale = area_uv > 0 ? std::sqrt(c.area / area_uv) : 1.0;
  c.uv.resize(nv);
  for (size_t v = 0; v < nv; ++v) c.uv[v] = scale * uv[v];
}

}  // namespace windworn::atlas
