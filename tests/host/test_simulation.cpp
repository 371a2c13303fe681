// The simulation on the OpenCL device against analytic geometry and the seed's equations:
// torus and sphere curvature and normals, the wind rules, deposition, invariance under rotating
// model and wind together, determinism and bit-identical resume.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fstream>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "temp_dir.h"
#include "test_models.h"
#include "windworn/base_projection.h"
#include "windworn/export.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/parametric.h"
#include "windworn/reference.h"
#include "windworn/simulation.h"
#include "windworn/thin_parts.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

OpenClContext& context() {
  static OpenClContext cl;
  return cl;
}

ModelBundle torus(int resolution, double major = 1.0, double minor = 0.4) {
  ParametricOptions o;
  o.shape = "torus";
  o.resolution = resolution;
  o.major_radius = major;
  o.minor_radius = minor;
  return makeParametricModel(o);
}

/// The rest surface S = B - d0 * N_B at texel i.
std::array<double, 3> restPoint(const ModelBundle& m, size_t i) {
  const size_t n = size_t(m.width) * m.height;
  std::array<double, 3> s;
  for (int k = 0; k < 3; ++k)
    s[size_t(k)] = double(m.base_position.data[k * n + i]) -
                   double(m.displacement.data[i]) * double(m.base_normal.data[k * n + i]);
  return s;
}

struct TorusAnalytic {
  double major, minor;
  /// Mean curvature at a torus point: H = (R + 2 r cos v) / (2 r (R + r cos v)).
  double meanCurvature(const std::array<double, 3>& p) const {
    const double cos_v = (std::hypot(p[0], p[1]) - major) / minor;
    return (major + 2 * minor * cos_v) / (2 * minor * (major + minor * cos_v));
  }
  std::array<double, 3> normal(const std::array<double, 3>& p) const {
    const double rho = std::hypot(p[0], p[1]);
    std::array<double, 3> c = {major * p[0] / rho, major * p[1] / rho, 0.0};
    std::array<double, 3> n = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    const double len = std::hypot(n[0], n[1], n[2]);
    return {n[0] / len, n[1] / len, n[2] / len};
  }
};

double torusCurvatureError(int resolution) {
  const ModelBundle m = torus(resolution);
  Simulation sim(context(), m, Scene{});
  const PlanarImage h = sim.readMap("mean_curvature");
  const TorusAnalytic t{1.0, 0.4};
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const double exact = t.meanCurvature(restPoint(m, i));
    const double rel = (h.data[i] - exact) / exact;
    sum += rel * rel;
    ++count;
  }
  EXPECT_GT(count, size_t(resolution) * resolution / 2);
  return std::sqrt(sum / double(count));
}

TEST(Geometry, TorusMeanCurvatureMatchesClosedFormAndConverges) {
  const double e256 = torusCurvatureError(256);
  const double e512 = torusCurvatureError(512);
  const double e1024 = torusCurvatureError(1024);
  std::printf("torus mean-curvature nRMS: 256: %.3e  512: %.3e  1024: %.3e\n", e256, e512, e1024);
  EXPECT_LE(e512, 0.01);
  EXPECT_LT(e512, e256);
  EXPECT_LT(e1024, e512);
}

TEST(Geometry, TorusNormalsMatchAnalyticNormals) {
  const ModelBundle m = torus(512);
  Simulation sim(context(), m, Scene{});
  const PlanarImage n = sim.readMap("normal");
  const TorusAnalytic t{1.0, 0.4};
  double worst = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const auto exact = t.normal(restPoint(m, i));
    const double dot = n.data[i] * exact[0] + n.data[n.pixels() + i] * exact[1] +
                       n.data[2 * n.pixels() + i] * exact[2];
    worst = std::max(worst, std::acos(std::min(1.0, dot)));
  }
  EXPECT_LT(worst, 1e-3) << "worst normal error (radians)";
}

TEST(Geometry, SphereMeanCurvatureIsConstantAcrossSeams) {
  ParametricOptions o;
  o.shape = "sphere";
  o.resolution = 384;
  o.radius = 1.5;
  const ModelBundle m = makeParametricModel(o);
  Simulation sim(context(), m, Scene{});
  const PlanarImage h = sim.readMap("mean_curvature");
  const std::vector<uint8_t> flags = simulationFlags(m);
  double seam_sum = 0, interior_sum = 0;
  size_t seam_count = 0, interior_count = 0;
  for (int y = 1; y < m.height - 1; ++y)
    for (int x = 1; x < m.width - 1; ++x) {
      const size_t i = size_t(y) * m.width + x;
      if (!m.valid[i]) continue;
      bool near_seam = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          near_seam |= (flags[i + dy * m.width + dx] & WW_FLAG_GUTTER) != 0;
      const double rel = (h.data[i] - 1.0 / 1.5) * 1.5;
      (near_seam ? seam_sum : interior_sum) += rel * rel;
      ++(near_seam ? seam_count : interior_count);
    }
  ASSERT_GT(seam_count, 100u);
  const double seam = std::sqrt(seam_sum / double(seam_count));
  const double interior = std::sqrt(interior_sum / double(interior_count));
  std::printf("sphere H nRMS: interior %.3e, next to seams %.3e\n", interior, seam);
  EXPECT_LT(interior, 2e-3);
  EXPECT_LT(seam, 2e-3);
}

Scene flatScene(std::array<double, 3> wind_from) {
  Scene s;
  s.wind.from = wind_from;
  s.wind.basic = 3.95;
  s.materials = {MaterialSpec{0, "seed", 42, 100, 0.08}};
  s.simulation.erosion_scale = 1e-4;
  s.simulation.model = ErosionModel::Seed;
  return s;
}

TEST(Equations, ZeroWindOnFlatRegionErodesOnlyByBasicWind) {
  const ModelBundle m = testing::flatPatch(48);
  // Wind parallel to the surface: W_d . N_d = 0, and a flat surface has kappa = 0, so
  // H = basicW / R(0) = Emin everywhere; the low-pass keeps a constant map constant.
  for (auto wind : {std::array<double, 3>{1, 0, 0}, std::array<double, 3>{0, -1, 0},
                    std::array<double, 3>{0, 0, -1}}) {  // the last is pure backwind
    Simulation sim(context(), m, flatScene(wind));
    sim.step();
    const PlanarImage off = sim.readMap("offset");
    for (size_t i = 0; i < m.valid.size(); ++i)
      if (m.valid[i]) {
        ASSERT_NEAR(off.data[i], 1e-4 * 42.0, 1e-4 * 42.0 * 1e-5) << i;
      }
  }
  // Wind straight onto the surface: H = (1 + basicW) / R(0) > Emin.
  Simulation sim(context(), m, flatScene({0, 0, 1}));
  sim.step();
  const PlanarImage off = sim.readMap("offset");
  const size_t centre = size_t(24) * 48 + 24;
  EXPECT_NEAR(off.data[centre], 1e-4 * 4.95 / (3.95 / 42.0), 1e-8);
}

/// H = h0 + h1 * max(W_d . N_d, 0) at texel i from the two planes of "height".
double erosionHeightAt(const PlanarImage& height, const PlanarImage& normal, const WwSimParams& p,
                       size_t i, double* facing_out = nullptr) {
  const size_t n = normal.pixels();
  const double facing = p.wind[0] * normal.data[i] + p.wind[1] * normal.data[n + i] +
                        p.wind[2] * normal.data[2 * n + i];
  if (facing_out) *facing_out = facing;
  return height.data[i] + height.data[n + i] * std::max(facing, 0.0);
}

TEST(Equations, BackwindTexelsGetBasicWindOnly) {
  const ModelBundle m = torus(256);
  Scene scene;                            // wind from -x; a built-in shape runs the seed's model
  scene.simulation.erosion_scale = 2e-6;  // one sub-step: "height" is from the curvature read
  scene.simulation.dt = 0.5;              //   (and one curvature update per step)
  Simulation sim(context(), m, scene);
  ASSERT_EQ(sim.model(), ErosionModel::Seed);
  ASSERT_EQ(sim.substeps(), 1);
  const PlanarImage normal = sim.readMap("normal");
  const PlanarImage kappa = sim.readMap("curvature");
  sim.step();
  const PlanarImage height = sim.readMap("height");
  const WwSimParams& p = sim.params();
  size_t back = 0, front = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i] || kappa.data[i] < 0) continue;
    double facing = 0;
    const double h = erosionHeightAt(height, normal, p, i, &facing);
    const double r = reference::erosionResistance(p.materials[0], kappa.data[i]);
    const double expected = facing < 0 ? p.basic_wind / r : (facing + p.basic_wind) / r;
    ASSERT_NEAR(h, expected, 1e-4 * expected);
    ++(facing < 0 ? back : front);
  }
  EXPECT_GT(back, 1000u);
  EXPECT_GT(front, 1000u);
}

TEST(Equations, ConcaveTexelsDeposit) {
  // R < 2r: the inner side of the tube has negative mean curvature.
  const ModelBundle m = torus(256, 1.0, 0.7);
  Scene scene;
  scene.simulation.erosion_scale = 2e-6;  // one sub-step: "height" is from the curvature read
  scene.simulation.dt = 0.5;              //   (and one curvature update per step)
  Simulation sim(context(), m, scene);
  ASSERT_EQ(sim.substeps(), 1);
  sim.step();
  const PlanarImage kappa = sim.readMap("curvature");  // what the next step's H uses
  sim.step();
  const PlanarImage height = sim.readMap("height");
  const PlanarImage offset = sim.readMap("offset");
  const PlanarImage deposited = sim.readMap("deposited_total");
  const double t = sim.params().transition;
  size_t concave = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    if (kappa.data[i] < -t) {
      ASSERT_LT(height.data[i], 0.0f);  // beyond the blend band: deposition, as in the seed
    }
    if (kappa.data[i] < -0.4f) {
      EXPECT_LT(offset.data[i], 0.0f);  // the surface grew outward: filled with dust
      EXPECT_GT(deposited.data[i], 0.0f);
      ++concave;
    }
    if (kappa.data[i] > 0.2f) {
      EXPECT_GT(offset.data[i], 0.0f);
    }
  }
  EXPECT_GT(concave, 1000u);
}

TEST(Equations, ErosionAndDepositionMeetContinuouslyAtZeroCurvature) {
  // No terraces: across the kappa = 0 contours of the torus R < 2r, H changes by no more than
  // its slope allows between neighbouring texels.
  const ModelBundle m = torus(256, 1.0, 0.7);
  Scene scene;
  scene.simulation.erosion_scale = 2e-6;
  scene.simulation.dt = 0.5;
  Simulation sim(context(), m, scene);
  ASSERT_EQ(sim.substeps(), 1);
  const PlanarImage kappa = sim.readMap("curvature");
  sim.step();
  const PlanarImage height = sim.readMap("height");
  const double h_flat = sim.params().basic_wind * sim.params().materials[0].r[3];
  // H's slope in kappa on the blend: (basicW + strength) / basicW times the flat value per
  // `transition` of kappa (h0 and the most h1 can add).
  const double slope = h_flat * (sim.params().basic_wind + scene.wind.strength) /
                       sim.params().basic_wind / scene.simulation.transition;
  size_t crossings = 0;
  double worst = 0, worst_excess = 0;
  for (int y = 0; y + 1 < m.height; ++y)
    for (int x = 0; x + 1 < m.width; ++x) {
      const size_t i = size_t(y) * m.width + x;
      for (size_t j : {i + 1, i + size_t(m.width)}) {
        if (!m.valid[i] || !m.valid[j]) continue;
        if ((kappa.data[i] < 0) == (kappa.data[j] < 0)) continue;
        ++crossings;
        const double jump = std::abs(double(height.data[i]) - double(height.data[j]));
        worst = std::max(worst, jump);
        worst_excess = std::max(
            worst_excess, jump - slope * std::abs(double(kappa.data[i]) - double(kappa.data[j])));
      }
    }
  ASSERT_GT(crossings, 100u);
  std::printf(
      "largest jump of H across kappa = 0: %.3f of the flat value, %.3f beyond what the "
      "blend's slope gives for kappa's change\n",
      worst / h_flat, worst_excess / h_flat);
  // A continuous blend changes H by no more than its slope times kappa's change between the two
  // texels; the seed's switch jumps by the whole flat value, however small that change.
  EXPECT_LT(worst_excess, 0.1 * h_flat);
}

TEST(Sheltering, SurfacesBehindOthersAreShelteredAndTheFrontIsExposed) {
  // Wind from +x onto the torus: the outer face of the near (+x) tube meets it in the open;
  // the inner face of the far tube faces the wind too, but behind the near tube.
  const ModelBundle m = torus(256);
  Scene scene;
  scene.wind.from = {1, 0, 0};
  scene.simulation.model = ErosionModel::Aeolian;
  Simulation sim(context(), m, scene);
  const PlanarImage exposure = sim.readMap("exposure");
  const PlanarImage normal = sim.readMap("normal");
  const size_t n = normal.pixels();
  size_t front = 0, hidden = 0, front_open = 0, hidden_sheltered = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!m.valid[i] || normal.data[i] < 0.7) continue;  // faces the wind
    const std::array<double, 3> p = restPoint(m, i);
    if (std::abs(p[1]) > 0.3) continue;  // near the x axis
    if (p[0] > 1.2) {
      ++front;
      front_open += exposure.data[i] > 0.9f;
    } else if (p[0] < -0.4 && p[0] > -0.8) {
      ++hidden;
      hidden_sheltered += exposure.data[i] < 0.05f;
    }
  }
  ASSERT_GT(front, 100u);
  ASSERT_GT(hidden, 100u);
  EXPECT_GT(double(front_open) / front, 0.95);
  EXPECT_GT(double(hidden_sheltered) / hidden, 0.95);
}

TEST(Sheltering, TheAeolianModelErodesTheWindwardSideMoreThanTheLee) {
  const ModelBundle m = torus(256);
  Scene scene;
  scene.wind.from = {-1, 0, 0};
  scene.simulation.model = ErosionModel::Aeolian;
  Simulation sim(context(), m, scene);
  const PlanarImage normal = sim.readMap("normal");
  for (int s = 0; s < 5; ++s) sim.step();
  const PlanarImage offset = sim.readMap("offset");
  double wind = 0, lee = 0;
  size_t nw = 0, nl = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const double facing = -normal.data[i];
    const std::array<double, 3> p = restPoint(m, i);
    if (facing > 0.5 && p[0] < 0) {  // the open windward face of the near tube
      wind += offset.data[i];
      ++nw;
    } else if (facing < -0.5) {
      lee += offset.data[i];
      ++nl;
    }
  }
  ASSERT_GT(nw, 100u);
  ASSERT_GT(nl, 100u);
  const double ratio = (wind / double(nw)) / (lee / double(nl));
  std::printf("aeolian torus windward / lee mean depth: %.2f\n", ratio);
  EXPECT_GT(ratio, 3.0);
}

/// nRMS of the difference of two offset maps over the valid texels, normalized by `reference`.
double offsetNrms(const ModelBundle& m, const PlanarImage& other, const PlanarImage& reference) {
  double diff = 0, norm = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const double r = reference.data[i], o = other.data[i];
    diff += (r - o) * (r - o);
    norm += r * r;
  }
  return std::sqrt(diff / norm);
}

TEST(Stability, SmallerTimeStepsGiveTheSameSurface) {
  const ModelBundle m = torus(256);
  for (ErosionModel model : {ErosionModel::Seed, ErosionModel::Aeolian}) {
    Scene a, b;
    a.simulation.model = b.simulation.model = model;
    a.wind.from = b.wind.from = {-1, 0.3, 0.2};
    b.simulation.dt = 0.3;
    Simulation sa(context(), m, a), sb(context(), m, b);
    for (int s = 0; s < 6; ++s) sa.step();
    for (int s = 0; s < 20; ++s) sb.step();
    const double nrms = offsetNrms(m, sb.readMap("offset"), sa.readMap("offset"));
    std::printf("%s: 6 steps of dt 1 vs 20 of dt 0.3: nRMS %.4f (sub-steps %d / %d)\n",
                modelName(model), nrms, sa.substeps(), sb.substeps());
    EXPECT_LT(nrms, 0.02);
  }
}

TEST(Stability, HalfStepsRunTheSameScheduleAsWholeSteps) {
  // The curvature updates and the sheltering passes run on the simulated clock: 8 steps of dt
  // 0.5 update and shelter at the same times as 4 of dt 1, with the same sub-step length, so
  // the two surfaces agree to float rounding (not only to the time-discretization error).
  const ModelBundle m = torus(256);
  for (ErosionModel model : {ErosionModel::Seed, ErosionModel::Aeolian}) {
    Scene a, b;
    a.simulation.model = b.simulation.model = model;
    a.wind.from = b.wind.from = {-1, 0.3, 0.2};
    b.simulation.dt = 0.5;
    Simulation sa(context(), m, a), sb(context(), m, b);
    ASSERT_EQ(sa.substeps(), 2 * sb.substeps()) << modelName(model);
    for (int s = 0; s < 4; ++s) sa.step();
    for (int s = 0; s < 8; ++s) sb.step();
    const StateData ea = sa.state(), eb = sb.state();
    EXPECT_EQ(ea.info["curvature_updates_per_step"].get<int>(),
              2 * eb.info["curvature_updates_per_step"].get<int>());
    const double nrms = offsetNrms(m, eb.offset, ea.offset);
    std::printf("%s: 4 steps of dt 1 vs 8 of dt 0.5: nRMS %.2e\n", modelName(model), nrms);
    EXPECT_LT(nrms, 1e-5) << modelName(model);
  }
}

TEST(Stability, ShelteringIsDueWhenTheClockReachesAMultipleOfTheInterval) {
  // The (step, sub-step) of the curvature updates after which the pass runs; updates end every
  // `every`-th sub-step and every step.
  auto due = [](int steps, int substeps, int every, double dt, int interval) {
    std::vector<std::pair<int, int>> at;
    for (int step = 1; step <= steps; ++step)
      for (int sub = 0; sub < substeps; ++sub)
        if (((sub + 1) % every == 0 || sub + 1 == substeps) &&
            reference::shelterDue(step, sub, substeps, every, dt, interval))
          at.emplace_back(step, sub);
    return at;
  };
  using At = std::vector<std::pair<int, int>>;
  EXPECT_EQ(due(3, 4, 2, 1.0, 1), (At{{1, 3}, {2, 3}, {3, 3}}));          // every step's end
  EXPECT_EQ(due(4, 2, 2, 0.5, 1), (At{{2, 1}, {4, 1}}));                  // every second step
  EXPECT_EQ(due(2, 4, 1, 2.0, 1), (At{{1, 1}, {1, 3}, {2, 1}, {2, 3}}));  // twice a step
  EXPECT_EQ(due(6, 3, 3, 1.0, 3), (At{{3, 2}, {6, 2}}));
  // dt 0.1 does not sum to 1 exactly in floating point: still due once, at the 10th step.
  EXPECT_EQ(due(12, 1, 1, 0.1, 1), (At{{10, 0}}));
  // dt 0.75 with updates every 3 of 6 sub-steps: the clock reaches 1 at the end of step 2's
  // sub-step 1, between two updates: due at the next one (sub-step 2), and 2 and 3 likewise.
  EXPECT_EQ(due(4, 6, 3, 0.75, 1), (At{{2, 2}, {3, 5}, {4, 5}}));
}

TEST(Stability, CurvatureEverySubstepFollowsTheSurfaceAtEachSubstep) {
  // The option changes only how often the curvature is updated: once per sub-step (the state
  // says so and the profile counts it), and a surface close to the default run's.
  const ModelBundle m = torus(256);
  Scene a, b;
  a.simulation.model = b.simulation.model = ErosionModel::Aeolian;
  a.wind.from = b.wind.from = {-1, 0.3, 0.2};
  a.simulation.dt = b.simulation.dt = 2.0;
  // More sub-steps (CFL) than the clock's curvature updates (two per unit of dt).
  a.simulation.erosion_scale = b.simulation.erosion_scale = 4e-4;
  a.simulation.feature_size = b.simulation.feature_size = 0.4;  // a feedback bound below them
  b.simulation.curvature_every_substep = true;
  Simulation sa(context(), m, a), sb(context(), m, b);
  ASSERT_GT(sa.substeps(), 1);
  for (int s = 0; s < 4; ++s) {
    sa.step();
    sb.step();
  }
  const StateData ea = sa.state(), eb = sb.state();
  EXPECT_LT(ea.info["curvature_updates_per_step"].get<int>(), sa.substeps());
  EXPECT_EQ(eb.info["curvature_updates_per_step"].get<int>(), sb.substeps());
  uint64_t curvature_launches = 0;
  for (const KernelProfile& k : sb.profile())
    if (k.name == "update_curvature") curvature_launches = k.count;
  EXPECT_EQ(curvature_launches, uint64_t(4 * sb.substeps()));
  const double nrms = offsetNrms(m, ea.offset, eb.offset);
  std::printf("curvature every sub-step (%d) vs as the bound asks: nRMS %.4f\n", sb.substeps(),
              nrms);
  EXPECT_GT(nrms, 0.0);
  EXPECT_LT(nrms, 0.02);
}

TEST(ThinParts, ErosionStopsWhereTheTwoSidesMeetAndMarksTheTexels) {
  ModelBundle m = torus(128);
  // A band of the torus made thin: half its thickness is less than a few steps of erosion.
  const size_t n = size_t(m.width) * m.height;
  size_t thin = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!m.valid[i]) continue;
    if (restPoint(m, i)[2] > 0.3) {
      m.thickness.data[i] = 0.02f;
      ++thin;
    }
  }
  ASSERT_GT(thin, 100u);
  Scene scene;
  scene.simulation.erosion_scale = 5e-5;  // ~0.005 per step
  Simulation sim(context(), m, scene);
  for (int s = 0; s < 6; ++s) sim.step();
  const StateData state = sim.state();
  // The clamp uses the thickness limited to grow by twice the texel spacing per texel, so the
  // band's rim tapers instead of ending in a cliff.
  const PlanarImage limited = sim.readMap("thickness");
  // (Texels that broke off the band's rims with a strand, marked kThroughDetached, stopped where
  // they were.)
  size_t through = 0, rim = 0, elsewhere = 0, detached = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!m.valid[i]) continue;
    EXPECT_LE(limited.data[i], m.thickness.data[i]);
    EXPECT_LE(state.offset.data[i], 0.5f * limited.data[i]);
    if (state.eroded_through.data[i] == kThroughDetached) {
      ++detached;
    } else if (state.eroded_through.data[i] != 0.0f) {
      EXPECT_EQ(state.offset.data[i], 0.5f * limited.data[i]);
      if (m.thickness.data[i] == 0.02f)
        ++through;
      else if (limited.data[i] < 0.1f)
        ++rim;
      else
        ++elsewhere;
    }
  }
  EXPECT_GT(through, thin / 2);
  EXPECT_EQ(elsewhere, 0u);
  std::printf(
      "eroded through: %zu texels of the thin band, %zu on its tapered rim, %zu broke off\n",
      through, rim, detached);
  EXPECT_LT(detached, through / 10);
  EXPECT_EQ(state.info["eroded_through_texels"].get<size_t>(), through + rim + detached);
  EXPECT_EQ(state.info["detached_texels"].get<size_t>(), detached);
}

TEST(ThinParts, TexelsAreErodedThroughBeforeTheirRaysCross) {
  // The torus's rays meet at the tube's centre circle, at the depth rB (the base point's
  // distance from that circle) below the base: past it a texel's point would lie beyond its
  // neighbours'. The tube is a thin part (its half thickness r is about that depth), so the
  // clamp stops each texel at 0.95 of that depth, short of r, and marks it through there.
  ModelBundle m = torus(64);
  m.max_displacement = 2.0f;  // the shell depth no longer stops the erosion first
  const size_t n = size_t(m.width) * m.height;
  Scene scene;
  scene.simulation.erosion_scale = 2e-3;  // a flat texel ~0.08 per step: through within 8
  Simulation sim(context(), m, scene);
  const PlanarImage limited = sim.readMap("thickness");
  double worst = 0;
  size_t checked = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!m.valid[i]) continue;
    const double b[3] = {m.base_position.data[i], m.base_position.data[n + i],
                         m.base_position.data[2 * n + i]};
    const double rb = std::hypot(std::hypot(b[0], b[1]) - 1.0, b[2]);
    const double expected = 2 * (0.95 * rb - double(m.displacement.data[i]));
    ASSERT_LT(expected, m.thickness.data[i]);
    worst = std::max(worst, std::abs(double(limited.data[i]) - expected) / expected);
    ++checked;
  }
  ASSERT_GT(checked, 500u);
  std::printf("clamp against the rays' crossing depth: largest relative difference %.2e\n", worst);
  EXPECT_LT(worst, 2e-3);
  for (int s = 0; s < 8; ++s) sim.step();
  const StateData state = sim.state();
  // A texel eroded through stopped at the limit, or earlier where the texel across the tube
  // got through first and opened the wall (or its piece fell away): none went past it.
  size_t at_limit = 0, opened = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!m.valid[i]) continue;
    EXPECT_LE(state.offset.data[i], 0.5f * limited.data[i]);
    if (state.eroded_through.data[i] != 0.0f)
      ++(state.offset.data[i] == 0.5f * limited.data[i] ? at_limit : opened);
  }
  std::printf("eroded through at the rays' crossing: %zu texels, %zu more opened with them\n",
              at_limit, opened);
  EXPECT_GT(at_limit, 100u);

  // A thick part is not cut: with the solid 100 deep under every texel (half of it far more
  // than 8 times the depth of the crossing), the clamp is the thickness alone.
  ModelBundle thick = torus(64);
  std::fill(thick.thickness.data.begin(), thick.thickness.data.end(), 100.0f);
  Simulation sim_thick(context(), thick, scene);
  const PlanarImage untouched = sim_thick.readMap("thickness");
  for (size_t i = 0; i < n; ++i)
    if (thick.valid[i]) ASSERT_EQ(untouched.data[i], 100.0f) << "texel " << i;
}

TEST(Equations, RotatingModelAndWindTogetherLeavesResultsUnchanged) {
  const ModelBundle m = torus(256);
  ModelBundle rotated = m;
  const testing::Mat3 r = testing::rotation({0.3, -0.5, 0.8}, 1.1);
  testing::rotateModel(rotated, r);
  Scene scene;
  scene.wind.from = {-1.0, 0.3, 0.2};
  Scene scene_rot = scene;
  scene_rot.wind.from = testing::apply(r, scene.wind.from);
  Simulation a(context(), m, scene), b(context(), rotated, scene_rot);
  for (int s = 0; s < 3; ++s) {
    a.step();
    b.step();
  }
  const PlanarImage oa = a.readMap("offset"), ob = b.readMap("offset");
  double peak = 0, worst = 0;
  for (size_t i = 0; i < oa.data.size(); ++i) {
    peak = std::max(peak, double(std::abs(oa.data[i])));
    worst = std::max(worst, double(std::abs(oa.data[i] - ob.data[i])));
  }
  ASSERT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-3 * peak);
}

TEST(Determinism, TwoRunsGiveIdenticalMaps) {
  const ModelBundle m = torus(256);
  Simulation a(context(), m, Scene{}), b(context(), m, Scene{});
  for (int s = 0; s < 4; ++s) {
    a.step();
    b.step();
  }
  for (const char* name : {"offset", "normal", "mean_curvature", "eroded_total"}) {
    const PlanarImage x = a.readMap(name), y = b.readMap(name);
    EXPECT_EQ(0, std::memcmp(x.data.data(), y.data.data(), x.data.size() * sizeof(float))) << name;
  }
}

/// The mesh pipeline's model of the cube [-1, 1]^3 (12 triangles; its base is simplified to
/// large triangles on the flat faces and small ones around the rounded edges of the shell).
/// The box [-half, half] (8 corners, 12 triangles) as a mesh file, preprocessed.
ModelBundle box(const std::array<double, 3>& half, int resolution, double direction_smoothing = 0) {
  const test::TempDir dir("cube");
  {
    std::ofstream off(dir / "cube.off");
    off << "OFF\n8 12 0\n";
    for (int v = 0; v < 8; ++v)
      off << (v & 1 ? half[0] : -half[0]) << ' ' << (v & 2 ? half[1] : -half[1]) << ' '
          << (v & 4 ? half[2] : -half[2]) << '\n';
    const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                              {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (const auto& f : faces) off << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  }
  MeshPreprocessOptions o;
  o.resolution = resolution;
  o.progress = false;
  o.direction_smoothing_rel = direction_smoothing;
  o.accept_quality = true;  // at 128^2 a texel spans more than the Hausdorff bar: the curvature
                            // tests do not need the bar
  return preprocessMesh(dir / "cube.off", o);
}

ModelBundle cube(int resolution, double direction_smoothing = 0) {
  return box({1, 1, 1}, resolution, direction_smoothing);
}

/// Distance of a point on the cube [-1, 1]^3 to its nearest edge.
double cubeEdgeDistance(const std::array<double, 3>& p) {
  std::array<double, 3> a = {std::abs(p[0]), std::abs(p[1]), std::abs(p[2])};
  std::sort(a.begin(), a.end());
  return 1.0 - a[1];
}

TEST(Curvature, AtTheFeatureSizeIsFlatOnTheFlatFacesOfACoarseBase) {
  // The simplified base spans each flat face of the cube with a few long triangles; the curvature
  // kernel must still be as wide as the feature size there, not as wide as those triangles: flat
  // away from the edges, convex along them.
  const ModelBundle m = cube(128);
  Simulation sim(context(), m, Scene{});
  const PlanarImage kappa = sim.readMap("curvature");
  const double feature = kAutoFeatureSize * m.diagonal();
  double face_max = 0, edge_sum = 0;
  size_t edge_count = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const double distance = cubeEdgeDistance(restPoint(m, i));
    if (distance > 2.0 * feature) face_max = std::max(face_max, std::abs(double(kappa.data[i])));
    if (distance < 0.1 * feature) {
      edge_sum += kappa.data[i];
      ++edge_count;
    }
  }
  ASSERT_GT(edge_count, 0u);
  std::printf("cube kappa: largest |kappa| on the faces %.3f, mean kappa along the edges %.3f\n",
              face_max, edge_sum / double(edge_count));
  EXPECT_LT(face_max, 0.25);  // 0.72 with the base triangles as the kernel
  EXPECT_GT(edge_sum / double(edge_count), 0.3);
}

TEST(BaseProjection, RefinedGraphIsConformalWithEdgesNoLongerThanAsked) {
  const ModelBundle m = cube(128);
  const BaseProjection coarse = buildBaseProjection(m);
  const double max_edge = 2.0 * coarse.median_edge;
  const BaseProjection fine = buildBaseProjection(m, max_edge);
  EXPECT_GT(fine.vertex_count, 2 * coarse.vertex_count);
  // Edge lengths from the smoother's weights 1 / |edge|^2; a conformal graph has symmetric
  // adjacency (a T-junction would leave a one-sided neighbour).
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t v = 0; v < fine.vertex_count; ++v)
    for (uint32_t k = fine.adjacency_offsets[v]; k < fine.adjacency_offsets[v + 1]; ++k) {
      if (fine.adjacency[k] == v) continue;  // the self weight
      EXPECT_LE(1.0 / std::sqrt(double(fine.adjacency_weights[k])), max_edge * (1 + 1e-6));
      edges.emplace(v, fine.adjacency[k]);
    }
  for (const auto& [a, b] : edges) EXPECT_TRUE(edges.count({b, a})) << a << " " << b;
  // Every valid texel interpolates from a partition of unity, on vertices its hat functions hold.
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const float sum =
        fine.texel_weights[3 * i] + fine.texel_weights[3 * i + 1] + fine.texel_weights[3 * i + 2];
    ASSERT_NEAR(sum, 1.0f, 1e-5f) << i;
  }
}

/// Sphericity pi^(1/3) (6 V)^(2/3) / A of a closed triangle mesh (1 for a sphere, 0.806 for a
/// cube).
double sphericity(const SurfaceMesh& mesh) {
  double volume = 0, area = 0;
  for (const auto& f : mesh.faces) {
    const auto& a = mesh.positions[f[0]];
    const auto& b = mesh.positions[f[1]];
    const auto& c = mesh.positions[f[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
               a[2] * (b[0] * c[1] - b[1] * c[0])) /
              6.0;
  }
  return std::cbrt(M_PI) * std::pow(6.0 * std::abs(volume), 2.0 / 3.0) / area;
}

TEST(Curvature, ACubeErodedWithoutWindRoundsTowardsASphere) {
  // Curvature-driven erosion only (wind strength 0): edges and corners erode faster than the
  // faces, so the cube's sphericity rises with every stretch of steps. The bundle's bake
  // directions are smoothed (`--direction-smoothing 0.1`): with the angle-weighted normals the
  // base's rays cross about one base triangle under the cube's edges, and the rounded edge
  // cannot be represented deeper than that (the sphericity then falls after ~10 steps;
  // docs/simulation.md, "Known limits").
  const ModelBundle m = cube(256, 0.1);
  Scene scene;
  scene.wind.strength = 0.0;
  scene.simulation.erosion_scale = 1e-4;
  Simulation sim(context(), m, scene);
  std::vector<double> psi = {sphericity(displacedSurface(m))};
  for (int stretch = 0; stretch < 4; ++stretch) {
    for (int s = 0; s < 10; ++s) sim.step();
    const StateData state = sim.state();
    psi.push_back(sphericity(displacedSurface(m, &state.displacement)));
  }
  std::printf("cube sphericity every 10 steps:");
  for (double v : psi) std::printf(" %.4f", v);
  std::printf("\n");
  EXPECT_NEAR(psi[0], 0.806, 0.01);
  for (size_t k = 1; k < psi.size(); ++k) EXPECT_GT(psi[k], psi[k - 1] + 1e-3) << k;
}

TEST(ThinParts, APlateErodedFromOneSideStandsUntilTheWallIsThinThenOpensOnBothFaces) {
  // A plate 0.08 thick with the wind on its top face: the lee face below erodes only by the
  // isotropic part. The top erodes past the plate's middle (half the thickness no longer marks
  // it through) while the wall left is thicker than kWallBreak of the plate; where it gets that
  // thin, the top and the face under it open together, a hole through the plate.
  const double t = 0.08;
  ModelBundle m = box({1, 1, 0.5 * t}, 256);
  m.max_displacement = 2.0f;  // the shell depth does not stop the erosion first
  const size_t n = size_t(m.width) * m.height;
  const OppositeTexels opposite = findOppositeTexels(m);
  std::vector<size_t> top;  // the top face's texels away from the rims, and their far texels
  for (size_t i = 0; i < n; ++i) {
    const auto p = restPoint(m, i);
    if (m.valid[i] && m.base_normal.plane(2)[i] > 0.99f && std::abs(p[0]) < 0.7 &&
        std::abs(p[1]) < 0.7)
      top.push_back(i);
  }
  ASSERT_GT(top.size(), 1000u);
  size_t paired = 0;
  for (size_t i : top)
    if (opposite.texel[i] != kNoOpposite && m.base_normal.plane(2)[opposite.texel[i]] < -0.99f)
      ++paired;
  EXPECT_GT(paired, top.size() * 95 / 100);

  Scene scene;
  scene.wind.from = {0, 0, 1};
  scene.simulation.model = ErosionModel::Aeolian;
  scene.simulation.erosion_scale = 1e-4;
  Simulation sim(context(), m, scene);
  size_t past_middle = 0, holes = 0, one_sided = 0, lasting = 0;
  double thinnest_standing = 1.0;
  std::vector<uint8_t> was_one_sided(n, 0);
  // Until 50 holes are through, and a step more: a top texel can go through (a strip or strand
  // of the top face falling away) a step before the face under it, whose clamp then follows the
  // top's offset, but not longer.
  for (int s = 0, after = 0; s < 80 && after < 2; ++s) {
    sim.step();
    const StateData state = sim.state();
    holes = one_sided = 0;
    for (size_t i : top) {
      const uint32_t j = opposite.texel[i];
      if (j == kNoOpposite) continue;
      const float e_top = state.offset.data[i], e_far = state.offset.data[j];
      if (state.eroded_through.data[i] != 0.0f) {
        ++holes;
        const bool alone = state.eroded_through.data[j] == 0.0f;
        one_sided += alone;
        lasting += alone && was_one_sided[i];
        was_one_sided[i] = alone;
        continue;
      }
      if (e_top > 0.55 * t) ++past_middle;
      thinnest_standing =
          std::min(thinnest_standing, t - double(e_top) - double(std::max(e_far, 0.0f)));
    }
    if (holes >= 50) ++after;
  }
  std::printf(
      "plate: %zu texel-steps standing past the middle, %zu holes through the plate (%zu through "
      "the top face only), thinnest wall left standing %.4f (of %.2f)\n",
      past_middle, holes, one_sided, thinnest_standing, t);
  EXPECT_GT(past_middle, 100u);
  EXPECT_GE(holes, 50u);
  EXPECT_EQ(lasting, 0u);
  EXPECT_LE(one_sided, holes / 100);
  EXPECT_GT(thinnest_standing, 0.9 * kWallBreak * t);
}

class Resume : public ::testing::TestWithParam<ErosionModel> {};

TEST_P(Resume, FromAStateBundleEqualsUninterrupted) {
  // Also resumed between two sheltering passes (dt 0.5, shelter_interval 2: step 3 ends at clock
  // time 1.5): the state carries the exposure in use.
  const test::TempDir dir("resume");
  const ModelBundle m = torus(256);
  writeModelBundle(dir / "model", m);
  const ModelBundle model = readModelBundle(dir / "model");
  for (const auto& [dt, interval] : {std::pair{1.0, 1}, std::pair{0.5, 2}}) {
    SCOPED_TRACE(fmt::format("dt {} shelter_interval {}", dt, interval));
    Scene scene;
    scene.wind.from = {-0.7, 0.7, 0.1};
    scene.simulation.model = GetParam();
    scene.simulation.dt = dt;
    scene.wind.shelter_interval = interval;
    Simulation whole(context(), model, scene);
    for (int s = 0; s < 6; ++s) whole.step();

    Simulation first(context(), model, scene);
    for (int s = 0; s < 3; ++s) first.step();
    writeStateBundle(dir / "state", model, first.state(), {});
    const ModelBundle reread = readModelBundle(dir / "state");
    const StateData state = readState(dir / "state", reread);
    EXPECT_EQ(state.step, 3);
    EXPECT_EQ(state.exposure.data.empty(), GetParam() == ErosionModel::Seed);
    Simulation second(context(), reread, scene, &state);
    for (int s = 0; s < 3; ++s) second.step();
    EXPECT_EQ(second.stepIndex(), 6);
    for (const char* name : {"offset", "eroded_total", "deposited_total", "normal", "exposure",
                             "through", "thickness"}) {
      const PlanarImage x = whole.readMap(name), y = second.readMap(name);
      EXPECT_EQ(0, std::memcmp(x.data.data(), y.data.data(), x.data.size() * sizeof(float)))
          << name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, Resume,
                         ::testing::Values(ErosionModel::Seed, ErosionModel::Aeolian),
                         [](const auto& info) { return std::string(modelName(info.param)); });

class WholeStep : public ::testing::TestWithParam<ErosionModel> {};

TEST_P(WholeStep, MatchesTheScalarReference) {
  const ModelBundle m = torus(128);
  Scene scene;
  scene.wind.from = {-1, 0.2, 0.5};
  scene.simulation.model = GetParam();
  Simulation sim(context(), m, scene);
  reference::State ref = sim.referenceState(m);
  const size_t n = size_t(m.width) * m.height;
  for (int s = 0; s < 3; ++s) {
    sim.step();
    reference::step(ref);
  }
  const PlanarImage off = sim.readMap("offset");
  double peak = 0, worst = 0;
  for (size_t i = 0; i < n; ++i) {
    peak = std::max(peak, double(std::abs(ref.offset[i])));
    worst = std::max(worst, double(std::abs(off.data[i] - ref.offset[i])));
  }
  ASSERT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-4 * peak);
}

INSTANTIATE_TEST_SUITE_P(Models, WholeStep,
                         ::testing::Values(ErosionModel::Seed, ErosionModel::Aeolian),
                         [](const auto& info) { return std::string(modelName(info.param)); });

}  // namespace
}  // namespace windworn
