// The figures of `windworn stats` (host/cli/include/windworn/state_stats.h) on states built in
// the test, whose answers are known: a uniform erosion by δ removes area·δ and is δ deep
// everywhere, windward as much as lee; an erosion of the faces looking at +x is windward in a
// wind from +x and lee in one from −x; an uneroded state has no depth and the same roughness as
// its model; eroded-through texels are counted. Then the command itself: text, JSON, and one
// line with exit code 2 on bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "test_models.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/parametric.h"
#include "windworn/state_stats.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

/// A state of `m` with displacement d0 + erosion(texel) and that much eroded (valid and gutter
/// texels alike, as the simulation's gutter refresh leaves them).
template <class Erosion>
StateData erodedState(const ModelBundle& m, Erosion erosion, nlohmann::json info = {}) {
  StateData s;
  s.step = 4;
  s.info = std::move(info);
  s.displacement = m.displacement;
  s.offset = PlanarImage(m.width, m.height, 1);
  s.eroded_total = PlanarImage(m.width, m.height, 1);
  s.deposited_total = PlanarImage(m.width, m.height, 1);
  s.eroded_through = PlanarImage(m.width, m.height, 1);
  for (size_t i = 0; i < m.displacement.pixels(); ++i) {
    const float e = float(erosion(i));
    s.displacement.data[i] += e;
    s.offset.data[i] = e;
    s.eroded_total.data[i] = e;
  }
  return s;
}

nlohmann::json windInfo(double x, double y, double z) {
  return {{"resolved", {{"wind_from_unit", {x, y, z}}}}};
}

class StateStatsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ParametricOptions o;
    o.shape = "sphere";
    o.resolution = 128;
    o.base_vertices = 2000;
    sphere_ = std::make_unique<ModelBundle>(makeParametricModel(o));
  }
  static void TearDownTestSuite() { sphere_.reset(); }
  static inline std::unique_ptr<ModelBundle> sphere_;
};

TEST_F(StateStatsTest, UniformErosionOfAFlatPatch) {
  const int size = 32;
  const double texel = 0.01, delta = 0.003;
  const ModelBundle m = testing::flatPatch(size, texel);
  StateData s = erodedState(
      m, [&](size_t) { return delta; }, windInfo(0, 0, 1));
  for (float& d : s.deposited_total.data) d = float(delta / 4);
  const StateStats r = computeStateStats(m, s);
  const double area = double(size - 4) * (size - 4) * texel * texel;  // the valid texels
  EXPECT_NEAR(r.eroded_volume, area * delta, 1e-6 * area * delta);
  EXPECT_NEAR(r.deposited_volume, area * delta / 4, 1e-6 * area * delta);
  EXPECT_NEAR(r.net_volume, -0.75 * area * delta, 1e-6 * area * delta);
  EXPECT_NEAR(r.depth_mean, delta, 1e-6);
  EXPECT_NEAR(r.depth_p99, delta, 1e-6);
  EXPECT_NEAR(r.depth_max, delta, 1e-6);
  EXPECT_EQ(r.valid_texels, size_t(size - 4) * (size - 4));
  EXPECT_EQ(r.step, 4);
  // Everything faces the wind from +z: all windward, no lee, no ratio.
  EXPECT_EQ(r.windward_vertices, r.vertices);
  EXPECT_EQ(r.lee_vertices, 0u);
  EXPECT_TRUE(std::isnan(r.windward_lee_ratio));
  EXPECT_NEAR(r.deviation_uneroded.median, 0.0, 1e-3);
  EXPECT_NEAR(r.deviation_eroded.p99, 0.0, 1e-3);
  EXPECT_LT(r.depth_roughness, 1e-3);
}

TEST_F(StateStatsTest, UniformErosionOfASphere) {
  const ModelBundle& m = *sphere_;
  const double delta = 0.01;
  const StateStats r =
      computeStateStats(m, erodedState(
                               m, [&](size_t) { return delta; }, windInfo(0.6, 0, 0.8)));
  const double area = 4 * std::numbers::pi;  // radius 1
  EXPECT_NEAR(r.eroded_volume / (area * delta), 1.0, 0.02);
  EXPECT_EQ(r.deposited_volume, 0.0);
  EXPECT_NEAR(r.depth_mean / delta, 1.0, 0.01);
  EXPECT_NEAR(r.depth_p99 / delta, 1.0, 0.01);
  EXPECT_NEAR(r.depth_max / delta, 1.0, 0.02);
  EXPECT_GT(r.windward_vertices, r.vertices / 5);
  EXPECT_GT(r.lee_vertices, r.vertices / 5);
  EXPECT_NEAR(r.windward_lee_ratio, 1.0, 0.02);
  EXPECT_NEAR(r.diagonal, 2 * std::sqrt(3.0), 0.05);
  // A uniform offset shrinks the sphere: roughness stays where it was.
  EXPECT_NEAR(r.deviation_eroded.median, r.deviation_uneroded.median,
              0.05 * r.deviation_uneroded.median + 1e-3);
  EXPECT_LT(r.depth_roughness, 0.02);
}

TEST_F(StateStatsTest, SelfIntersectionsOnlyWhenTheSurfaceCrossesItself) {
  const ModelBundle& m = *sphere_;
  const StateData uniform = erodedState(
      m, [](size_t) { return 0.01; }, windInfo(1, 0, 0));
  EXPECT_FALSE(computeStateStats(m, uniform).self_intersections_eroded.has_value());  // not asked
  const StatsOptions with{true};
  const StateStats clean = computeStateStats(m, uniform, with);
  ASSERT_TRUE(clean.self_intersections_eroded.has_value());
  EXPECT_EQ(*clean.self_intersections_uneroded, 0u);
  EXPECT_EQ(*clean.self_intersections_eroded, 0u);
  EXPECT_GT(clean.faces, 1000u);
  EXPECT_EQ(clean.reversed_faces, 0u);
  // The cap x > 0.2 (radius 1) pushed 1.6 inward lands inside-out past the centre; the band that
  // joins it to the rest crosses itself near the axis.
  const StateData folded = erodedState(
      m, [&](size_t i) { return m.original_normal.plane(0)[i] > 0.2f ? 1.6 : 0.0; },
      windInfo(1, 0, 0));
  const StateStats crossed = computeStateStats(m, folded, with);
  EXPECT_EQ(*crossed.self_intersections_uneroded, 0u);
  EXPECT_GT(*crossed.self_intersections_eroded, 10u);
  EXPECT_EQ(*clean.self_intersections_left_eroded, 0u);
  // Two sheets crossing: the export's relaxation cannot undo it, and with nothing eroded through
  // it cuts nothing, so the count of what is left says so (also without the flag).
  EXPECT_GT(*crossed.self_intersections_left_eroded, 0u);
  EXPECT_LE(*crossed.self_intersections_left_eroded, *crossed.self_intersections_eroded);
  EXPECT_EQ(crossed.export_folds.pairs_found, *crossed.self_intersections_eroded);
  EXPECT_EQ(computeStateStats(m, folded).export_folds.pairs_left,
            *crossed.self_intersections_left_eroded);
  EXPECT_EQ(clean.export_folds.pairs_found, 0u);
  // The band where the push jumps from 0 to 1.6 is folded along one axis: its faces are turned
  // over. The cap itself passed the centre along both of its axes (the map is -0.6 times the
  // sphere there), which keeps its faces' orientation.
  EXPECT_GT(crossed.reversed_faces, 50u);
  EXPECT_LT(crossed.reversed_faces, crossed.faces / 10);
  EXPECT_TRUE(stateStatsJson(crossed).contains("self_intersections"));
}

TEST_F(StateStatsTest, ErosionFacingTheWindIsWindward) {
  const ModelBundle& m = *sphere_;
  const double delta = 0.01, epsilon = 1e-4;
  // Texels whose surface looks at +x lose δ, the rest ε.
  auto facing_x = [&](size_t i) { return m.original_normal.plane(0)[i] > 0.5f ? delta : epsilon; };
  const StateStats from_x = computeStateStats(m, erodedState(m, facing_x, windInfo(1, 0, 0)));
  EXPECT_GT(from_x.windward_lee_ratio, 20.0);
  EXPECT_NEAR(from_x.lee_mean_depth, epsilon, 0.1 * epsilon);
  EXPECT_GT(from_x.windward_mean_depth, 0.8 * delta);
  // The wind from −x, recorded only as the scene's (not unit) vector.
  nlohmann::json scene_only = {{"scene", {{"wind", {{"from", {-3.0, 0.0, 0.0}}}}}}};
  const StateStats from_minus_x = computeStateStats(m, erodedState(m, facing_x, scene_only));
  ASSERT_TRUE(from_minus_x.wind_from.has_value());
  EXPECT_NEAR((*from_minus_x.wind_from)[0], -1.0, 1e-12);
  EXPECT_LT(from_minus_x.windward_lee_ratio, 0.05);
  EXPECT_NEAR(from_minus_x.windward_lee_ratio * from_x.windward_lee_ratio, 1.0, 0.05);
  // Depth and volume do not depend on the wind.
  EXPECT_EQ(from_minus_x.depth_mean, from_x.depth_mean);
  EXPECT_EQ(from_minus_x.eroded_volume, from_x.eroded_volume);
  // No wind recorded: no ratio.
  const StateStats windless = computeStateStats(m, erodedState(m, facing_x));
  EXPECT_FALSE(windless.wind_from.has_value());
  EXPECT_TRUE(std::isnan(windless.windward_lee_ratio));
}

TEST_F(StateStatsTest, UnerodedStateHasNoDepthAndItsModelsRoughness) {
  const ModelBundle& m = *sphere_;
  StateData s = erodedState(
      m, [](size_t) { return 0.0; }, windInfo(1, 0, 0));
  s.info["substeps"] = 40;
  s.info["substeps_per_step"] = 10;
  const StateStats r = computeStateStats(m, s);
  EXPECT_EQ(r.eroded_volume, 0.0);
  EXPECT_EQ(r.net_volume, 0.0);
  EXPECT_EQ(r.depth_mean, 0.0);
  EXPECT_EQ(r.depth_max, 0.0);
  EXPECT_EQ(r.windward_mean_depth, 0.0);
  EXPECT_TRUE(std::isnan(r.windward_lee_ratio));  // 0 / 0
  EXPECT_TRUE(std::isnan(r.depth_roughness));     // no depth to compare with
  EXPECT_EQ(r.deviation_eroded.median, r.deviation_uneroded.median);
  EXPECT_EQ(r.deviation_eroded.p99, r.deviation_uneroded.p99);
  EXPECT_GT(r.deviation_uneroded.median, 0.0);  // a sphere's normals turn
  EXPECT_LT(r.deviation_uneroded.p99, 5.0);     // ... by little over one ring
  EXPECT_EQ(r.substeps, 40);
  EXPECT_EQ(r.substeps_per_step, 10);
  EXPECT_EQ(r.eroded_through_texels, 0u);
  const nlohmann::json j = stateStatsJson(r);
  EXPECT_TRUE(j["windward_lee_ratio"].is_null());
  EXPECT_EQ(j["substeps"], 40);
  EXPECT_EQ(j["depth"]["mean"], 0.0);
}

TEST_F(StateStatsTest, NoiseIsRough) {
  const ModelBundle& m = *sphere_;
  // A checkerboard of 0 and δ: rough at texel scale, in depth and in normals.
  const double delta = 0.004;
  auto checker = [&](size_t i) {
    const size_t x = i % size_t(m.width), y = i / size_t(m.width);
    return (x + y) % 2 ? delta : 0.0;
  };
  const StateStats r = computeStateStats(m, erodedState(m, checker, windInfo(1, 0, 0)));
  EXPECT_GT(r.depth_roughness, 0.2);
  EXPECT_GT(r.deviation_eroded.median, 2 * r.deviation_uneroded.median);
  EXPECT_GT(r.deviation_eroded.p99, r.deviation_uneroded.p99);
  EXPECT_GT(r.depth_max, r.depth_mean);
  EXPECT_NEAR(r.windward_lee_ratio, 1.0, 0.2);
}

TEST_F(StateStatsTest, ErodedThroughTexelsAreCountedOnValidTexelsOnly) {
  const ModelBundle m = testing::flatPatch(24);
  StateData s = erodedState(m, [](size_t) { return 0.001; });
  s.eroded_through.at(0, 5, 5) = 1.0f;
  s.eroded_through.at(0, 6, 5) = 0.75f;
  s.eroded_through.at(0, 7, 5) = 0.5f;  // not above 0.5
  s.eroded_through.at(0, 0, 0) = 1.0f;  // a gutter texel
  EXPECT_EQ(computeStateStats(m, s).eroded_through_texels, 2u);
  EXPECT_EQ(computeStateStats(m, s).detached_texels, 0u);
  s.eroded_through.at(0, 8, 5) = 2.0f;  // fell away with its piece
  EXPECT_EQ(computeStateStats(m, s).eroded_through_texels, 3u);
  EXPECT_EQ(computeStateStats(m, s).detached_texels, 1u);
  s.eroded_through = PlanarImage();  // an in-memory state without the map
  EXPECT_EQ(computeStateStats(m, s).eroded_through_texels, 0u);
  s.eroded_total = PlanarImage(8, 8, 1);
  EXPECT_THROW(computeStateStats(m, s), InputError);
}

// The command.
class StatsCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>("stats");
    ParametricOptions o;
    o.shape = "torus";
    o.resolution = 128;
    o.base_vertices = 2000;
    const ModelBundle m = makeParametricModel(o);
    writeModelBundle(*tmp_ / "model", m);
    StateData s = erodedState(
        m, [](size_t) { return 0.002; }, windInfo(-1, 0, 0));
    s.info["substeps"] = 12;
    for (size_t i = 0; i < m.valid.size(); ++i)
      if (m.valid[i] && i % 997 == 0) s.eroded_through.data[i] = 1.0f;
    writeStateBundle(*tmp_ / "state", m, s, {});
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  static test::CliResult run(const std::string& args) {
    return test::runCommand(tmp_->path(), args);
  }
  static inline std::unique_ptr<test::TempDir> tmp_;
};

TEST_F(StatsCommand, PrintsTheFiguresAsTextAndJson) {
  const fs::path state = *tmp_ / "state";
  const test::CliResult text = run("stats " + state.string());
  ASSERT_EQ(text.code, 0) << text.log;
  for (const char* label :
       {"eroded volume", "deposited volume", "net volume change", "depth mean", "depth p99",
        "depth max", "windward/lee depth ratio", "normal deviation median, uneroded",
        "normal deviation p99, eroded", "normal deviation p99, export",
        "folds untangled by the export", "depth roughness", "texels eroded through", "sub-steps",
        "sub-steps per step", "step", "model", "wind from"})
    EXPECT_NE(text.log.find(std::string("\n") + label + " "), std::string::npos) << label;
  EXPECT_NE(text.log.find("model units³"), std::string::npos);
  EXPECT_NE(text.log.find("builtin:torus"), std::string::npos) << text.log;

  const test::CliResult js = run("stats --json " + state.string());
  ASSERT_EQ(js.code, 0) << js.log;
  const nlohmann::json j = nlohmann::json::parse(js.log);
  EXPECT_EQ(j["state"], state.string());
  EXPECT_EQ(j["step"], 4);
  EXPECT_EQ(j["substeps"], 12);
  EXPECT_TRUE(j["substeps_per_step"].is_null());
  EXPECT_NEAR(j["depth"]["mean"].get<double>(), 0.002, 1e-4);
  EXPECT_NEAR(j["windward_lee_ratio"].get<double>(), 1.0, 0.05);
  EXPECT_GT(j["eroded_through_texels"].get<int>(), 0);
  EXPECT_EQ(j["wind_from"], nlohmann::json({-1.0, 0.0, 0.0}));
  // The text's figures are the JSON's.
  EXPECT_NE(text.log.find(fmt::format("{} of {} valid texels", j["eroded_through_texels"].dump(),
                                      j["valid_texels"].dump())),
            std::string::npos)
      << text.log;
  EXPECT_FALSE(j.contains("self_intersections"));  // only when asked for

  const test::CliResult checked = run("stats --json --self-intersections " + state.string());
  ASSERT_EQ(checked.code, 0) << checked.log;
  const nlohmann::json c = nlohmann::json::parse(checked.log);
  EXPECT_EQ(c["self_intersections"]["uneroded"], 0);
  EXPECT_EQ(c["self_intersections"]["eroded"], 0);  // a uniform 0.002, with holes
  EXPECT_EQ(c["self_intersections"]["eroded_left"], 0);
  EXPECT_EQ(c["export_folds"]["pairs_found"], 0);
  // The export's surface has holes: its vertices' one-ring is that of the faces kept.
  EXPECT_GE(c["normal_deviation_deg"]["export"]["p99"].get<double>(), 0.0);
}

TEST_F(StatsCommand, BadInputIsOneLineAndExitTwo) {
  const fs::path dir = tmp_->path();
  test::expectInputError(run("stats " + (dir / "nope").string()),
                         (dir / "nope").string() + ": no such bundle");
  const fs::path file = test::writeText(dir / "file.txt", "not a bundle\n");
  test::expectInputError(run("stats " + file.string()), file.string() + ": not a bundle directory");
  test::expectInputError(run("stats " + (dir / "model").string()),
                         (dir / "model").string() + ": is a model bundle, not a state");
  // A corrupt state map: the reader names it.
  const fs::path corrupt = dir / "corrupt";
  fs::remove_all(corrupt);
  fs::copy(dir / "state", corrupt, fs::copy_options::recursive);
  {
    std::fstream f(corrupt / "state/eroded_total.exr",
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(300);
    f.put('\x5a');
  }
  test::expectInputError(run("stats " + corrupt.string()),
                         (corrupt / "state/eroded_total.exr").string() + ": checksum mismatch");
  // A truncated state.json.
  const fs::path truncated = dir / "truncated";
  fs::remove_all(truncated);
  fs::copy(dir / "state", truncated, fs::copy_options::recursive);
  fs::resize_file(truncated / "state.json", 20);
  test::expectInputError(run("stats " + truncated.string()),
                         (truncated / "state.json").string() + ": not valid JSON");
  test::expectInputError(run("stats"), "state");
}

}  // namespace
}  // namespace windworn
