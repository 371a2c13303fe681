// The screen rectangles relief mode's march covers (no GL): the 16x16-pixel tiles that some
// front-facing base triangle's pixel bounding box (plus a pixel) touches, merged into runs along
// each tile row. The renderer computes them on a helper thread while the entry-face pass bins
// its triangles.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace windworn::render_detail {

constexpr int kMarchTile = 16;  // pixels

/// Two NDC triangles (xy pairs, 12 floats) per run of covered tiles; the whole viewport when a
/// vertex is not in front of the eye. Only front faces count (they alone set the stencil).
std::vector<float> marchTiles(const std::vector<float>& positions,
                              const std::vector<uint32_t>& indices, const glm::dmat4& view_proj,
                              int width, int height, double diagonal);

}  // namespace windworn::render_detail
