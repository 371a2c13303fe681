// What the simulation derives from a model bundle before it uploads anything: the per-texel flags
// of the kernels. (The model's size is ModelBundle::diagonal().)
#pragma once

#include <cstdint>
#include <vector>

#include "windworn/bundle.h"

namespace windworn {

/// Per-texel flags for the kernels: valid bit from the model, gutter bit from its seam table.
std::vector<uint8_t> simulationFlags(const ModelBundle& model);

}  // namespace windworn
