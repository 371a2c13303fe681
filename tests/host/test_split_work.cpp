// Work split into pieces without a scheduler: step frame ranges of `simulate` and `run`, and a
// sweep run shard by shard, resumed after an interruption and gathered. Every piece must add up
// to exactly (byte for byte) what one run makes; a dropped shard must show.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "tree_compare.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

class SplitWork : public test::CliSuite<SplitWork> {
 protected:
  static fs::path sweepFile() { return test::writeSmallSweep(dir / "sweep.toml", model); }
  static nlohmann::json json(const test::CliResult& r) {
    return nlohmann::json::parse(r.log.substr(r.log.find('{')));
  }
  static std::string join(const std::vector<std::string>& lines) {
    std::string s;
    for (const std::string& l : lines) s += l + "\n";
    return s;
  }
};

TEST_F(SplitWork, StepFrameRangesRenderOnlyTheirFramesIdenticalToAFullRun) {
  const fs::path full = dir / "steps-full", part = dir / "steps-part";
  const std::string args = fmt::format("simulate {} --steps 4 --frame-size 64 -q", model.string());
  ASSERT_EQ(run(fmt::format("{} -o {}/state --frames {}", args, full.string(), full.string())).code,
            0);
  const test::CliResult r = run(fmt::format("{} -o {}/state --frames {} --frame-range 2-4:2", args,
                                            part.string(), part.string()));
  ASSERT_EQ(r.code, 0) << r.log;
  // Every step ran (the state is the full run's), only steps 2 and 4 were rendered.
  EXPECT_EQ(test::treeFiles(part, {"state"}),
            (std::set<std::string>{"step.0002.png", "step.0004.png"}));
  for (const char* f : {"step.0002.png", "step.0004.png"})
    EXPECT_EQ(test::fileBytes(part / f), test::fileBytes(full / f)) << f;
  EXPECT_TRUE(test::treeDifferences(full / "state", part / "state").empty())
      << join(test::treeDifferences(full / "state", part / "state"));

  // `run --frames` the same way, with its turntable size and count from the flags.
  const fs::path scene = test::writeText(
      dir / "run.toml", fmt::format("model = \"{}\"\n[simulation]\nsteps = 3\n", model.string()));
  const fs::path run_full = dir / "run-full", run_part = dir / "run-part";
  const std::string run_args = fmt::format("run {} --frame-size 64 --turntable 2", scene.string());
  ASSERT_EQ(run(fmt::format("{} -o {}", run_args, run_full.string())).code, 0);
  const test::CliResult rr = run(fmt::format("{} -o {} --frames 3", run_args, run_part.string()));
  ASSERT_EQ(rr.code, 0) << rr.log;
  EXPECT_FALSE(fs::exists(run_part / "step.0001.png"));
  EXPECT_FALSE(fs::exists(run_part / "step.0002.png"));
  for (const char* f : {"step.0003.png", "turntable.0001.png", "turntable.0002.png"})
    EXPECT_EQ(test::fileBytes(run_part / f), test::fileBytes(run_full / f)) << f;
}

TEST_F(SplitWork, ShardsResumeAndAddUpToOneRun) {
  const fs::path sweep = sweepFile();
  const fs::path one = dir / "sweep-one", shards = dir / "sweep-shards";
  const test::CliResult all =
      run(fmt::format("sweep {} -o {} -q --json", sweep.string(), one.string()));
  ASSERT_EQ(all.code, 0) << all.log;
  EXPECT_EQ(json(all)["ran"], 4);
  for (const char* f : {"index.json", "index.csv", "contact_sheet.png", "runs/0003/scene.toml",
                        "runs/0003/step.0002.png", "runs/0003/state/state.json",
                        "runs/0003/complete.json", "runs/0000/step.0001.png"})
    EXPECT_TRUE(fs::exists(one / f)) << f;
  // Row-major grid, the last axis fastest; labels from the sweep or the values.
  EXPECT_EQ(test::readText(one / "index.csv"),
            "run,dir,wind.from,simulation.steps,step,final_frame\n"
            "0,runs/0000,left,1,1,runs/0000/step.0001.png\n"
            "1,runs/0001,left,2,2,runs/0001/step.0002.png\n"
            "2,runs/0002,above,1,1,runs/0002/step.0001.png\n"
            "3,runs/0003,above,2,2,runs/0003/step.0002.png\n");
  std::ifstream index_in(one / "index.json");
  const nlohmann::json index = nlohmann::json::parse(index_in);
  EXPECT_EQ(index["runs"][2]["values"]["wind.from"], nlohmann::json::parse("[0.0, 1.0, 0.0]"));
  EXPECT_NE(test::readText(one / "runs/0002/scene.toml").find("from = [ 0.0, 1.0, 0.0 ]"),
            std::string::npos)
      << test::readText(one / "runs/0002/scene.toml");

  // Shards 0 and 2 of 3 only: gathering refuses, and the union check sees the missing runs.
  for (const char* s : {"0/3", "2/3"}) {
    const test::CliResult r =
        run(fmt::format("sweep {} -o {} --shard {} -q --json", sweep.string(), shards.string(), s));
    ASSERT_EQ(r.code, 0) << r.log;
    EXPECT_FALSE(json(r)["gathered"].get<bool>());
  }
  test::expectInputError(
      run(fmt::format("sweep {} -o {} --gather -q", sweep.string(), shards.string())),
      "sweep incomplete: 1 of 4 runs not done (runs/0001)");
  const std::vector<std::string> dropped = test::treeDifferences(one, shards, {"windworn.log"});
  EXPECT_FALSE(dropped.empty());
  EXPECT_NE(join(dropped).find("missing: runs/0001/complete.json"), std::string::npos)
      << join(dropped);
  EXPECT_NE(join(dropped).find("missing: index.json"), std::string::npos) << join(dropped);

  // Shard 1 interrupted: its first run has files but no marker; a re-queued shard redoes it.
  fs::create_directories(shards / "runs/0001");
  test::writeText(shards / "runs/0001/step.0002.png", "half-written");
  const test::CliResult resumed =
      run(fmt::format("sweep {} -o {} --shard 1/3 -q --json", sweep.string(), shards.string()));
  ASSERT_EQ(resumed.code, 0) << resumed.log;
  EXPECT_EQ(json(resumed)["ran"], 1);
  // A shard whose runs are complete does nothing.
  const test::CliResult again =
      run(fmt::format("sweep {} -o {} --shard 0/3 -q --json", sweep.string(), shards.string()));
  EXPECT_EQ(json(again)["ran"], 0);
  EXPECT_EQ(json(again)["skipped"], 2);
  ASSERT_EQ(run(fmt::format("sweep {} -o {} --gather -q", sweep.string(), shards.string())).code,
            0);
  const std::vector<std::string> diffs = test::treeDifferences(one, shards, {"windworn.log"});
  EXPECT_TRUE(diffs.empty()) << join(diffs);
}

}  // namespace
}  // namespace windworn
