// Kernel parameters from a scene (see kernel_params.h): R(kappa) per material through its three
// points with the bounds correction, and the documented "auto" rules (docs/simulation.md).
#include "windworn/kernel_params.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace windworn {

double basicWindLowerBound(double e_min, double e_max) {
  return e_min / (e_max - e_min);
}

std::array<double, 2> emediumBounds(double e_min, double e_max, double basic_wind) {
  const double y0 = basic_wind / e_min;
  const double y2 = (1.0 + basic_wind) / e_max;
  return {(y0 + 3.0 * y2) / 4.0, (3.0 * y0 + y2) / 4.0};
}

ResolvedParams resolveParams(const Scene& scene, int width, int height, double diagonal,
                             double max_displacement, double curvature_scale, bool builtin_shape) {
  ResolvedParams out;
  WwSimParams& p = out.params;
  out.model = resolvedModel(scene, builtin_shape);
  p.model = out.model == ErosionModel::Aeolian ? WW_MODEL_AEOLIAN : WW_MODEL_SEED;
  p.width = width;
  p.height = height;
  p.texel_count = width * height;
  const double len = std::hypot(scene.wind.from[0], scene.wind.from[1], scene.wind.from[2]);
  for (int k = 0; k < 3; ++k) p.wind[k] = float(scene.wind.from[size_t(k)] / len);
  p.wind[3] = 0.0f;

  // basicW must exceed Emin/(Emax-Emin) for every material. "auto": 5x the largest bound (the
  // seed's figure values are 5.5x and 6.7x their bounds).
  double bound = 0.0;
  for (const MaterialSpec& m : scene.materials)
    bound = std::max(bound, basicWindLowerBound(m.e_min, m.e_max));
  double basic = scene.wind.basic ? *scene.wind.basic : 5.0 * bound;
  if (basic <= bound) {
    const double corrected = bound * 1.05;
    out.warnings.push_back(fmt::format(
        "wind.basic = {:g} makes R(kappa) increase (needs > Emin/(Emax-Emin) = {:g}); corrected "
        "to {:g}",
        basic, bound, corrected));
    basic = corrected;
  }
  out.basic_wind = basic;
  p.basic_wind = float(basic);

  // Materials: a table indexed by id; ids without an entry use the first material.
  p.material_count = 0;
  for (const MaterialSpec& m : scene.materials)
    p.material_count = std::max(p.material_count, m.id + 1);
  for (int id = 0; id < p.material_count; ++id) {
    auto it = std::find_if(scene.materials.begin(), scene.materials.end(),
                           [&](const MaterialSpec& m) { return m.id == id; });
    const MaterialSpec& m = it != scene.materials.end() ? *it : scene.materials.front();
    const double y0 = basic / m.e_min;
    const double y2 = (1.0 + basic) / m.e_max;
    const auto [lo, hi] = emediumBounds(m.e_min, m.e_max, basic);
    // "auto": the harmonic mean of y0 and y2, which makes H(0.5) the mean of H(0) and H(1).
    double y1 = m.e_medium ? *m.e_medium : 2.0 * y0 * y2 / (y0 + y2);
    if (y1 < lo || y1 > hi) {
      const double corrected = std::clamp(y1, lo, hi);
      if (m.e_medium && id == m.id)
        out.warnings.push_back(fmt::format(
            "material {} ('{}'): e_medium = {:g} makes R(kappa) non-monotonic (needs [{:g}, "
            "{:g}]); corrected to {:g}",
            m.id, m.name, y1, lo, hi, corrected));
      y1 = corrected;
    }
    if (id == m.id) out.e_medium.push_back(y1);
    // Quadratic through (0, y0), (0.5, y1), (1, y2): R = y0 + b k + c k^2.
    const double c = 2.0 * (y0 - 2.0 * y1 + y2);
    const double b = y2 - y0 - c;
    p.materials[id].r[0] = float(y0);
    p.materials[id].r[1] = float(b);
    p.materials[id].r[2] = float(c);
    p.materials[id].r[3] = float(1.0 / y0);
  }
  p.material_count = std::max(p.material_count, 1);

  const SimulationSpec& sim = scene.simulation;
  out.erosion_scale = sim.erosion_scale ? *sim.erosion_scale : kAutoErosionScale * diagonal;
  p.erosion_scale = float(out.erosion_scale * sim.dt);
  p.transition = float(sim.transition);
  // Aeolian: weathering w plus the sheltered directional wind, scaled so that a texel with
  // kappa = 1 facing the wind in the open loses Emax as in the seed (docs/simulation.md).
  p.weathering = float(scene.wind.weathering);
  p.wind_strength = float(scene.wind.strength);
  p.wind_gain = out.model == ErosionModel::Aeolian
                    ? float((1.0 + basic) / (1.0 + scene.wind.weathering))
                    : 1.0f;
  p.deposition_rate = float(sim.deposition_rate);
  p.inv_curvature_scale = float(1.0 / curvature_scale);
  p.max_displacement = float(max_displacement);
  p.smoothing = float(sim.smoothing);
  return out;
}

}  // namespace windworn
