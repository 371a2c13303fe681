// Per-texel flags of the kernels (see simulation_inputs.h).
#include "windworn/simulation_inputs.h"

#include "windworn_shared.h"

namespace windworn {

std::vector<uint8_t> simulationFlags(const ModelBundle& model) {
  std::vector<uint8_t> flags(model.valid.size());
  for (size_t i = 0; i < flags.size(); ++i) flags[i] = model.valid[i] ? WW_FLAG_VALID : 0;
  for (const SeamEntry& s : model.seams) flags[s.dst] |= WW_FLAG_GUTTER;
  return flags;
}

}  // namespace windworn
