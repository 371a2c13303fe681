// Vector helpers of the preprocess stages on top of GLM. The stages compute in double
// (glm::dvec3, glm::dvec2); TriMesh stores std::array<double, 3>, converted here. GLM's default
// constructors leave vectors uninitialized: write glm::dvec3{} (zero) where a sum starts.
#pragma once

#include <array>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace windworn {

inline glm::dvec3 toDvec3(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}
inline std::array<double, 3> toArray(const glm::dvec3& v) {
  return {v.x, v.y, v.z};
}

/// v / |v|, or zero when |v| = 0 (glm::normalize would give NaN).
inline glm::dvec3 normalizeOrZero(const glm::dvec3& v) {
  const double l = glm::length(v);
  return l > 0 ? (1.0 / l) * v : glm::dvec3{};
}

/// The z component of the cross product of two 2D vectors.
inline double cross2(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

}  // namespace windworn
