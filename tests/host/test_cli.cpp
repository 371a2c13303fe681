// The windworn executable running simulations: states, profiles and traces, resume after a
// killed run, an output that cannot be written, the OpenCL device selection and `info`.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "windworn/bundle.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

class Cli : public test::CliSuite<Cli> {
 protected:
  /// Runs `prefix EXECUTABLE ARGS` through the shell (environment variables, other front ends).
  static test::CliResult runWith(const std::string& prefix, const std::string& executable,
                                 const std::string& args) {
    const fs::path log = dir / "windworn.log";
    const int code =
        test::runShell(fmt::format("{} {} {} > '{}' 2>&1", prefix, executable, args, log.string()));
    return {code, test::readText(log)};
  }
};

TEST_F(Cli, SimulateWritesStateProfileAndTrace) {
  const fs::path state = dir / "state-ok";
  const test::CliResult r = run(fmt::format(
      "simulate {} -o {} --steps 3 --dump-maps --profile {} --trace {} "
      "--json -q",
      model.string(), state.string(), (dir / "p.json").string(), (dir / "t.json").string()));
  ASSERT_EQ(r.code, 0) << r.log;
  EXPECT_EQ(nlohmann::json::parse(r.log)["step"], 3);
  for (const char* f : {"state.json", "state/displacement.exr", "state/offset.exr",
                        "maps/displacement.exr", "maps/erosion.exr", "maps/normal.exr",
                        "maps/mean_curvature.exr", "maps/curvature.exr", "manifest.json"})
    EXPECT_TRUE(fs::exists(state / f)) << f;
  std::ifstream pin(dir / "p.json");
  const nlohmann::json profile = nlohmann::json::parse(pin);
  std::ifstream sin(state / "state.json");
  const nlohmann::json info = nlohmann::json::parse(sin);
  const int substeps = info["substeps_per_step"].get<int>();
  const int updates = info["curvature_updates_per_step"].get<int>();
  EXPECT_EQ(info["substeps"].get<int>(), 3 * substeps);
  std::map<std::string, nlohmann::json> kernels;
  for (const auto& k : profile["kernels"]) kernels[k["name"]] = k;
  for (const char* k : {"erosion_height", "write_erosion", "lowpass", "add_erosion",
                        "update_normals", "update_curvature"}) {
    ASSERT_TRUE(kernels.count(k)) << k;
    const bool geometry = k[0] == 'u';  // the curvature follows the surface less often
    EXPECT_EQ(kernels[k]["count"], 3 * (geometry ? updates : substeps)) << k;
    EXPECT_GT(kernels[k]["total_ms"].get<double>(), 0.0);
    EXPECT_LE(kernels[k]["min_ms"].get<double>(), kernels[k]["mean_ms"].get<double>());
    EXPECT_LE(kernels[k]["mean_ms"].get<double>(), kernels[k]["max_ms"].get<double>());
  }
  EXPECT_EQ(kernels["refresh_gutters"]["count"], 6 * substeps);
  std::ifstream tin(dir / "t.json");
  const nlohmann::json trace = nlohmann::json::parse(tin);
  size_t launches = 0;
  for (const auto& [name, k] : kernels) launches += k["count"].get<size_t>();
  ASSERT_EQ(trace["traceEvents"].size(), launches);
  EXPECT_EQ(trace["traceEvents"][0]["ph"], "X");
  // The state is a valid input again and continues the step count.
  const test::CliResult again = run(fmt::format("simulate {} -o {} --steps 2 --json -q",
                                                state.string(), (dir / "state-ok2").string()));
  ASSERT_EQ(again.code, 0) << again.log;
  EXPECT_EQ(nlohmann::json::parse(again.log)["step"], 5);
}

TEST_F(Cli, ResumeAfterAKilledRunIsBitIdentical) {
  ASSERT_EQ(
      run(fmt::format("simulate {} -o {} --steps 6 -q", model.string(), (dir / "whole").string()))
          .code,
      0);
  const fs::path part = dir / "part";
  const test::CliResult killed =
      runWith("", WINDWORN_ABORT_EXE,
              fmt::format("5 simulate {} -o {} --steps 6 --checkpoint 2 -q", model.string(),
                          part.string()));
  EXPECT_NE(killed.code, 0) << killed.log;
  ASSERT_TRUE(fs::exists(part / "state.json"));
  const ModelBundle m = readModelBundle(part);
  EXPECT_EQ(readState(part, m).step, 4);  // the last complete checkpoint
  const test::CliResult resumed = run(
      fmt::format("simulate {} -o {} --steps 6 --resume --json -q", model.string(), part.string()));
  ASSERT_EQ(resumed.code, 0) << resumed.log;
  EXPECT_EQ(nlohmann::json::parse(resumed.log)["steps_run"], 2);
  const StateData a = readState(dir / "whole", m), b = readState(part, m);
  EXPECT_EQ(b.step, 6);
  EXPECT_EQ(0, std::memcmp(a.offset.data.data(), b.offset.data.data(),
                           a.offset.data.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(a.displacement.data.data(), b.displacement.data.data(),
                           a.displacement.data.size() * sizeof(float)));
  // Resuming with another scene is refused.
  const fs::path other = test::writeText(dir / "other.toml", "[wind]\nfrom = [0, 1, 0]\n");
  test::expectInputError(run(fmt::format("simulate {} -o {} --scene {} --resume -q", model.string(),
                                         part.string(), other.string())),
                         "cannot resume");
}

TEST_F(Cli, ShippedExecutableHasNoAbortSwitch) {
  // The fault injection of the resume test lives in a test-only front end; the environment
  // variable an earlier build read is ignored.
  const fs::path out = dir / "not-aborted";
  const test::CliResult r =
      runWith("WINDWORN_TEST_ABORT_AFTER_STEP=1", WINDWORN_EXE,
              fmt::format("simulate {} -o {} --steps 2 --json -q", model.string(), out.string()));
  ASSERT_EQ(r.code, 0) << r.log;
  EXPECT_EQ(nlohmann::json::parse(r.log)["step"], 2);
}

TEST_F(Cli, UnwritableOutputIsAnInputError) {
  test::expectInputError(
      run(fmt::format("simulate {} -o /nonexistent/dir/state -q", model.string())),
      "/nonexistent/dir/state");
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(Cli, BadOpenClDeviceSelectionExitsTwo) {
  const std::string args =
      fmt::format("simulate {} -o {} --steps 1 -q", model.string(), (dir / "never").string());
  for (const char* selection : {"no-such-platform", "Portable:99", "Portable:first"})
    test::expectInputError(
        runWith(fmt::format("WINDWORN_CL_DEVICE='{}'", selection), WINDWORN_EXE, args),
        std::string("WINDWORN_CL_DEVICE: '") + selection + "'");
  EXPECT_FALSE(fs::exists(dir / "never"));
}

TEST_F(Cli, InfoListsTheOpenClDevice) {
  const fs::path out = dir / "info.json";
  const int code =
      test::runShell(fmt::format("{} info --json > '{}' 2>/dev/null", WINDWORN_EXE, out.string()));
  ASSERT_EQ(code, 0);
  const nlohmann::json j = nlohmann::json::parse(test::readText(out));
  ASSERT_FALSE(j["opencl"].empty());
  EXPECT_FALSE(j["opencl"][0]["device"].get<std::string>().empty());
}

}  // namespace
}  // namespace windworn
