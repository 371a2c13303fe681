// Split work on a real Slurm: a one-node cluster on this machine (scripts/slurm-local.sh:
// munged, slurmctld and slurmd in a temporary directory), a sweep and a split turntable
// submitted with --slurm --submit --wait, and every output compared byte for byte with the same
// work run on one machine without Slurm. Skipped, with the reason, where the cluster cannot run
// (not root, packages missing).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "tree_compare.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

const std::string kScript = std::string(WINDWORN_SOURCE_DIR) + "/scripts/slurm-local.sh";

class Slurm : public test::CliSuite<Slurm> {
 protected:
  inline static std::string unavailable;  // why the cluster did not start; empty when it did
  inline static fs::path cluster;

  static void SetUpTestSuite() {
    CliSuite::SetUpTestSuite();
    cluster = dir / "cluster";
    const fs::path log = dir / "slurm-local.log";
    if (test::runShell(fmt::format("'{}' start '{}' > '{}' 2>&1", kScript, cluster.string(),
                                   log.string())) != 0) {
      unavailable = test::readText(log);
      if (unavailable.empty()) unavailable = "scripts/slurm-local.sh start failed";
      return;
    }
    ::setenv("SLURM_CONF", (cluster / "slurm.conf").c_str(), 1);  // for sbatch in windworn
  }
  // Always, also after failures: the daemons must not outlive the test.
  static void TearDownTestSuite() {
    test::runShell(fmt::format("'{}' stop '{}' > /dev/null 2>&1", kScript, cluster.string()));
    CliSuite::TearDownTestSuite();
  }
  void SetUp() override {
    if (!unavailable.empty()) GTEST_SKIP() << "no local Slurm cluster: " << unavailable;
  }

  /// Runs `windworn ARGS --submit --wait --json` and checks the submission.
  static void submit(const std::string& args) {
    const test::CliResult r = run(args + " --submit --wait --json");
    ASSERT_EQ(r.code, 0) << r.log;
    const nlohmann::json j = nlohmann::json::parse(r.log.substr(r.log.find('{')));
    EXPECT_FALSE(j["array_job"].get<std::string>().empty()) << r.log;
    EXPECT_FALSE(j["gather_job"].get<std::string>().empty()) << r.log;
  }
  static void expectSameTrees(const fs::path& one, const fs::path& farm) {
    const std::vector<std::string> diffs = test::treeDifferences(one, farm, {"slurm"});
    std::string list;
    for (const std::string& d : diffs) list += d + "\n";
    EXPECT_TRUE(diffs.empty()) << list << "logs: " << (farm / "slurm" / "logs").string();
  }
};

TEST_F(Slurm, SweepArrayJobEqualsOneMachine) {
  const fs::path sweep = test::writeSmallSweep(dir / "sweep.toml", model);
  const fs::path one = dir / "sweep-one", farm = dir / "sweep-farm";
  ASSERT_EQ(run(fmt::format("sweep {} -o {} -q", sweep.string(), one.string())).code, 0);
  submit(fmt::format("sweep {} -o {} --slurm --tasks 3 --cpus-per-task 1 --time 00:10:00",
                     sweep.string(), farm.string()));
  const std::string script = test::readText(farm / "slurm" / "array.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=0-2\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=1\n"), std::string::npos) << script;
  EXPECT_NE(script.find("--shard \"$SLURM_ARRAY_TASK_ID/3\""), std::string::npos) << script;
  for (const char* log : {"task.0.log", "task.1.log", "task.2.log", "gather.log"})
    EXPECT_TRUE(fs::exists(farm / "slurm" / "logs" / log)) << log;
  expectSameTrees(one, farm);
}

TEST_F(Slurm, SplitTurntableEqualsOneMachine) {
  const fs::path one = dir / "turntable-one", farm = dir / "turntable-farm";
  const std::string args = fmt::format("render {} --turntable 6 --size 64x64", model.string());
  ASSERT_EQ(run(fmt::format("{} -o {} -q", args, one.string())).code, 0);
  submit(fmt::format("{} -o {} --slurm --tasks 4", args, farm.string()));
  const std::string script = test::readText(farm / "slurm" / "array.sbatch");
  EXPECT_NE(script.find("ranges=(1-2 3-4 5 6)"), std::string::npos) << script;
  EXPECT_TRUE(fs::exists(farm / "contact_sheet.png"));
  if (test::runShell("command -v ffmpeg > /dev/null") == 0) {  // the gather step's video
    EXPECT_TRUE(fs::exists(farm / "turntable.mp4"));
  }
  expectSameTrees(one, farm);
}

}  // namespace
}  // namespace windworn
