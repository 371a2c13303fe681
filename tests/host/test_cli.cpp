// The windworn executable as a user runs it: exit codes, one-line errors naming the file and the
// problem, nothing half-written, profiles and traces, and resume after a killed run.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "windworn/bundle.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

struct Result {
  int code;         // exit code, or 128 + signal
  std::string err;  // stderr
  std::string out;  // stdout
};

class Cli : public ::testing::Test {
 protected:
  static fs::path dir;
  static void SetUpTestSuite() {
    dir = fs::temp_directory_path() / ("windworn-cli-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const Result r =
        run("preprocess builtin:torus --resolution 128 -o " + (dir / "model").string());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(dir); }

  static Result run(const std::string& args, const std::string& env = "") {
    const fs::path err = dir / "stderr.txt", out = dir / "stdout.txt";
    const std::string cmd =
        fmt::format("{} {} {} > {} 2> {}", env, WINDWORN_EXE, args, out.string(), err.string());
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    auto slurp = [](const fs::path& p) {
      std::ifstream in(p);
      return std::string(std::istreambuf_iterator<char>(in), {});
    };
    r.err = slurp(err);
    r.out = slurp(out);
    return r;
  }

  /// The bad-input contract: exit 2, exactly one line on stderr containing `needle`.
  static void expectInputError(const Result& r, const std::string& needle) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  }

  static bool leftovers(const fs::path& where) {
    for (const auto& e : fs::directory_iterator(where))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
    return false;
  }

  static fs::path scene(const std::string& name, const std::string& text) {
    const fs::path f = dir / name;
    std::ofstream(f) << text;
    return f;
  }
};
fs::path Cli::dir;

TEST_F(Cli, SimulateWritesStateProfileAndTrace) {
  const fs::path state = dir / "state-ok";
  const Result r =
      run(fmt::format("simulate {} -o {} --steps 3 --dump-maps --profile {} --trace {} "
                      "--json -q",
                      (dir / "model").string(), state.string(), (dir / "p.json").string(),
                      (dir / "t.json").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["step"], 3);
  for (const char* f : {"state.json", "state/displacement.exr", "state/offset.exr",
                        "maps/displacement.exr", "maps/erosion.exr", "maps/normal.exr",
                        "maps/mean_curvature.exr", "maps/curvature.exr", "manifest.json"})
    EXPECT_TRUE(fs::exists(state / f)) << f;
  std::ifstream pin(dir / "p.json");
  const nlohmann::json profile = nlohmann::json::parse(pin);
  std::map<std::string, nlohmann::json> kernels;
  for (const auto& k : profile["kernels"]) kernels[k["name"]] = k;
  for (const char* k : {"erosion_height", "write_erosion", "lowpass", "add_erosion",
                        "update_normals", "update_curvature"}) {
    ASSERT_TRUE(kernels.count(k)) << k;
    EXPECT_EQ(kernels[k]["count"], 3) << k;
    EXPECT_GT(kernels[k]["total_ms"].get<double>(), 0.0);
    EXPECT_LE(kernels[k]["min_ms"].get<double>(), kernels[k]["mean_ms"].get<double>());
    EXPECT_LE(kernels[k]["mean_ms"].get<double>(), kernels[k]["max_ms"].get<double>());
  }
  EXPECT_EQ(kernels["refresh_gutters"]["count"], 6);
  std::ifstream tin(dir / "t.json");
  const nlohmann::json trace = nlohmann::json::parse(tin);
  size_t launches = 0;
  for (const auto& [name, k] : kernels) launches += k["count"].get<size_t>();
  ASSERT_EQ(trace["traceEvents"].size(), launches);
  EXPECT_EQ(trace["traceEvents"][0]["ph"], "X");
  // The state is a valid input again and continues the step count.
  const Result again = run(fmt::format("simulate {} -o {} --steps 2 --json -q", state.string(),
                                       (dir / "state-ok2").string()));
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(again.out)["step"], 5);
}

TEST_F(Cli, ResumeAfterAKilledRunIsBitIdentical) {
  const std::string model = (dir / "model").string();
  ASSERT_EQ(
      run(fmt::format("simulate {} -o {} --steps 6 -q", model, (dir / "whole").string())).code, 0);
  const fs::path part = dir / "part";
  const Result killed =
      run(fmt::format("simulate {} -o {} --steps 6 --checkpoint 2 -q", model, part.string()),
          "WINDWORN_TEST_ABORT_AFTER_STEP=5");
  EXPECT_EQ(killed.code, 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(part / "state.json"));
  const ModelBundle m = readModelBundle(part);
  EXPECT_EQ(readState(part, m).step, 4);  // the last complete checkpoint
  const Result resumed =
      run(fmt::format("simulate {} -o {} --steps 6 --resume --json -q", model, part.string()));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(nlohmann::json::parse(resumed.out)["steps_run"], 2);
  const StateData a = readState(dir / "whole", m), b = readState(part, m);
  EXPECT_EQ(b.step, 6);
  EXPECT_EQ(0, std::memcmp(a.offset.data.data(), b.offset.data.data(),
                           a.offset.data.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(a.displacement.data.data(), b.displacement.data.data(),
                           a.displacement.data.size() * sizeof(float)));
  // Resuming with another scene is refused.
  const fs::path other = scene("other.toml", "[wind]\nfrom = [0, 1, 0]\n");
  expectInputError(run(fmt::format("simulate {} -o {} --scene {} --resume -q", model, part.string(),
                                   other.string())),
                   "cannot resume");
}

TEST_F(Cli, BadInputExitsTwoWithOneLineAndWritesNothing) {
  const std::string model = (dir / "model").string();
  const fs::path out = dir / "never";
  auto sim = [&](const std::string& extra) {
    return run(fmt::format("simulate {} -o {} -q {}", model, out.string(), extra));
  };
  const fs::path nan = scene("nan.toml", "[wind]\nfrom = [nan, 0, 0]\n");
  expectInputError(sim("--scene " + nan.string()), nan.string() + ": wind.from: must be finite");
  const fs::path order = scene("order.toml", "[[material]]\ne_min = 60\ne_max = 50\n");
  expectInputError(sim("--scene " + order.string()), "material[0].e_min");
  const fs::path steps = scene("steps.toml", "[simulation]\nsteps = -1\n");
  expectInputError(sim("--scene " + steps.string()), "simulation.steps");
  const fs::path unknown = scene("unknown.toml", "[simulation]\nspeed = 3\n");
  expectInputError(sim("--scene " + unknown.string()), "simulation.speed: unknown key");
  expectInputError(sim("--steps -4"), "--steps");
  expectInputError(sim("--wind-from 1,2"), "--wind-from");
  expectInputError(sim("--frobnicate"), "frobnicate");
  expectInputError(run(fmt::format("simulate {} -o {} -q", (dir / "nope").string(), out.string())),
                   (dir / "nope").string() + ": no such bundle");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(leftovers(dir));
}

TEST_F(Cli, CorruptedOrIncompleteBundlesAreRejected) {
  const fs::path out = dir / "never2";
  auto copy = [&](const std::string& name) {
    const fs::path c = dir / name;
    fs::remove_all(c);
    fs::copy(dir / "model", c, fs::copy_options::recursive);
    return c;
  };
  // A flipped byte in a map: checksum mismatch, naming the file.
  const fs::path corrupt = copy("corrupt");
  {
    std::fstream f(corrupt / "displacement.exr", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(400);
    f.put('\x5a');
  }
  expectInputError(run(fmt::format("simulate {} -o {} -q", corrupt.string(), out.string())),
                   (corrupt / "displacement.exr").string() + ": checksum mismatch");
  // A missing map.
  const fs::path missing = copy("missing");
  fs::remove(missing / "seams.bin");
  expectInputError(run(fmt::format("simulate {} -o {} -q", missing.string(), out.string())),
                   (missing / "seams.bin").string() + ": missing from the bundle");
  // A truncated manifest.
  const fs::path truncated = copy("truncated");
  fs::resize_file(truncated / "manifest.json", 100);
  expectInputError(run(fmt::format("simulate {} -o {} -q", truncated.string(), out.string())),
                   (truncated / "manifest.json").string() + ": not valid JSON");
  // An unwritable output location.
  expectInputError(
      run(fmt::format("simulate {} -o /nonexistent/dir/state -q", (dir / "model").string())),
      "/nonexistent/dir/state");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(leftovers(dir));
}

TEST_F(Cli, PreprocessRejectsBadOptions) {
  expectInputError(run("preprocess builtin:teapot -o " + (dir / "x").string()), "teapot");
  expectInputError(run("preprocess builtin:torus --resolution 0 -o " + (dir / "x").string()),
                   "resolution");
  expectInputError(
      run("preprocess " + (dir / "nothing.obj").string() + " -o " + (dir / "x").string()),
      "nothing.obj");
  // Bad mesh files and options: exit 2, one line naming the file (or flag) and the problem.
  const fs::path empty = scene("empty.off", "");
  expectInputError(run("preprocess " + empty.string() + " -o " + (dir / "x").string()),
                   empty.string());
  const fs::path garbage = scene("garbage.stl", std::string("\x01\x02\xff\xfe garbage", 12));
  expectInputError(run("preprocess " + garbage.string() + " -o " + (dir / "x").string()),
                   garbage.string());
  const fs::path points = scene("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n");
  expectInputError(run("preprocess " + points.string() + " -o " + (dir / "x").string()),
                   "point cloud");
  const fs::path tetra = scene("tetra.off",
                               "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 "
                               "2\n3 1 2 3\n");
  expectInputError(
      run("preprocess " + tetra.string() + " --fill-holes 5 -o " + (dir / "x").string()),
      "fill_holes");
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_FALSE(leftovers(dir));
}

TEST_F(Cli, InfoListsTheOpenClDevice) {
  const Result r = run("info --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_FALSE(j["opencl"].empty());
  EXPECT_FALSE(j["opencl"][0]["device"].get<std::string>().empty());
}

}  // namespace
}  // namespace windworn
