// The march's screen tiles (see march_tiles.h). The displaced surface lies inside the shell, so
// its pixels are among the shell's; the tiles save the march shader's prologue on background
// blocks (the stencil test runs in the shader).
#include "march_tiles.h"

#include <algorithm>
#include <cmath>

namespace windworn::render_detail {

std::vector<float> marchTiles(const std::vector<float>& positions,
                              const std::vector<uint32_t>& indices, const glm::dmat4& view_proj,
                              int w, int h, double diagonal) {
  constexpr int kTile = kMarchTile;
  const int tx = (w + kTile - 1) / kTile, ty = (h + kTile - 1) / kTile;
  const size_t nv = positions.size() / 3;
  std::vector<float> px(2 * nv);
  bool in_front = true;
  for (size_t v = 0; v < nv && in_front; ++v) {
    const glm::dvec4 q =
        view_proj * glm::dvec4(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2], 1.0);
    in_front = q.w > 1e-9 * diagonal;
    px[2 * v] = float((0.5 * q.x / q.w + 0.5) * w);
    px[2 * v + 1] = float((0.5 * q.y / q.w + 0.5) * h);
  }
  std::vector<uint8_t> covered(size_t(tx) * size_t(ty), in_front ? 0 : 1);
  if (in_front)
    for (size_t k = 0; k + 2 < indices.size(); k += 3) {
      // Back faces (clockwise on screen) are culled in the entry-face pass, so only front faces
      // put pixels in the stencil: theirs are the tiles to march (a tolerance far above the
      // rounding of the edge products keeps every triangle the rasterizer may count as front).
      const float* a = &px[2 * indices[k]];
      const float* b = &px[2 * indices[k + 1]];
      const float* c2 = &px[2 * indices[k + 2]];
      if ((b[0] - a[0]) * (c2[1] - a[1]) - (c2[0] - a[0]) * (b[1] - a[1]) < -0.01f) continue;
      float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t v = indices[k + c];
        x0 = std::min(x0, px[2 * v]);
        x1 = std::max(x1, px[2 * v]);
        y0 = std::min(y0, px[2 * v + 1]);
        y1 = std::max(y1, px[2 * v + 1]);
      }
      if (!(x1 >= -1.0f && y1 >= -1.0f && x0 <= float(w) + 1.0f && y0 <= float(h) + 1.0f))
        continue;                           // off screen (or not a number)
      auto tile = [](float p, int tiles) {  // clamped before the conversion (p may be huge)
        return int(std::clamp(std::floor(p / float(kTile)), 0.0f, float(tiles - 1)));
      };
      const int i0 = tile(x0 - 1.0f, tx), i1 = tile(x1 + 1.0f, tx);
      const int j0 = tile(y0 - 1.0f, ty), j1 = tile(y1 + 1.0f, ty);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) covered[size_t(j) * tx + i] = 1;
    }
  std::vector<float> quads;
  auto ndc = [](int p, int size) { return float(std::min(p, size)) / float(size) * 2.0f - 1.0f; };
  for (int j = 0; j < ty; ++j)
    for (int i = 0; i < tx;) {
      if (!covered[size_t(j) * tx + i]) {
        ++i;
        continue;
      }
      int e = i;
      while (e < tx && covered[size_t(j) * tx + e]) ++e;
      const float a = ndc(i * kTile, w), b = ndc(e * kTile, w);
      const float c = ndc(j * kTile, h), d = ndc((j + 1) * kTile, h);
      quads.insert(quads.end(), {a, c, b, c, b, d, a, c, b, d, a, d});
      i = e;
    }
  return quads;
}

}  // namespace windworn::render_detail
