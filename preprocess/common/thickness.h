// The thickness map (docs/bundles.md, thickness.exr), shared by the parametric producer and the
// atlas stages: how far the inward ray from a texel's rest surface point S along -N_B runs
// before it leaves the solid. What both producers share: where the ray starts and the
// manifest's summary of the map.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "windworn/bundle.h"

namespace windworn {

/// The ray starts this much of the bbox diagonal inside S, so it never finds the surface at S
/// itself; every thickness is at least this.
inline constexpr double kThicknessEpsilonRel = 1e-5;

/// The manifest's quality.thickness: over the valid texels, the fraction whose thickness is
/// unknown and, when some are known, the median and the smallest known thickness relative to
/// the diagonal.
inline nlohmann::json thicknessSummary(const PlanarImage& thickness,
                                       const std::vector<uint8_t>& valid, double diagonal) {
  std::vector<float> known;
  size_t valid_count = 0;
  for (size_t i = 0; i < valid.size(); ++i) {
    if (!valid[i]) continue;
    ++valid_count;
    const float t = thickness.plane(0)[i];
    if (t != kUnknownThickness) known.push_back(t);
  }
  nlohmann::json j = nlohmann::json::object();
  j["unknown_fraction"] =
      valid_count ? double(valid_count - known.size()) / double(valid_count) : 0.0;
  if (!known.empty()) {
    const auto mid = known.begin() + std::ptrdiff_t(known.size() / 2);
    std::nth_element(known.begin(), mid, known.end());
    j["median_rel"] = double(*mid) / diagonal;
    j["min_rel"] = double(*std::min_element(known.begin(), known.end())) / diagonal;
  }
  return j;
}

}  // namespace windworn
