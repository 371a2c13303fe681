// The base triangles in a uniform grid (no GL): where a ray that left the shell enters it again,
// which the entry-face pass cannot say beyond its nearest and farthest face (the layers pass's
// grid walk, shaders/relief_common.glsl: nextEntry).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "windworn/bundle.h"

namespace windworn::render_detail {

struct EntryGrid {
  std::vector<uint32_t> cell_start;  // per cell (x fastest), the start of its list; cells + 1
  std::vector<uint32_t> triangles;   // the lists (never empty: a 0 when no cell lists any)
  glm::vec3 origin{0.0f};            // corner of cell (0, 0, 0)
  glm::vec3 dims{1.0f};              // cells along x, y, z
  float cell = 1.0f;                 // cell size
};

/// Cells about twice the mean edge, at most 160 along an axis and 4M in all; each triangle is
/// listed in the cells its bounding box touches.
EntryGrid buildEntryGrid(const BaseMesh& mesh, double diagonal);

}  // namespace windworn::render_detail
