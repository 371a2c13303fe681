// Triangle meshes built inside tests (no CGAL): the icosphere that atlas and erosion tests use
// as originals and, coarse and scaled, as bases.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "windworn/mesh_types.h"

namespace windworn::testing {

using P3 = std::array<double, 3>;

inline P3 normalizedP3(P3 a) {
  const double l = std::hypot(a[0], a[1], a[2]);
  return {a[0] / l, a[1] / l, a[2] / l};
}

/// Icosphere of `levels` subdivisions, radius `radius`, faces counter-clockwise from outside.
inline TriMesh icosphere(int levels, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<P3> p = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                       {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (P3& v : p) v = normalizedP3(v);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto middle = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      p.push_back(normalizedP3({p[a][0] + p[b][0], p[a][1] + p[b][1], p[a][2] + p[b][2]}));
      mid.emplace(key, uint32_t(p.size() - 1));
      return uint32_t(p.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& q : f) {
      const uint32_t ab = middle(q[0], q[1]), bc = middle(q[1], q[2]), ca = middle(q[2], q[0]);
      next.push_back({q[0], ab, ca});
      next.push_back({q[1], bc, ab});
      next.push_back({q[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriMesh m;
  for (const P3& v : p) m.positions.push_back({radius * v[0], radius * v[1], radius * v[2]});
  m.faces = f;
  for (auto& q : m.faces) {  // outward
    const P3 &a = m.positions[q[0]], &b = m.positions[q[1]], &c = m.positions[q[2]];
    const P3 u = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
             v = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const P3 n = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    if (n[0] * (a[0] + b[0] + c[0]) + n[1] * (a[1] + b[1] + c[1]) + n[2] * (a[2] + b[2] + c[2]) < 0)
      std::swap(q[1], q[2]);
  }
  return m;
}

}  // namespace windworn::testing
