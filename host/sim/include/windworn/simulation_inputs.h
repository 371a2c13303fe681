// What the simulation derives from a model bundle before it uploads anything: the per-texel flags
// of the kernels and the model's size.
#pragma once

#include <cstdint>
#include <vector>

#include "windworn/bundle.h"

namespace windworn {

/// Per-texel flags for the kernels: valid bit from the model, gutter bit from its seam table.
std::vector<uint8_t> simulationFlags(const ModelBundle& model);

/// The bbox diagonal recorded in a model's manifest (model units); 1 if absent.
double modelDiagonal(const ModelBundle& model);

}  // namespace windworn
