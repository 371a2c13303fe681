// `windworn bench --corpus DIR` on a folder written here: every mesh file under it (nested
// folders included, other files skipped) gets one JSON line with its outcome (a sphere meets the
// bars, a single triangle is a clear error, a mesh past --timeout is "other"), seconds and the
// child's peak memory, then a summary with the counts; flags of the sweep without --corpus are
// refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "test_meshes.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

void writeSphere(const fs::path& file) {
  const TriMesh s = testing::icosphere(2, 1.0);
  std::ofstream out(file);
  out << "OFF\n" << s.positions.size() << " " << s.faces.size() << " 0\n";
  for (const auto& p : s.positions) out << p[0] << " " << p[1] << " " << p[2] << "\n";
  for (const auto& f : s.faces) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
}

std::vector<nlohmann::json> jsonLines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty() && l[0] == '{') lines.push_back(nlohmann::json::parse(l));
  return lines;
}

TEST(CorpusBench, OneLinePerMeshFileAndASummary) {
  const test::TempDir dir("corpus-bench");
  const fs::path meshes = dir / "meshes";
  fs::create_directories(meshes / "nested");
  writeSphere(meshes / "nested" / "sphere.OFF");
  test::writeText(meshes / "triangle.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  test::writeText(meshes / "notes.txt", "not a mesh\n");
  const fs::path out = dir / "sweep.jsonl";
  ASSERT_EQ(test::runShell(std::string(WINDWORN_EXE) + " bench --corpus " + meshes.string() +
                           " --resolution 128 --timeout 300 > " + out.string() + " 2> " +
                           (dir / "log.txt").string()),
            0)
      << test::readText(dir / "log.txt");
  const std::vector<nlohmann::json> lines = jsonLines(test::readText(out));
  ASSERT_EQ(lines.size(), 3u) << test::readText(out);
  std::map<std::string, nlohmann::json> by_file;
  for (size_t i = 0; i + 1 < lines.size(); ++i) by_file[lines[i]["file"]] = lines[i];
  ASSERT_EQ(by_file.count("nested/sphere.OFF"), 1u);
  ASSERT_EQ(by_file.count("triangle.off"), 1u);
  const nlohmann::json& sphere = by_file["nested/sphere.OFF"];
  EXPECT_EQ(sphere["outcome"], "meets_bars") << sphere.dump();
  EXPECT_EQ(sphere["exit"], 0);
  EXPECT_GT(sphere["seconds"].get<double>(), 0.0);
  EXPECT_GT(sphere["peak_rss_mb"].get<double>(), 10.0);  // a real child's ru_maxrss
  EXPECT_GT(sphere["cpu_seconds"].get<double>(), 0.0);
  EXPECT_LE(sphere["metrics"]["hausdorff_rel"].get<double>(), 0.005);
  EXPECT_EQ(sphere["metrics"]["attempts"], 1);
  EXPECT_EQ(sphere["metrics"]["turned_over_faces"], 0);  // what the bake repaired: nothing
  EXPECT_EQ(sphere["metrics"]["direction_repair_rounds"], 0);
  const nlohmann::json& tri = by_file["triangle.off"];
  EXPECT_EQ(tri["outcome"], "clear_error");
  EXPECT_EQ(tri["exit"], 2);
  EXPECT_NE(tri["error"].get<std::string>().find("triangle.off: "), std::string::npos);
  const nlohmann::json& summary = lines.back();
  EXPECT_EQ(summary["bench"], "corpus_summary");
  EXPECT_EQ(summary["meshes"], 2);
  EXPECT_EQ(summary["meets_bars"], 1);
  EXPECT_EQ(summary["clear_error"], 1);
  EXPECT_EQ(summary["other"], 0);
}

TEST(CorpusBench, AMeshPastTheTimeoutIsKilledAndCountedAsOther) {
  const test::TempDir dir("corpus-timeout");
  const fs::path meshes = dir / "meshes";
  fs::create_directories(meshes);
  writeSphere(meshes / "sphere.off");
  const test::CliResult r = test::runCommand(
      dir, "bench --corpus " + meshes.string() + " --resolution 64 --timeout 0.05");
  ASSERT_EQ(r.code, 0) << r.log;
  const std::vector<nlohmann::json> lines = jsonLines(r.log);
  ASSERT_EQ(lines.size(), 2u) << r.log;
  EXPECT_EQ(lines[0]["outcome"], "other");
  EXPECT_NE(lines[0]["error"].get<std::string>().find("timeout"), std::string::npos);
  EXPECT_LT(lines[0]["seconds"].get<double>(), 5.0);
  EXPECT_EQ(lines[1]["other"], 1);
}

// --jobs runs meshes side by side (every mesh still gets its line); --resume reports the meshes
// an earlier sweep's output names from it (the edited line comes back as written) and runs the
// rest.
TEST(CorpusBench, JobsRunSideBySideAndResumeSkipsWhatWasSwept) {
  const test::TempDir dir("corpus-jobs");
  const fs::path meshes = dir / "meshes";
  fs::create_directories(meshes);
  writeSphere(meshes / "a.off");
  writeSphere(meshes / "b.off");
  test::writeText(meshes / "c.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const test::CliResult r = test::runCommand(
      dir, "bench --corpus " + meshes.string() + " --resolution 128 --timeout 300 --jobs 2");
  ASSERT_EQ(r.code, 0) << r.log;
  const std::vector<nlohmann::json> lines = jsonLines(r.log);
  ASSERT_EQ(lines.size(), 4u) << r.log;
  std::map<std::string, std::string> outcome;
  for (size_t i = 0; i + 1 < lines.size(); ++i) outcome[lines[i]["file"]] = lines[i]["outcome"];
  EXPECT_EQ(outcome,
            (std::map<std::string, std::string>{
                {"a.off", "meets_bars"}, {"b.off", "meets_bars"}, {"c.off", "clear_error"}}));
  EXPECT_EQ(lines.back()["meets_bars"], 2);

  // An earlier sweep that covered a.off (its line edited to say so) and c.off.
  std::string earlier;
  for (size_t i = 0; i + 1 < lines.size(); ++i) {
    nlohmann::json l = lines[i];
    if (l["file"] == "b.off") continue;
    if (l["file"] == "a.off") l["outcome"] = "other";
    earlier += l.dump() + "\n";
  }
  test::writeText(dir / "earlier.jsonl", earlier);
  const test::CliResult again = test::runCommand(
      dir, "bench --corpus " + meshes.string() + " --resolution 128 --timeout 300 --resume " +
               (dir / "earlier.jsonl").string());
  ASSERT_EQ(again.code, 0) << again.log;
  const std::vector<nlohmann::json> resumed = jsonLines(again.log);
  ASSERT_EQ(resumed.size(), 4u) << again.log;
  const nlohmann::json& summary = resumed.back();
  EXPECT_EQ(summary["other"], 1);       // a.off, from the earlier output
  EXPECT_EQ(summary["meets_bars"], 1);  // b.off, run now
  EXPECT_EQ(summary["clear_error"], 1);
  test::expectInputError(test::runCommand(dir, "bench --corpus " + meshes.string() + " --resume " +
                                                   (dir / "none.jsonl").string()),
                         "none.jsonl: cannot open the earlier sweep's output");
}

TEST(CorpusBench, SweepFlagsNeedACorpus) {
  const test::TempDir dir("corpus-flags");
  test::expectInputError(test::runCommand(dir, "bench --resolution 256"),
                         "--resolution: applies to --corpus only");
  test::expectInputError(test::runCommand(dir, "bench --corpus " + (dir / "none").string()),
                         "none: not a directory");
}

}  // namespace
}  // namespace windworn
