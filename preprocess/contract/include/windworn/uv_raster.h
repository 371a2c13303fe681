// Rasterization of base-mesh triangles in the atlas: which texel centres a triangle's uvs cover,
// with their barycentric weights. One rasterizer for every stage that maps texels to base
// triangles: the export's chart labels, the simulation's texel projection, the renderer's texel
// owners and the tests' coverage checks.
//
// Coordinates are texel-index coordinates: texel (x, y) has its centre at atlas uv
// ((x + 0.5) / W, (y + 0.5) / H), so a uv maps to uv * size - 0.5 (uvToTexel).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace windworn {

/// The texel-index coordinate of atlas coordinate `uv` along an axis of `size` texels.
inline double uvToTexel(float uv, int size) {
  return double(uv) * size - 0.5;
}

/// Calls visit(x, y, b) for every texel centre (x, y) of a width x height atlas inside the
/// triangle with texel-index corners (tx[k], ty[k]), in row-major order; b = the barycentric
/// weights of the centre (b[k] >= -1e-9, summing to 1). Triangles with |twice the area| < 1e-12
/// texels are skipped. Either orientation.
template <class Visit>
void rasterizeTriangle(const double tx[3], const double ty[3], int width, int height,
                       Visit&& visit) {
  const double area = (tx[1] - tx[0]) * (ty[2] - ty[0]) - (tx[2] - tx[0]) * (ty[1] - ty[0]);
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::floor(std::min({tx[0], tx[1], tx[2]}))));
  const int x1 = std::min(width - 1, int(std::ceil(std::max({tx[0], tx[1], tx[2]}))));
  const int y0 = std::max(0, int(std::floor(std::min({ty[0], ty[1], ty[2]}))));
  const int y1 = std::min(height - 1, int(std::ceil(std::max({ty[0], ty[1], ty[2]}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double b1 = ((x - tx[0]) * (ty[2] - ty[0]) - (tx[2] - tx[0]) * (y - ty[0])) / area;
      const double b2 = ((tx[1] - tx[0]) * (y - ty[0]) - (x - tx[0]) * (ty[1] - ty[0])) / area;
      const double b0 = 1.0 - b1 - b2;
      constexpr double kEps = -1e-9;
      if (b0 < kEps || b1 < kEps || b2 < kEps) continue;
      const std::array<double, 3> b = {b0, b1, b2};
      visit(x, y, b);
    }
}

}  // namespace windworn
