// End to end over the atlas stage: a sphere mesh preprocessed by buildDisplacedModel,
// then 10 erosion steps of the simulation (windworn::host on the OpenCL device). Seams must be
// invisible to it: the displacement change across a seam (a valid texel against the value of
// its gutter neighbour's partner in the other chart) varies no more than between neighbouring
// texels inside a chart, and the mean curvature the simulation measures at texels next to seams
// matches the analytic value as well as inside the charts.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <vector>

#include "test_meshes.h"
#include "windworn/atlas.h"
#include "windworn/simulation.h"

namespace windworn {
namespace {

using testing::icosphere;

OpenClContext& context() {
  static OpenClContext cl;
  return cl;
}

using P3 = std::array<double, 3>;

/// A coarse icosphere scaled so its faces enclose the unit sphere by `margin`.
TriMesh enclosingBase(int levels, double margin) {
  TriMesh b = icosphere(levels, 1.0);
  double inscribed = 1.0;
  for (const auto& q : b.faces) {
    const P3 &a = b.positions[q[0]], &c = b.positions[q[1]], &d = b.positions[q[2]];
    const P3 centroid = {(a[0] + c[0] + d[0]) / 3, (a[1] + c[1] + d[1]) / 3,
                         (a[2] + c[2] + d[2]) / 3};
    inscribed = std::min(inscribed, std::hypot(centroid[0], centroid[1], centroid[2]));
  }
  const double s = (1.0 + margin) / inscribed;
  for (auto& v : b.positions)
    for (double& x : v) x *= s;
  return b;
}

const ModelBundle& sphereModel() {
  static const ModelBundle m = [] {
    AtlasOptions o;
    o.source = "test:icosphere";
    o.resolution = 512;
    return buildDisplacedModel(icosphere(6, 1.0), enclosingBase(3, 0.01), o);
  }();
  return m;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / double(v.size()));
}

TEST(AtlasErosion, TenStepsLeaveNoStepAcrossSeams) {
  const ModelBundle& m = sphereModel();
  Simulation sim(context(), m, Scene{});  // the default wind, from -x
  for (int s = 0; s < 10; ++s) sim.step();
  const PlanarImage offset = sim.readMap("offset");
  const int W = m.width;
  std::vector<int> seam_of(m.valid.size(), -1);
  for (size_t k = 0; k < m.seams.size(); ++k) seam_of[m.seams[k].dst] = int(k);
  auto partner = [&](size_t g) {
    const SeamEntry& e = m.seams[size_t(seam_of[g])];
    double v = 0;
    for (int t = 0; t < 4; ++t) v += double(e.weight[t]) * offset.data[e.src[t]];
    return v;
  };
  std::vector<double> interior, across;
  double moved = 0;
  for (int y = 1; y + 1 < m.height; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      const size_t i = size_t(y) * W + x;
      if (!m.valid[i]) continue;
      moved = std::max(moved, std::abs(double(offset.data[i])));
      for (const size_t j : {i + 1, i + size_t(W)}) {
        if (m.valid[j]) {
          interior.push_back(double(offset.data[j]) - offset.data[i]);
        } else if (seam_of[j] >= 0) {
          across.push_back(partner(j) - offset.data[i]);
        }
      }
      for (const size_t j : {i - 1, i - size_t(W)})
        if (!m.valid[j] && seam_of[j] >= 0) across.push_back(partner(j) - offset.data[i]);
    }
  const double r_interior = rms(interior), r_across = rms(across);
  double worst_across = 0, worst_interior = 0;
  for (const double d : across) worst_across = std::max(worst_across, std::abs(d));
  for (const double d : interior) worst_interior = std::max(worst_interior, std::abs(d));
  std::printf(
      "after 10 steps: max |offset| %.3e; neighbour differences RMS inside charts %.3e (max "
      "%.3e, %zu pairs), across seams %.3e (max %.3e, %zu pairs), ratio %.3f\n",
      moved, r_interior, worst_interior, interior.size(), r_across, worst_across, across.size(),
      r_across / r_interior);
  EXPECT_GT(moved, 0.0);
  EXPECT_GT(across.size(), 1000u);
  EXPECT_LE(r_across, 2.0 * r_interior);
  EXPECT_LE(worst_across, 2.0 * worst_interior);
}

TEST(AtlasErosion, SimulatedCurvatureNextToSeamsMatchesTheSphere) {
  const ModelBundle& m = sphereModel();
  Simulation sim(context(), m, Scene{});
  const PlanarImage h = sim.readMap("mean_curvature");  // texel scale, at d0 (offset 0)
  const std::vector<uint8_t> flags = simulationFlags(m);
  const int W = m.width;
  double seam = 0, interior = 0;
  size_t n_seam = 0, n_interior = 0;
  for (int y = 1; y + 1 < m.height; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      const size_t i = size_t(y) * W + x;
      if (!m.valid[i]) continue;
      bool near = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) near = near || !m.valid[i + size_t(dy * W + dx)];
      const double e = double(h.data[i]) - 1.0;  // radius 1
      (near ? seam : interior) += e * e;
      ++(near ? n_seam : n_interior);
    }
  const double r_seam = std::sqrt(seam / double(n_seam));
  const double r_interior = std::sqrt(interior / double(n_interior));
  std::printf("simulated H - 1/rho RMS: inside %.3e (%zu), next to seams %.3e (%zu), ratio %.3f\n",
              r_interior, n_interior, r_seam, n_seam, r_seam / r_interior);
  EXPECT_GT(n_seam, 1000u);
  EXPECT_LE(r_seam, 2.0 * r_interior);
}

}  // namespace
}  // namespace windworn
