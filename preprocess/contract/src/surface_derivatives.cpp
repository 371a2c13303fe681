// The rest-surface derivative stencil (surface_derivatives.h).
#include "windworn/surface_derivatives.h"

namespace windworn {

SurfaceDerivatives surfaceDerivatives(const glm::dvec3* surface, int width, int x, int y) {
  auto at = [&](int dx, int dy) {
    return surface[size_t(y + dy) * size_t(width) + size_t(x + dx)];
  };
  const glm::dvec3 s0 = at(0, 0), sl = at(-1, 0), sr = at(1, 0), sd = at(0, -1), su = at(0, 1);
  SurfaceDerivatives d;
  d.su = 0.5 * (sr - sl);
  d.sv = 0.5 * (su - sd);
  d.suu = sr - 2.0 * s0 + sl;
  d.suv = 0.25 * (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1));
  d.svv = su - 2.0 * s0 + sd;
  return d;
}

void storeSurfaceDerivatives(PlanarImage& map, size_t idx, const SurfaceDerivatives& d) {
  const glm::dvec3* v[5] = {&d.su, &d.sv, &d.suu, &d.suv, &d.svv};
  for (int k = 0; k < 5; ++k)
    for (int c = 0; c < 3; ++c) map.plane(3 * k + c)[idx] = float((*v[k])[c]);
}

}  // namespace windworn
