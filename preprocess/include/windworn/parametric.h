// The parametric producer: model bundles for the built-in shapes from their exact analytic
// parameterizations (docs/design.md §2, "Parametric producer"). Each shape is one or a few analytic
// charts laid out in the atlas; a chart's parameterization extends past its border, so gutter
// texels get the true (unfolded) surface position, and every gutter texel gets a seam entry
// pointing at its partner inside the chart that owns that surface point. Periodic edges (torus u
// and v, cylinder u) are seams like any other, so the simulation's gutter refresh is exercised
// exactly as on general atlases.
#pragma once

#include <string>
#include <vector>

#include "windworn/bundle.h"

namespace windworn {

/// Options of `windworn preprocess builtin:NAME`. Lengths in model units.
struct ParametricOptions {
  std::string shape = "torus";  // torus | sphere | cylinder | cggm-cylinder | relief-cylinder
  int resolution = 1024;        // atlas width = height, texels; [64, 8192]
  int base_vertices = 16384;    // approximate vertex count of the base mesh (seed: 16384)
  int gutter = 4;               // gutter width, texels; >= 2 (stencil radius 1 + 1)
  double major_radius = 1.0;    // torus: distance from axis to tube centre
  double minor_radius = 0.4;    // torus: tube radius
  double radius = 1.0;          // sphere radius; cylinder radius is radius * 0.5
  double height = 2.0;          // cylinder height (axis y)
  double shell_margin = 0.01;   // outward offset of the base shell, relative to the surface's
                                // smallest radius; leaves room for deposition (d0 = margin)
};

/// Names accepted after "builtin:" (for help texts and errors).
std::vector<std::string> parametricShapeNames();

/// Builds the model bundle of a built-in shape. Throws InputError on bad options.
ModelBundle makeParametricModel(const ParametricOptions& options);

}  // namespace windworn
