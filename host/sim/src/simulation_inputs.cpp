// Per-texel flags and the model diagonal (see simulation_inputs.h).
#include "windworn/simulation_inputs.h"

#include <array>
#include <cmath>

#include "windworn_shared.h"

namespace windworn {

std::vector<uint8_t> simulationFlags(const ModelBundle& model) {
  std::vector<uint8_t> flags(model.valid.size());
  for (size_t i = 0; i < flags.size(); ++i) flags[i] = model.valid[i] ? WW_FLAG_VALID : 0;
  for (const SeamEntry& s : model.seams) flags[s.dst] |= WW_FLAG_GUTTER;
  return flags;
}

double modelDiagonal(const ModelBundle& model) {
  const nlohmann::json& m = model.manifest;
  if (m.contains("bbox") && m["bbox"].contains("min") && m["bbox"].contains("max")) {
    const auto lo = m["bbox"]["min"].get<std::array<double, 3>>();
    const auto hi = m["bbox"]["max"].get<std::array<double, 3>>();
    return std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  }
  return 1.0;
}

}  // namespace windworn
