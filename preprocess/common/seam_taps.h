// The seam entry of a gutter texel (docs/design.md §2, the data contract's seam table), shared by
// the parametric producer and the atlas stages: given where the texel's partner lies in some grid
// of texel centres, the bilinear taps there that are usable sources, or the nearest usable one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "windworn/bundle.h"

namespace windworn {

/// Fills `e` (dst and taps) for the partner position (x, y) in grid units. `texel(gx, gy, idx)`
/// says whether grid cell (gx, gy) is a usable source and, if so, sets its atlas index. The
/// bilinear taps that are usable keep their weights, renormalized so that they sum to exactly 1;
/// with none, the Euclidean-nearest usable cell is the only tap, searched in square rings up to
/// `max_ring` (and past the first hit far enough to be sure). Coordinates within 1e-9 of an
/// integer snap to it. Returns false (e holds only dst) when no cell within max_ring is usable.
template <class Texel>
bool seamTaps(uint32_t dst, double x, double y, int max_ring, const Texel& texel, SeamEntry& e) {
  auto snap = [](double v) {
    const double r = std::round(v);
    return std::abs(v - r) < 1e-9 ? r : v;
  };
  x = snap(x);
  y = snap(y);
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const int tx[4] = {x0, x0 + 1, x0, x0 + 1}, ty[4] = {y0, y0, y0 + 1, y0 + 1};
  const double tw[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  e = SeamEntry{};
  e.dst = dst;
  uint32_t src[4];
  double w[4];
  int n = 0;
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    size_t idx = 0;
    if (tw[k] <= 0 || !texel(tx[k], ty[k], idx)) continue;
    src[n] = uint32_t(idx);
    w[n] = tw[k];
    sum += tw[k];
    ++n;
  }
  if (n == 0 || sum <= 1e-12) {
    const int cx = int(std::lround(x)), cy = int(std::lround(y));
    double best = std::numeric_limits<double>::max();
    size_t best_idx = 0;
    int found_at = -1;
    for (int r = 0; r <= max_ring; ++r) {
      if (found_at >= 0 && r > int(std::ceil(found_at * std::numbers::sqrt2)) + 1) break;
      for (int gy = cy - r; gy <= cy + r; ++gy)
        for (int gx = cx - r; gx <= cx + r; ++gx) {
          if (std::max(std::abs(gx - cx), std::abs(gy - cy)) != r) continue;
          size_t idx = 0;
          if (!texel(gx, gy, idx)) continue;
          const double d = (gx - x) * (gx - x) + (gy - y) * (gy - y);
          if (d < best) {
            best = d;
            best_idx = idx;
          }
          if (found_at < 0) found_at = r;
        }
    }
    if (found_at < 0) return false;
    e.src[0] = e.src[1] = e.src[2] = e.src[3] = uint32_t(best_idx);
    e.weight[0] = 1.0f;
    return true;
  }
  float total = 0;
  for (int k = 0; k < 4; ++k) {
    e.src[k] = src[k < n ? k : 0];
    if (k < n - 1) {
      e.weight[k] = float(w[k] / sum);
      total += e.weight[k];
    }
  }
  e.weight[n - 1] = 1.0f - total;
  return true;
}

}  // namespace windworn
