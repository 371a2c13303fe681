// The rest surface's derivatives, the model bundle's surface_derivatives map (bundle.h;
// docs/design.md §4, precision): central differences of S = B - d0 * N_B per texel step, taken in
// double from S in double and stored as 15 float channels (S_u, S_v, S_uu, S_uv, S_vv, xyz each),
// so the simulation never forms second differences of absolute float positions. One stencil for
// every producer (the parametric shapes and the mesh pipeline's atlas stage).
#pragma once

#include <cstddef>

#include <glm/vec3.hpp>

#include "windworn/bundle.h"

namespace windworn {

/// The five derivatives of S at one texel, in texel steps (u = +x, v = +y).
struct SurfaceDerivatives {
  glm::dvec3 su{}, sv{}, suu{}, suv{}, svv{};
};

/// Central differences of `surface` (one point per texel, row-major, `width` texels a row) at
/// texel (x, y). Reads the texel and its eight neighbours, which the caller guarantees exist and
/// lie on the same chart.
SurfaceDerivatives surfaceDerivatives(const glm::dvec3* surface, int width, int x, int y);

/// Stores `d` as floats into the 15 channels of `map` (the bundle's surface_derivatives) at
/// linear texel index `idx`: channels 3k..3k+2 hold S_u, S_v, S_uu, S_uv, S_vv for k = 0..4.
void storeSurfaceDerivatives(PlanarImage& map, size_t idx, const SurfaceDerivatives& d);

}  // namespace windworn
