// Small double vectors for tests that check surfaces point by point, and the rest surface
// S = B - d0 N_B of a model bundle read back from its maps.
#pragma once

#include <cmath>
#include <cstddef>

#include "windworn/bundle.h"

namespace windworn::testing {

struct V3 {
  double x = 0, y = 0, z = 0;
};
inline V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator*(double s, V3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double len(V3 a) {
  return std::sqrt(dot(a, a));
}
inline V3 unit(V3 a) {
  return (1.0 / len(a)) * a;
}

/// Three channels of a planar image at texel `idx`, from channel c0.
inline V3 pixel(const PlanarImage& img, size_t idx, int c0 = 0) {
  return {img.plane(c0)[idx], img.plane(c0 + 1)[idx], img.plane(c0 + 2)[idx]};
}
/// S = B - d0 * N_B from the maps.
inline V3 surfaceAt(const ModelBundle& m, size_t idx) {
  return pixel(m.base_position, idx) -
         double(m.displacement.plane(0)[idx]) * pixel(m.base_normal, idx);
}

}  // namespace windworn::testing
