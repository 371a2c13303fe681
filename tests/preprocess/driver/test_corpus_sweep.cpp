// The whole libcgal-demo corpus (WINDWORN_CORPUS_DIR, every surface mesh, extracted at configure
// time) through `windworn bench --corpus` at 512^2: no mesh crashes, times out, or exits 0 while
// missing a bar; every clear error is an input with no surface to wrap (a point set, a single
// planar patch, fewer than 4 faces) or bars the retries could not meet, named in its one line;
// most meshes meet the bars. Label corpus_full: hours on 2 cores, so not in the release preset's
// run (`ctest --preset corpus`).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "temp_dir.h"

#ifndef WINDWORN_CORPUS_DIR
#define WINDWORN_CORPUS_DIR ""
#endif

namespace windworn {
namespace {
namespace fs = std::filesystem;

TEST(CorpusSweep, EveryMeshMeetsTheBarsOrGivesAClearError) {
  const fs::path meshes = fs::path(WINDWORN_CORPUS_DIR) / "data" / "meshes";
  if (!fs::is_directory(meshes)) GTEST_SKIP() << meshes << " not found";
  const test::TempDir dir("corpus-sweep");
  const fs::path lines = dir / "sweep.jsonl";
  ASSERT_EQ(test::runShell(std::string(WINDWORN_EXE) + " bench --corpus " + meshes.string() +
                           " --resolution 512 --timeout 900 > " + lines.string() + " 2> " +
                           (dir / "log.txt").string()),
            0);
  std::ifstream in(lines);
  size_t seen = 0, met = 0;
  bool summary = false;
  for (std::string text; std::getline(in, text);) {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j["bench"] == "corpus_summary") {
      summary = true;
      EXPECT_EQ(j["meshes"].get<size_t>(), seen);
      EXPECT_EQ(j["other"].get<int>(), 0);
      std::printf("%s\n", text.c_str());
      continue;
    }
    ++seen;
    const std::string file = j["file"], outcome = j["outcome"];
    SCOPED_TRACE(file);
    EXPECT_NE(outcome, "other") << text;
    if (outcome == "meets_bars") ++met;
    if (outcome != "clear_error") continue;
    const std::string error = j["error"];
    EXPECT_EQ(error.find("windworn: " + (meshes / file).string() + ": "), 0u) << error;
    const bool no_surface = error.find("point cloud") != std::string::npos ||
                            error.find("one plane") != std::string::npos ||
                            error.find("cannot enclose a volume") != std::string::npos;
    const bool bars = error.find("quality bars missed") != std::string::npos;
    EXPECT_TRUE(no_surface || bars) << error;
    std::printf("%-36s %s\n", file.c_str(), error.c_str());
  }
  EXPECT_TRUE(summary);
  EXPECT_GT(seen, 100u);
  EXPECT_GE(double(met), 0.6 * double(seen));
}

}  // namespace
}  // namespace windworn
