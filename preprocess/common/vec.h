// Vector helpers of the preprocess stages on top of GLM. The stages compute in double
// (glm::dvec3, glm::dvec2); TriMesh stores std::array<double, 3>, converted here. GLM's default
// constructors leave vectors uninitialized: write glm::dvec3{} (zero) where a sum starts.
#pragma once

#include <array>
#include <cmath>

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

/// The angle at corner a of triangle (a, b, c), radians.
inline double cornerAngle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 u = b - a, v = c - a;
  return std::atan2(glm::length(glm::cross(u, v)), glm::dot(u, v));
}

/// Barycentric coordinates (sum 1) of the projection of p onto the plane of triangle (a, b, c);
/// (1/3, 1/3, 1/3) for a degenerate triangle.
inline std::array<double, 3> barycentric(const glm::dvec3& p, const glm::dvec3& a,
                                         const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = glm::dot(v0, v0), d01 = glm::dot(v0, v1), d11 = glm::dot(v1, v1);
  const double d20 = glm::dot(v2, v0), d21 = glm::dot(v2, v1);
  const double den = d00 * d11 - d01 * d01;
  if (!(std::abs(den) > 0)) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1.0 - v - w, v, w};
}

/// The z component of the cross product of two 2D vectors.
inline double cross2(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

}  // namespace windworn
