// GLM double vectors for tests that check surfaces point by point, and the rest surface
// S = B - d0 N_B of a model bundle read back from its maps.
#pragma once

#include <cmath>
#include <cstddef>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "windworn/bundle.h"

namespace windworn::testing {

using V3 = glm::dvec3;
using glm::cross;
using glm::dot;
inline double len(V3 a) {
  return glm::length(a);
}
inline V3 unit(V3 a) {
  return glm::normalize(a);
}

/// Three channels of a planar image at texel `idx`, from channel c0.
inline V3 pixel(const PlanarImage& img, size_t idx, int c0 = 0) {
  return V3(img.plane(c0)[idx], img.plane(c0 + 1)[idx], img.plane(c0 + 2)[idx]);
}
/// S = B - d0 * N_B from the maps.
inline V3 surfaceAt(const ModelBundle& m, size_t idx) {
  return pixel(m.base_position, idx) -
         double(m.displacement.plane(0)[idx]) * pixel(m.base_normal, idx);
}

}  // namespace windworn::testing
