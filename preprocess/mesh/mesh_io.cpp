// Cleaning of input meshes (docs/design.md §2 step 1) and loadMesh (read, then clean). Cleaning
// never normalizes silently: it merges exactly coincident vertices, triangulates polygons (ear
// clipping in the polygon's best-fit plane), drops degenerate and duplicate faces and unreferenced
// vertices, makes orientation consistent across manifold edges, and reports what it did in
// PreprocessReport.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <queue>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "mesh/mesh_readers.h"
#include "mesh/mesh_topology.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Cleaning.

/// Triangulates a simple polygon by ear clipping in its best-fit (Newell) plane. Falls back to a
/// fan when no ear is found (self-intersecting or degenerate polygons).
void triangulatePolygon(const std::vector<glm::dvec3>& pts, const std::vector<uint32_t>& poly,
                        std::vector<std::array<uint32_t, 3>>& out) {
  const size_t n = poly.size();
  if (n == 3) {
    out.push_back({poly[0], poly[1], poly[2]});
    return;
  }
  glm::dvec3 normal{0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3& a = pts[poly[i]];
    const glm::dvec3& b = pts[poly[(i + 1) % n]];
    normal[0] += (a[1] - b[1]) * (a[2] + b[2]);
    normal[1] += (a[2] - b[2]) * (a[0] + b[0]);
    normal[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  int drop = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(normal[size_t(k)]) > std::abs(normal[size_t(drop)])) drop = k;
  const int u = (drop + 1) % 3, v = (drop + 2) % 3;
  const double sign = normal[size_t(drop)] >= 0 ? 1.0 : -1.0;
  std::vector<std::array<double, 2>> p2(n);
  for (size_t i = 0; i < n; ++i) p2[i] = {pts[poly[i]][size_t(u)], pts[poly[i]][size_t(v)]};
  auto area2 = [&](size_t a, size_t b, size_t c) {
    return sign * ((p2[b][0] - p2[a][0]) * (p2[c][1] - p2[a][1]) -
                   (p2[b][1] - p2[a][1]) * (p2[c][0] - p2[a][0]));
  };
  std::vector<size_t> ring(n);
  for (size_t i = 0; i < n; ++i) ring[i] = i;
  size_t guard = 0;
  while (ring.size() > 3 && guard++ < n * n) {
    bool clipped = false;
    for (size_t i = 0; i < ring.size(); ++i) {
      const size_t a = ring[(i + ring.size() - 1) % ring.size()], b = ring[i],
                   c = ring[(i + 1) % ring.size()];
      if (area2(a, b, c) <= 0) continue;  // reflex or flat corner
      bool inside = false;
      for (size_t j : ring) {
        if (j == a || j == b || j == c) continue;
        if (area2(a, b, j) >= 0 && area2(b, c, j) >= 0 && area2(c, a, j) >= 0) {
          inside = true;
          break;
        }
      }
      if (inside) continue;
      out.push_back({poly[a], poly[b], poly[c]});
      ring.erase(ring.begin() + long(i));
      clipped = true;
      break;
    }
    if (!clipped) break;
  }
  if (ring.size() == 3) {
    out.push_back({poly[ring[0]], poly[ring[1]], poly[ring[2]]});
    return;
  }
  for (size_t i = 1; i + 1 < ring.size(); ++i)
    out.push_back({poly[ring[0]], poly[ring[i]], poly[ring[i + 1]]});
}

/// Makes face orientation consistent across manifold edges (breadth-first per component).
/// Returns the number of faces flipped.
size_t makeOrientationConsistent(TriMesh& m) {
  const std::vector<detail::EdgeUse> uses = detail::edgeUses(m);
  // Manifold-edge neighbours: for each face corner, the other face and whether it agrees.
  std::vector<std::array<int64_t, 3>> nbr(m.faces.size(), {-1, -1, -1});
  std::vector<std::array<uint8_t, 3>> same_dir(m.faces.size(), {0, 0, 0});
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2 && uses[i].face != uses[i + 1].face) {
      const auto& a = uses[i];
      const auto& b = uses[i + 1];
      nbr[a.face][a.corner] = b.face;
      nbr[b.face][b.corner] = a.face;
      same_dir[a.face][a.corner] = same_dir[b.face][b.corner] = a.forward == b.forward;
    }
    i = j;
  }
  std::vector<uint8_t> seen(m.faces.size(), 0), flip(m.faces.size(), 0);
  size_t flipped = 0;
  std::queue<uint32_t> q;
  for (uint32_t seed = 0; seed < m.faces.size(); ++seed) {
    if (seen[seed]) continue;
    seen[seed] = 1;
    q.push(seed);
    while (!q.empty()) {
      const uint32_t f = q.front();
      q.pop();
      for (int c = 0; c < 3; ++c) {
        const int64_t g = nbr[f][size_t(c)];
        if (g < 0 || seen[size_t(g)]) continue;
        seen[size_t(g)] = 1;
        // Consistent neighbours traverse the shared edge in opposite directions.
        flip[size_t(g)] = uint8_t(flip[f] ^ same_dir[f][size_t(c)]);
        q.push(uint32_t(g));
      }
    }
  }
  for (size_t f = 0; f < m.faces.size(); ++f)
    if (flip[f]) {
      std::swap(m.faces[f][1], m.faces[f][2]);
      ++flipped;
    }
  return flipped;
}

}  // namespace

double Bbox::diagonal() const {
  const double dx = max[0] - min[0], dy = max[1] - min[1], dz = max[2] - min[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Bbox boundingBox(const TriMesh& mesh) {
  Bbox b;
  if (mesh.positions.empty()) return b;
  b.min = b.max = mesh.positions[0];
  for (const auto& p : mesh.positions)
    for (int k = 0; k < 3; ++k) {
      b.min[size_t(k)] = std::min(b.min[size_t(k)], p[size_t(k)]);
      b.max[size_t(k)] = std::max(b.max[size_t(k)], p[size_t(k)]);
    }
  return b;
}

TriMesh cleanMesh(const std::vector<std::array<double, 3>>& points,
                  const std::vector<std::vector<uint32_t>>& polygons,
                  const std::vector<uint8_t>& polygon_material, const std::string& src,
                  PreprocessReport* report) {
  PreprocessReport local;
  PreprocessReport& r = report ? *report : local;
  r.input_vertices = points.size();
  r.input_faces = polygons.size();
  if (points.empty() && polygons.empty()) throw InputError(src, "no vertices and no faces");
  if (polygons.empty())
    throw InputError(src, fmt::format("{} vertices but no faces (a point cloud?): need a surface",
                                      points.size()));
  WINDWORN_CHECK(polygon_material.empty() || polygon_material.size() == polygons.size());
  for (size_t i = 0; i < points.size(); ++i)
    for (double c : points[i])
      if (!std::isfinite(c))
        throw InputError(src, fmt::format("vertex {}: non-finite coordinate (NaN/Inf)", i));
  for (size_t f = 0; f < polygons.size(); ++f)
    for (uint32_t v : polygons[f])
      if (v >= points.size())
        throw InputError(src, fmt::format("face {} references vertex {} (only {} vertices)", f, v,
                                          points.size()));

  // Merge exactly coincident vertices (-0 and +0 alike).
  std::vector<uint32_t> remap(points.size());
  std::vector<glm::dvec3> pts;
  pts.reserve(points.size());
  {
    struct Key {
      double x, y, z;
      bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct Hash {
      size_t operator()(const Key& k) const {
        auto h = [](double d) {
          uint64_t u;
          std::memcpy(&u, &d, 8);
          return u;
        };
        uint64_t x = h(k.x) * 0x9E3779B97F4A7C15ull;
        x ^= h(k.y) + 0x632BE59BD9B4E019ull + (x << 6) + (x >> 2);
        x ^= h(k.z) + 0x94D049BB133111EBull + (x << 6) + (x >> 2);
        return size_t(x);
      }
    };
    std::unordered_map<Key, uint32_t, Hash> index;
    index.reserve(points.size() * 2);
    for (size_t i = 0; i < points.size(); ++i) {
      const Key k{points[i][0] + 0.0, points[i][1] + 0.0, points[i][2] + 0.0};
      auto [it, fresh] = index.emplace(k, uint32_t(pts.size()));
      if (fresh) pts.push_back(toDvec3(points[i]));
      remap[i] = it->second;
    }
  }
  r.merged_vertices = points.size() - pts.size();

  // Triangulate; drop degenerate and duplicate triangles.
  TriMesh m;
  const bool with_material = !polygon_material.empty();
  std::vector<std::array<uint32_t, 3>> tris;
  size_t degenerate = 0, duplicates = 0, triangulated = 0;
  std::unordered_map<uint64_t, uint32_t> seen_tri;  // hash of sorted triple -> face
  std::vector<uint32_t> poly;
  for (size_t f = 0; f < polygons.size(); ++f) {
    poly.clear();
    for (uint32_t v : polygons[f]) {
      const uint32_t w = remap[v];
      if (poly.empty() || poly.back() != w) poly.push_back(w);
    }
    while (poly.size() > 1 && poly.front() == poly.back()) poly.pop_back();
    if (poly.size() < 3) {
      ++degenerate;
      continue;
    }
    tris.clear();
    triangulatePolygon(pts, poly, tris);
    if (polygons[f].size() > 3) ++triangulated;
    for (const auto& t : tris) {
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
        ++degenerate;
        continue;
      }
      const glm::dvec3 c = glm::cross(pts[t[1]] - pts[t[0]], pts[t[2]] - pts[t[0]]);
      double longest = 0;
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 e = pts[t[size_t((k + 1) % 3)]] - pts[t[size_t(k)]];
        longest = std::max(longest, glm::dot(e, e));
      }
      if (!(glm::length(c) > 1e-12 * longest)) {
        ++degenerate;
        continue;
      }
      std::array<uint32_t, 3> s = t;
      std::sort(s.begin(), s.end());
      const uint64_t key = (uint64_t(s[0]) * 0x9E3779B97F4A7C15ull) ^
                           (uint64_t(s[1]) * 0xC2B2AE3D27D4EB4Full) ^
                           (uint64_t(s[2]) * 0x165667B19E3779F9ull);
      auto it = seen_tri.find(key);
      if (it != seen_tri.end()) {
        std::array<uint32_t, 3> o = m.faces[it->second];
        std::sort(o.begin(), o.end());
        if (o == s) {
          ++duplicates;
          continue;
        }
      } else {
        seen_tri.emplace(key, uint32_t(m.faces.size()));
      }
      m.faces.push_back(t);
      if (with_material) m.face_material.push_back(polygon_material[f]);
    }
  }
  r.degenerate_faces = degenerate;
  r.duplicate_faces = duplicates;
  r.triangulated_polygons = triangulated;

  // Drop unreferenced vertices.
  std::vector<uint32_t> used(pts.size(), UINT32_MAX);
  for (auto& t : m.faces)
    for (auto& v : t) {
      if (used[v] == UINT32_MAX) {
        used[v] = uint32_t(m.positions.size());
        m.positions.push_back(toArray(pts[v]));
      }
      v = used[v];
    }
  r.unreferenced_vertices = pts.size() - m.positions.size();

  if (m.faces.empty())
    throw InputError(src, fmt::format("all {} faces are degenerate (zero area)", polygons.size()));
  if (m.faces.size() < 4)
    throw InputError(src, fmt::format("only {} non-degenerate face{}: cannot enclose a volume",
                                      m.faces.size(), m.faces.size() == 1 ? "" : "s"));

  // Zero volume: all vertices in one plane (relative to the bbox diagonal).
  const Bbox bb = boundingBox(m);
  const double diag = bb.diagonal();
  {
    glm::dvec3 c{0, 0, 0};
    for (const auto& p : m.positions) c = c + toDvec3(p);
    c = (1.0 / double(m.positions.size())) * c;
    // The plane through the centroid with the largest-area face's normal, refined by the
    // farthest point test in the other two directions: cheap and exact enough for "flat".
    double cov[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    for (const auto& p : m.positions) {
      const glm::dvec3 d = toDvec3(p) - c;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) cov[i][j] += d[size_t(i)] * d[size_t(j)];
    }
    // Smallest eigenvector by inverse power iteration on the (shifted) covariance.
    glm::dvec3 n{1, 1, 1};
    const double tr = cov[0][0] + cov[1][1] + cov[2][2] + 1e-300;
    double a[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[i][j] = (i == j ? tr : 0.0) - cov[i][j];
    for (int it = 0; it < 200; ++it) {
      glm::dvec3 nn{a[0][0] * n[0] + a[0][1] * n[1] + a[0][2] * n[2],
                    a[1][0] * n[0] + a[1][1] * n[1] + a[1][2] * n[2],
                    a[2][0] * n[0] + a[2][1] * n[1] + a[2][2] * n[2]};
      n = normalizeOrZero(nn);
    }
    double thickness = 0;
    for (const auto& p : m.positions)
      thickness = std::max(thickness, std::abs(glm::dot(toDvec3(p) - c, n)));
    if (!(diag > 0) || thickness <= 1e-9 * diag)
      throw InputError(src, "all vertices lie in one plane: the mesh encloses no volume");
  }

  r.flipped_faces = makeOrientationConsistent(m);
  const detail::EdgeCounts ec = detail::countEdges(detail::edgeUses(m));
  r.boundary_edges = ec.boundary;
  r.non_manifold_edges = ec.non_manifold;

  // A closed, consistently oriented mesh with zero volume (e.g. a flattened box).
  if (ec.boundary == 0 && ec.non_manifold == 0 && ec.inconsistent == 0) {
    double vol6 = 0;
    for (const auto& t : m.faces)
      vol6 += glm::dot(toDvec3(m.positions[t[0]]),
                       glm::cross(toDvec3(m.positions[t[1]]), toDvec3(m.positions[t[2]])));
    if (std::abs(vol6) / 6.0 <= 1e-9 * diag * diag * diag)
      throw InputError(src, "closed mesh with zero enclosed volume");
    if (vol6 < 0) {
      // Consistent but inside out: turn it outward (reported as flipped faces).
      for (auto& t : m.faces) std::swap(t[1], t[2]);
      r.flipped_faces = m.faces.size() - r.flipped_faces;
    }
  }
  return m;
}

TriMesh loadMesh(const fs::path& file, PreprocessReport* report) {
  const detail::MeshSoup s = detail::readMeshFile(file);
  TriMesh m = cleanMesh(s.points, s.polygons, s.material, file.string(), report);
  if (report) {
    report->material_names = s.material_names;
    report->input_notes = s.notes;
  }
  return m;
}

}  // namespace windworn
