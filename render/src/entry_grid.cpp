// The uniform grid over the base triangles (see entry_grid.h).
#include "entry_grid.h"

#include <algorithm>
#include <cmath>

namespace windworn::render_detail {

EntryGrid buildEntryGrid(const BaseMesh& mesh, double diagonal) {
  const size_t nt = mesh.position_indices.size();
  glm::dvec3 lo(1e300), hi(-1e300);
  double edges = 0;
  for (const auto& p : mesh.positions) {
    lo = glm::min(lo, glm::dvec3(p[0], p[1], p[2]));
    hi = glm::max(hi, glm::dvec3(p[0], p[1], p[2]));
  }
  auto vertex = [&](size_t t, int k) {
    const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
    return glm::dvec3(q[0], q[1], q[2]);
  };
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) edges += glm::length(vertex(t, (k + 1) % 3) - vertex(t, k));
  const glm::dvec3 extent = glm::max(hi - lo, glm::dvec3(1e-9 * diagonal));
  double cell = std::max(2.0 * edges / std::max<double>(3.0 * double(nt), 1.0), 1e-9 * diagonal);
  const double longest = std::max({extent.x, extent.y, extent.z});
  cell = std::max(cell, longest / 160.0);
  while ((std::ceil(extent.x / cell) + 1) * (std::ceil(extent.y / cell) + 1) *
             (std::ceil(extent.z / cell) + 1) >
         4e6)
    cell *= 1.25;
  const glm::ivec3 dims(int(std::ceil(extent.x / cell)) + 1, int(std::ceil(extent.y / cell)) + 1,
                        int(std::ceil(extent.z / cell)) + 1);
  const glm::dvec3 origin = lo - 0.5 * cell;
  const size_t cells = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  auto cellOf = [&](const glm::dvec3& p) {
    return glm::clamp(glm::ivec3(glm::floor((p - origin) / cell)), glm::ivec3(0), dims - 1);
  };
  EntryGrid g;
  std::vector<uint32_t>& count = g.cell_start;
  count.assign(cells + 1, 0);
  auto forCells = [&](size_t t, const auto& body) {
    const glm::dvec3 a = vertex(t, 0), b = vertex(t, 1), c = vertex(t, 2);
    const glm::ivec3 c0 = cellOf(glm::min(a, glm::min(b, c))),
                     c1 = cellOf(glm::max(a, glm::max(b, c)));
    for (int z = c0.z; z <= c1.z; ++z)
      for (int y = c0.y; y <= c1.y; ++y)
        for (int x = c0.x; x <= c1.x; ++x)
          body((size_t(z) * size_t(dims.y) + size_t(y)) * size_t(dims.x) + size_t(x));
  };
  for (size_t t = 0; t < nt; ++t) forCells(t, [&](size_t i) { ++count[i + 1]; });
  for (size_t i = 0; i < cells; ++i) count[i + 1] += count[i];
  std::vector<uint32_t>& list = g.triangles;
  list.assign(count[cells], 0);
  std::vector<uint32_t> fill(count.begin(), count.end() - 1);
  for (size_t t = 0; t < nt; ++t) forCells(t, [&](size_t i) { list[fill[i]++] = uint32_t(t); });
  if (list.empty()) list.push_back(0);
  g.origin = glm::vec3(origin);
  g.dims = glm::vec3(dims);
  g.cell = float(cell);
  return g;
}

}  // namespace windworn::render_detail
