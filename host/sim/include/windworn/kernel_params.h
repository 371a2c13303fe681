// The kernels' parameter block (WwSimParams) for a scene: R(kappa) coefficients per material with
// the bounds correction of docs/design.md §4 and the "auto" values resolved (docs/simulation.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "windworn/scene.h"
#include "windworn_shared.h"

namespace windworn {

/// Kernel parameters for a scene. Each bounds correction appends a one-line warning.
/// `diagonal` is the model's bbox diagonal, `curvature_scale` the resolved scale.
struct ResolvedParams {
  WwSimParams params{};
  std::vector<std::string> warnings;
  ErosionModel model = ErosionModel::Seed;
  double basic_wind = 0, erosion_scale = 0;  // erosion_scale per step (params: per sub-step)
  std::vector<double> e_medium;              // per material entry, after correction
};
/// `builtin_shape` picks the "auto" model. The sub-step split and the sheltering view are the
/// simulation's (params.erosion_scale is set for one sub-step per step here).
ResolvedParams resolveParams(const Scene& scene, int width, int height, double diagonal,
                             double max_displacement, double curvature_scale,
                             bool builtin_shape = true);

/// The monotonicity interval of Emedium for (Emin, Emax, basicW): R is monotonic on [0, 1] iff
/// Emedium lies in [(y0 + 3 y2)/4, (3 y0 + y2)/4].
std::array<double, 2> emediumBounds(double e_min, double e_max, double basic_wind);
/// basicW must exceed Emin / (Emax - Emin) for R to decrease (y0 > y2).
double basicWindLowerBound(double e_min, double e_max);

}  // namespace windworn
