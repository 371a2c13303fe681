// Small models built inside tests: a flat square patch (clamped gutters) and a rigid rotation
// of any model (for the "rotate model and wind together" invariance).
#pragma once

#include <array>
#include <cmath>

#include "windworn/bundle.h"

namespace windworn::testing {

/// A flat patch in the plane z = 0 facing +z, `size` texels square including a gutter ring
/// whose seam entries copy the nearest valid texel (clamp to edge).
inline ModelBundle flatPatch(int size, double texel = 0.01, double d0 = 0.02) {
  ModelBundle m;
  m.width = m.height = size;
  m.gutter = 2;
  m.max_displacement = 0.5f;
  const size_t n = size_t(size) * size;
  m.base_position = PlanarImage(size, size, 3);
  m.base_normal = PlanarImage(size, size, 3);
  m.displacement = PlanarImage(size, size, 1, float(d0));
  m.original_normal = PlanarImage(size, size, 3);
  m.surface_derivatives = PlanarImage(size, size, 15);
  m.material.assign(n, 0);
  m.valid.assign(n, 0);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      m.base_position.at(0, x, y) = float(x * texel);
      m.base_position.at(1, x, y) = float(y * texel);
      m.base_position.at(2, x, y) = float(d0);
      m.base_normal.at(2, x, y) = 1.0f;
      m.original_normal.at(2, x, y) = 1.0f;
      m.surface_derivatives.at(0, x, y) = float(texel);  // S_u = (texel, 0, 0)
      m.surface_derivatives.at(4, x, y) = float(texel);  // S_v = (0, texel, 0)
      const bool inside = x >= 2 && y >= 2 && x < size - 2 && y < size - 2;
      m.valid[size_t(y) * size + x] = inside;
      if (!inside) {
        SeamEntry e;
        e.dst = uint32_t(y * size + x);
        const int cx = std::clamp(x, 2, size - 3), cy = std::clamp(y, 2, size - 3);
        e.src[0] = e.src[1] = e.src[2] = e.src[3] = uint32_t(cy * size + cx);
        e.weight[0] = 1.0f;
        m.seams.push_back(e);
      }
    }
  const double extent = size * texel;
  m.bbox = {{0.0, 0.0, 0.0}, {extent, extent, 0.0}};
  m.manifest = {{"format", "windworn-model"},
                {"source", "test:flat"},
                {"bbox", {{"min", {0.0, 0.0, 0.0}}, {"max", {extent, extent, 0.0}}}}};
  // Base mesh: a regular 8x8-quad grid over the whole atlas (uv (x + 0.5) / size <-> texel x).
  const int q = 8;
  for (int j = 0; j <= q; ++j)
    for (int i = 0; i <= q; ++i) {
      const float u = float(i) / float(q), v = float(j) / float(q);
      m.base_mesh.positions.push_back({float((double(u) * size - 0.5) * texel),
                                       float((double(v) * size - 0.5) * texel), float(d0)});
      m.base_mesh.normals.push_back({0, 0, 1});
      m.base_mesh.uvs.push_back({u, v});
    }
  for (int j = 0; j < q; ++j)
    for (int i = 0; i < q; ++i) {
      const uint32_t a = uint32_t(j * (q + 1) + i), b = a + 1, c = a + q + 1, d = c + 1;
      m.base_mesh.position_indices.push_back({a, b, d});
      m.base_mesh.position_indices.push_back({a, d, c});
      m.base_mesh.uv_indices.push_back({a, b, d});
      m.base_mesh.uv_indices.push_back({a, d, c});
    }
  return m;
}

using Mat3 = std::array<std::array<double, 3>, 3>;

/// Rotation by `angle` radians about the unit `axis` (Rodrigues).
inline Mat3 rotation(std::array<double, 3> axis, double angle) {
  const double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  for (double& a : axis) a /= len;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = axis[0], y = axis[1], z = axis[2];
  return {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
           {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
           {t * x * z - s * y, t * y * z + s * x, t * z * z + c}}};
}

inline std::array<double, 3> apply(const Mat3& r, const std::array<double, 3>& v) {
  return {r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
          r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
          r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2]};
}

/// Rotates every vector-valued map of `m` (3-channel groups) by `r`.
inline void rotateModel(ModelBundle& m, const Mat3& r) {
  auto rotate_groups = [&](PlanarImage& image) {
    for (int g = 0; g + 2 < image.channels; g += 3)
      for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
          const std::array<double, 3> v = {image.at(g, x, y), image.at(g + 1, x, y),
                                           image.at(g + 2, x, y)};
          const std::array<double, 3> w = apply(r, v);
          for (int k = 0; k < 3; ++k) image.at(g + k, x, y) = float(w[size_t(k)]);
        }
  };
  rotate_groups(m.base_position);
  rotate_groups(m.base_normal);
  rotate_groups(m.original_normal);
  rotate_groups(m.surface_derivatives);
}

}  // namespace windworn::testing
