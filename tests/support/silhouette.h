// Silhouette checks between two frames of the same size, from their coverage (or alpha) per
// pixel: > 0 is covered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace windworn::testing {

/// Pixels `frame` leaves empty where `reference` covers the whole 3x3 neighbourhood: holes
/// inside the reference's silhouette (not the silhouette's own edge pixels).
inline int holesInsideSilhouette(const std::vector<uint8_t>& reference,
                                 const std::vector<uint8_t>& frame, int w, int h) {
  int holes = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      bool inside = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          inside = inside && reference[size_t(y + dy) * w + size_t(x + dx)] > 0;
      if (inside && frame[size_t(y) * w + size_t(x)] == 0) ++holes;
    }
  return holes;
}

}  // namespace windworn::testing
