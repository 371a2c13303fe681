// Scene files and parameter resolution: R(kappa) through its three points, monotonic after the
// bounds correction, auto rules, and the one-line errors for bad scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "temp_dir.h"
#include "windworn/error.h"
#include "windworn/kernel_params.h"
#include "windworn/reference.h"
#include "windworn/scene.h"
#include "windworn/scene_file.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

double resistance(const WwSimParams& p, int m, double k) {
  return reference::erosionResistance(p.materials[m], k);
}

Scene seedScene(double e_min, double e_max, double e_medium, double basic) {
  Scene s;
  s.materials = {MaterialSpec{0, "seed", e_min, e_max, e_medium}};
  s.wind.basic = basic;
  return s;
}

TEST(Params, RPassesThroughItsThreePoints) {
  // Seed figure 3.2 and 3.3 values.
  for (auto [emin, emax, emed, basic] :
       {std::array<double, 4>{42, 100, 0.08, 3.95}, std::array<double, 4>{20, 55, 0.117, 3.80}}) {
    const ResolvedParams r = resolveParams(seedScene(emin, emax, emed, basic), 8, 8, 1, 1, 1);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    EXPECT_NEAR(resistance(r.params, 0, 0.0), basic / emin, 1e-6);
    EXPECT_NEAR(resistance(r.params, 0, 0.5), emed, 1e-6);
    EXPECT_NEAR(resistance(r.params, 0, 1.0), (1 + basic) / emax, 1e-6);
    // H = Wt / R: the extremes of the seed's definitions.
    EXPECT_NEAR(basic / resistance(r.params, 0, 0.0), emin, 1e-3);
    EXPECT_NEAR((1 + basic) / resistance(r.params, 0, 1.0), emax, 1e-3);
  }
}

TEST(Params, EmediumOutOfBoundsIsCorrectedToAMonotonicR) {
  // Seed-style bound [y2, y0] would accept 0.09 for (42, 100, 3.95) but R would rise near 0.
  for (double emed : {0.09, 0.051, 1.0, 1e-4}) {
    const ResolvedParams r = resolveParams(seedScene(42, 100, emed, 3.95), 8, 8, 1, 1, 1);
    ASSERT_EQ(r.warnings.size(), 1u) << emed;
    EXPECT_NE(r.warnings[0].find("e_medium"), std::string::npos);
    double prev = resistance(r.params, 0, 0.0);
    for (int i = 1; i <= 100; ++i) {
      const double v = resistance(r.params, 0, i / 100.0);
      EXPECT_LE(v, prev + 1e-7) << "emed " << emed << " kappa " << i / 100.0;
      prev = v;
    }
    // Still passes through the end points.
    EXPECT_NEAR(resistance(r.params, 0, 0.0), 3.95 / 42, 1e-6);
    EXPECT_NEAR(resistance(r.params, 0, 1.0), 4.95 / 100, 1e-6);
  }
}

TEST(Params, MonotonicBoundsAreExact) {
  // At the bounds R'(0) = 0 or R'(1) = 0; just outside, R rises.
  const auto [lo, hi] = emediumBounds(42, 100, 3.95);
  for (double emed : {lo, hi}) {
    const ResolvedParams r = resolveParams(seedScene(42, 100, emed, 3.95), 8, 8, 1, 1, 1);
    EXPECT_TRUE(r.warnings.empty());
    const double b = r.params.materials[0].r[1], c = r.params.materials[0].r[2];
    const double d0 = b, d1 = b + 2 * c;  // R'(0), R'(1)
    EXPECT_LE(std::max(d0, d1), 1e-6);
    EXPECT_NEAR(std::max(d0, d1), 0.0, 1e-5);
  }
}

TEST(Params, BasicWindBelowBoundIsCorrected) {
  const double bound = basicWindLowerBound(42, 100);
  EXPECT_NEAR(bound, 42.0 / 58.0, 1e-12);
  Scene s = seedScene(42, 100, 0.08, 0.5);
  s.materials[0].e_medium.reset();
  const ResolvedParams r = resolveParams(s, 8, 8, 1, 1, 1);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("wind.basic"), std::string::npos);
  EXPECT_GT(r.basic_wind, bound);
  EXPECT_GT(r.params.materials[0].r[0], r.params.materials[0].r[0] + r.params.materials[0].r[1] +
                                            r.params.materials[0].r[2]);  // R(0) > R(1)
}

TEST(Params, AutoValuesAreDocumentedRules) {
  Scene s;
  s.materials = {MaterialSpec{0, "a", 42, 100, std::nullopt}};
  s.wind.basic.reset();
  const ResolvedParams r = resolveParams(s, 8, 8, 2.0, 1, 1);
  EXPECT_NEAR(r.basic_wind, 5.0 * 42.0 / 58.0, 1e-9);
  EXPECT_NEAR(r.erosion_scale, kAutoErosionScale * 2.0, 1e-15);
  // auto Emedium: H(0.5) is the mean of H(0) and H(1).
  const double y0 = r.basic_wind / 42, y2 = (1 + r.basic_wind) / 100;
  EXPECT_NEAR(1.0 / resistance(r.params, 0, 0.5), 0.5 * (1 / y0 + 1 / y2), 1e-4);
}

TEST(Params, MaterialTableIndexedById) {
  Scene s;
  s.materials = {MaterialSpec{0, "soft", 42, 100, 0.08}, MaterialSpec{2, "hard", 20, 55, 0.117}};
  s.wind.basic = 3.95;
  const ResolvedParams r = resolveParams(s, 8, 8, 1, 1, 1);
  EXPECT_EQ(r.params.material_count, 3);
  EXPECT_NEAR(resistance(r.params, 2, 0.0), 3.95 / 20, 1e-6);
  EXPECT_NEAR(resistance(r.params, 1, 0.0), 3.95 / 42, 1e-6);  // missing id: first material
}

class SceneFile : public ::testing::Test {
 protected:
  test::TempDir tmp{"scene"};
  const fs::path& dir = tmp.path();
  fs::path write(const std::string& text) {
    const fs::path f = dir / "scene.toml";
    std::ofstream(f) << text;
    return f;
  }
  std::string error(const std::string& text) {
    try {
      readScene(write(text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(SceneFile, ReadsEveryField) {
  const Scene s = readScene(write(R"(
model = "builtin:sphere"
resolution = 256
[wind]
from = [0, 1, 0]
basic = 3.8
strength = 0.5
weathering = 0.3
shelter_distance = 0.2
shelter_interval = 2
[simulation]
steps = 4
model = "aeolian"
dt = 0.5
feature_size = 0.1
transition = 0.5
thin_parts = false
erosion_scale = 1e-4
deposition_rate = 0.25
curvature_scale = "auto"
curvature_percentile = 0.9
smoothing = 0.5
curvature_every_substep = true
[[material]]
id = 1
name = "hard"
e_min = 20
e_medium = "auto"
e_max = 55
)"));
  EXPECT_EQ(s.model, "builtin:sphere");
  EXPECT_EQ(s.resolution, 256);
  EXPECT_EQ(s.wind.from[1], 1.0);
  EXPECT_EQ(*s.wind.basic, 3.8);
  EXPECT_EQ(s.simulation.steps, 4);
  EXPECT_EQ(s.wind.strength, 0.5);
  EXPECT_EQ(s.wind.weathering, 0.3);
  EXPECT_EQ(*s.wind.shelter_distance, 0.2);
  EXPECT_EQ(s.wind.shelter_interval, 2);
  EXPECT_EQ(*s.simulation.model, ErosionModel::Aeolian);
  EXPECT_EQ(s.simulation.dt, 0.5);
  EXPECT_EQ(*s.simulation.feature_size, 0.1);
  EXPECT_EQ(s.simulation.transition, 0.5);
  EXPECT_FALSE(s.simulation.thin_parts);
  EXPECT_EQ(*s.simulation.erosion_scale, 1e-4);
  EXPECT_EQ(s.simulation.deposition_rate, 0.25);
  EXPECT_FALSE(s.simulation.curvature_scale);
  EXPECT_EQ(s.simulation.curvature_percentile, 0.9);
  EXPECT_EQ(s.simulation.smoothing, 0.5);
  EXPECT_TRUE(s.simulation.curvature_every_substep);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].id, 1);
  EXPECT_FALSE(s.materials[0].e_medium);
  EXPECT_FALSE(s.mesh.any());
  // Round trip through the JSON stored in states.
  const Scene back = sceneFromJson(sceneToJson(s), "x");
  EXPECT_EQ(sceneToJson(back), sceneToJson(s));
}

TEST_F(SceneFile, MeshTableSetsThePreprocessOptions) {
  const Scene s = readScene(write(R"(
model = "bunny.off"
[mesh]
base_faces = 3000
alpha = 0.005
offset = 0.001
outer_bound = 0.02
heightfield_angle = 70
fill_holes = 0
)"));
  EXPECT_EQ(fs::path(s.model), (dir / "bunny.off").lexically_normal());
  ASSERT_TRUE(s.mesh.any());
  MeshPreprocessOptions o;
  applyMeshSpec(s.mesh, o);
  EXPECT_EQ(o.base_faces, 3000);
  EXPECT_EQ(o.alpha_rel, 0.005);
  EXPECT_EQ(o.offset_rel, 0.001);
  EXPECT_EQ(o.outer_rel, 0.02);
  EXPECT_EQ(o.heightfield_angle, 70.0);
  EXPECT_EQ(o.fill_holes_rel, 0.0);
  EXPECT_EQ(o.retries, MeshPreprocessOptions{}.retries);  // untouched fields keep defaults
  const Scene back = sceneFromJson(sceneToJson(s), "x");
  EXPECT_EQ(sceneToJson(back), sceneToJson(s));
  EXPECT_EQ(*back.mesh.base_faces, 3000);

  const std::string file = (dir / "scene.toml").string();
  EXPECT_EQ(error("[mesh]\nfill_holes = 5\n"), file + ": mesh: fill_holes = 5 outside [0, 2]");
  EXPECT_EQ(error("[mesh]\nbase_faces = 10\n"),
            file + ": mesh: base_faces = 10 outside [200, 500000]");
  EXPECT_EQ(error("[mesh]\nalpa = 0.01\n"), file + ": mesh.alpa: unknown key");
  EXPECT_EQ(error("[mesh]\nalpha = \"big\"\n"), file + ": mesh.alpha: must be a number");
}

TEST_F(SceneFile, MeshTableSetsTheQualityBarsAndTheSimplifier) {
  const Scene s = readScene(write(R"(
model = "bunny.off"
[mesh]
simplifier = "decimater"
max_hausdorff = 0.002
min_hit_fraction = 0.99
max_violations = 3
quality_budget = 120
quality_retries = 2
accept_quality = true
direction_smoothing = 0.1
)"));
  MeshPreprocessOptions o;
  applyMeshSpec(s.mesh, o);
  EXPECT_EQ(o.simplifier, "decimater");
  EXPECT_EQ(o.direction_smoothing_rel, 0.1);
  EXPECT_EQ(o.max_hausdorff, 0.002);
  EXPECT_EQ(o.min_hit_fraction, 0.99);
  EXPECT_EQ(o.max_violations, 3);
  EXPECT_EQ(o.quality_budget, 120.0);
  EXPECT_EQ(o.quality_retries, 2);
  EXPECT_TRUE(o.accept_quality);
  const Scene back = sceneFromJson(sceneToJson(s), "x");
  EXPECT_EQ(sceneToJson(back), sceneToJson(s));
  EXPECT_EQ(*back.mesh.simplifier, "decimater");
  EXPECT_TRUE(*back.mesh.accept_quality);

  const std::string file = (dir / "scene.toml").string();
  EXPECT_EQ(error("[mesh]\nsimplifier = \"fast\"\n"),
            file + ": mesh: simplifier 'fast' is not cgal or decimater");
  EXPECT_EQ(error("[mesh]\nmax_hausdorff = 2\n"),
            file + ": mesh: max_hausdorff = 2 outside [1e-06, 1]");
  EXPECT_EQ(error("[mesh]\ndirection_smoothing = 0.6\n"),
            file + ": mesh: direction_smoothing = 0.6 outside [0, 0.5]");
  EXPECT_EQ(error("[mesh]\naccept_quality = 1\n"),
            file + ": mesh.accept_quality: must be true or false");
}

TEST(Models, AutoPicksTheSeedForBuiltInShapesAndAeolianOtherwise) {
  Scene s;
  EXPECT_EQ(resolvedModel(s, true), ErosionModel::Seed);
  EXPECT_EQ(resolvedModel(s, false), ErosionModel::Aeolian);
  s.simulation.model = ErosionModel::Seed;
  EXPECT_EQ(resolvedModel(s, false), ErosionModel::Seed);
  // A scene stored before the model existed ran the seed's equations.
  nlohmann::json old = nlohmann::json::parse(sceneToJson(Scene{}));
  old["simulation"].erase("model");
  EXPECT_EQ(*sceneFromJson(old.dump(), "x").simulation.model, ErosionModel::Seed);
  // "auto" round-trips as auto.
  EXPECT_FALSE(sceneFromJson(sceneToJson(Scene{}), "x").simulation.model);
}

TEST(Params, AeolianGainKeepsEmaxAtFullWindAndCurvatureOne) {
  Scene s;
  s.simulation.model = ErosionModel::Aeolian;
  const ResolvedParams r = resolveParams(s, 8, 8, 1, 1, 1, false);
  const WwSimParams& p = r.params;
  EXPECT_EQ(p.model, WW_MODEL_AEOLIAN);
  // h0 + h1 at exposure 1 and facing 1 over R(1): Emax.
  const double r1 = reference::erosionResistance(p.materials[0], 1.0);
  EXPECT_NEAR(p.wind_gain * (p.weathering + 1.0) / r1, 100.0, 1e-3);
  // Flat: weathering alone against the open wind, 1 : (1 + w) / w.
  EXPECT_NEAR(p.wind_gain * p.weathering * p.materials[0].r[3], 0.15 * 4.95 / 1.15 * 42 / 3.95,
              1e-3);
}

TEST_F(SceneFile, BadScenesNameTheFileAndField) {
  const std::string file = (dir / "scene.toml").string();
  EXPECT_EQ(error("[wind]\nfrom = [nan, 0, 0]\n"), file + ": wind.from: must be finite");
  EXPECT_EQ(error("[[material]]\ne_min = 100\ne_max = 42\n"),
            file + ": material[0].e_min: must be smaller than e_max");
  EXPECT_EQ(error("[[material]]\ne_min = 42\ne_max = 42\n"),
            file + ": material[0].e_min: must be smaller than e_max");
  EXPECT_EQ(error("[simulation]\nsteps = -3\n"),
            file + ": simulation.steps: must be in [0, 100000]");
  EXPECT_EQ(error("[simulation]\nstpes = 3\n"), file + ": simulation.stpes: unknown key");
  EXPECT_EQ(error("colour = 3\n"), file + ": colour: unknown key");
  EXPECT_EQ(error("[wind]\nfrom = [0, 0, 0]\n"), file + ": wind.from: must be a non-zero vector");
  EXPECT_EQ(error("[wind]\nbasic = inf\n"), file + ": wind.basic: must be finite");
  EXPECT_EQ(error("[simulation]\nsteps = \"ten\"\n"),
            file + ": simulation.steps: must be an integer");
  EXPECT_NE(error("[wind\n").find(file + ": line 1"), std::string::npos);
  EXPECT_EQ(error("[simulation]\nmodel = \"wind\"\n"),
            file + ": simulation.model: must be \"seed\", \"aeolian\" or \"auto\"");
  EXPECT_EQ(error("[simulation]\ndt = 0\n"), file + ": simulation.dt: must be in (0, 100]");
  EXPECT_EQ(error("[simulation]\nfeature_size = -1\n"),
            file + ": simulation.feature_size: must be > 0 or \"auto\"");
  EXPECT_EQ(error("[simulation]\ntransition = 0\n"),
            file + ": simulation.transition: must be in (0, 1]");
  EXPECT_EQ(error("[wind]\nweathering = 0\n"), file + ": wind.weathering: must be in (0, 10]");
  EXPECT_EQ(error("[simulation]\nthin_parts = 1\n"),
            file + ": simulation.thin_parts: must be true or false");
  EXPECT_EQ(error("[simulation]\ncurvature_every_substep = \"yes\"\n"),
            file + ": simulation.curvature_every_substep: must be true or false");
  EXPECT_EQ(error("[wind]\nstrength = -1\n"), file + ": wind.strength: must be in [0, 10]");
  EXPECT_EQ(error("[wind]\nshelter_distance = 0\n"),
            file + ": wind.shelter_distance: must be > 0 or \"auto\"");
  EXPECT_EQ(error("[wind]\nshelter_interval = 0\n"),
            file + ": wind.shelter_interval: must be in [1, 1000]");
  try {
    readScene(dir / "missing.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "missing.toml").string() + ": no such scene file");
  }
}

}  // namespace
}  // namespace windworn
