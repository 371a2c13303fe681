// The base-mesh builder shared by the parametric shapes (shape.h).
#include <utility>

#include <glm/geometric.hpp>

#include "shapes/shape.h"

namespace windworn::shapes {

uint32_t MeshBuilder::addPosition(glm::dvec3 p, glm::dvec3 n) {
  positions_.push_back(p);
  normals_.push_back(n);
  mesh_.positions.push_back({float(p.x), float(p.y), float(p.z)});
  mesh_.normals.push_back({float(n.x), float(n.y), float(n.z)});
  return uint32_t(positions_.size() - 1);
}

uint32_t MeshBuilder::addUv(std::array<float, 2> uv) {
  mesh_.uvs.push_back(uv);
  return uint32_t(mesh_.uvs.size() - 1);
}

void MeshBuilder::addTriangle(std::array<uint32_t, 3> p, std::array<uint32_t, 3> t) {
  const glm::dvec3 face =
      glm::cross(positions_[p[1]] - positions_[p[0]], positions_[p[2]] - positions_[p[0]]);
  const glm::dvec3 ref = normals_[p[0]] + normals_[p[1]] + normals_[p[2]];
  if (glm::dot(face, ref) < 0) {
    std::swap(p[1], p[2]);
    std::swap(t[1], t[2]);
  }
  mesh_.position_indices.push_back(p);
  mesh_.uv_indices.push_back(t);
}

}  // namespace windworn::shapes
