// What the CLI tests share: running the windworn executable (tests/support's runWindworn) with
// its output captured, and the bad-input contract.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "temp_dir.h"

namespace windworn::test {

struct CliResult {
  int code;         // exit status; -1 when the process did not exit normally (killed)
  std::string log;  // stdout and stderr
};

inline std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Runs `windworn ARGS`; the log goes to a file in `dir`.
inline CliResult runCommand(const std::filesystem::path& dir, const std::string& args) {
  const std::filesystem::path log = dir / "windworn.log";
  const int code = runWindworn(args, log);
  return {code, readText(log)};
}

/// The bad-input contract: exit 2, exactly one line of output containing `needle`.
inline void expectInputError(const CliResult& r, const std::string& needle) {
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_EQ(std::count(r.log.begin(), r.log.end(), '\n'), 1) << r.log;
  EXPECT_NE(r.log.find(needle), std::string::npos) << r.log;
}

/// True when `where` holds a temporary file of an atomic write.
inline bool leftovers(const std::filesystem::path& where) {
  for (const auto& e : std::filesystem::directory_iterator(where))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

inline std::filesystem::path writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
  return file;
}

/// A 2 x 2 sweep on `model` (two wind directions, one and two seed steps, 64² final frames):
/// small enough for the tests of split work.
inline std::filesystem::path writeSmallSweep(const std::filesystem::path& file,
                                             const std::filesystem::path& model) {
  return writeText(file,
                   "# two winds x two step counts\n"
                   "[scene]\n"
                   "model = \"" +
                       model.string() +
                       "\"\n"
                       "[scene.simulation]\n"
                       "model = \"seed\"\n\n"
                       "[[axis]]\n"
                       "key = \"wind.from\"\n"
                       "values = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n"
                       "labels = [\"left\", \"above\"]\n\n"
                       "[[axis]]\n"
                       "key = \"simulation.steps\"\n"
                       "values = [1, 2]\n\n"
                       "[output]\n"
                       "frame_size = 64\n"
                       "thumb_width = 48\n");
}

/// A suite of CLI tests sharing one temporary directory and a 128² torus model, preprocessed
/// once for the suite. `Suite` is the test class (CRTP: each suite has its own directory).
template <class Suite>
class CliSuite : public ::testing::Test {
 protected:
  inline static std::unique_ptr<TempDir> tmp;
  inline static std::filesystem::path dir, model;
  static void SetUpTestSuite() {
    tmp = std::make_unique<TempDir>("cli");
    dir = tmp->path();
    model = dir / "model";
    const CliResult r =
        runCommand(dir, "preprocess builtin:torus --resolution 128 -o " + model.string());
    ASSERT_EQ(r.code, 0) << r.log;
  }
  static void TearDownTestSuite() { tmp.reset(); }
  static CliResult run(const std::string& args) { return runCommand(dir, args); }
};

}  // namespace windworn::test
