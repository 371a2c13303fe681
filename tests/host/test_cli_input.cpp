// The windworn executable on bad input, before any device is needed: exit code 2, one line
// naming the file (or flag) and the problem, nothing half-written; preprocess flags that do not
// apply to the source; an output that is the input; --resume on something that is not a state;
// frame ranges, sweep files, shards and the Slurm scripts (written, not submitted).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_test_util.h"
#include "windworn/bundle.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

class CliInput : public test::CliSuite<CliInput> {
 protected:
  static fs::path scene(const std::string& name, const std::string& text) {
    return test::writeText(dir / name, text);
  }
};

TEST_F(CliInput, BadInputExitsTwoWithOneLineAndWritesNothing) {
  const fs::path out = dir / "never";
  auto sim = [&](const std::string& extra) {
    return run(fmt::format("simulate {} -o {} -q {}", model.string(), out.string(), extra));
  };
  const fs::path nan = scene("nan.toml", "[wind]\nfrom = [nan, 0, 0]\n");
  test::expectInputError(sim("--scene " + nan.string()),
                         nan.string() + ": wind.from: must be finite");
  const fs::path order = scene("order.toml", "[[material]]\ne_min = 60\ne_max = 50\n");
  test::expectInputError(sim("--scene " + order.string()), "material[0].e_min");
  const fs::path steps = scene("steps.toml", "[simulation]\nsteps = -1\n");
  test::expectInputError(sim("--scene " + steps.string()), "simulation.steps");
  const fs::path unknown = scene("unknown.toml", "[simulation]\nspeed = 3\n");
  test::expectInputError(sim("--scene " + unknown.string()), "simulation.speed: unknown key");
  test::expectInputError(sim("--steps -4"), "--steps");
  test::expectInputError(sim("--wind-from 1,2"), "--wind-from");
  test::expectInputError(sim("--frobnicate"), "frobnicate");
  test::expectInputError(
      run(fmt::format("simulate {} -o {} -q", (dir / "nope").string(), out.string())),
      (dir / "nope").string() + ": no such bundle");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(CliInput, CorruptedOrIncompleteBundlesAreRejected) {
  const fs::path out = dir / "never2";
  auto copy = [&](const std::string& name) {
    const fs::path c = dir / name;
    fs::remove_all(c);
    fs::copy(model, c, fs::copy_options::recursive);
    return c;
  };
  // A flipped byte in a map: checksum mismatch, naming the file.
  const fs::path corrupt = copy("corrupt");
  {
    std::fstream f(corrupt / "displacement.exr", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(400);
    f.put('\x5a');
  }
  test::expectInputError(run(fmt::format("simulate {} -o {} -q", corrupt.string(), out.string())),
                         (corrupt / "displacement.exr").string() + ": checksum mismatch");
  // A missing map.
  const fs::path missing = copy("missing");
  fs::remove(missing / "seams.bin");
  test::expectInputError(run(fmt::format("simulate {} -o {} -q", missing.string(), out.string())),
                         (missing / "seams.bin").string() + ": missing from the bundle");
  // A truncated manifest.
  const fs::path truncated = copy("truncated");
  fs::resize_file(truncated / "manifest.json", 100);
  test::expectInputError(run(fmt::format("simulate {} -o {} -q", truncated.string(), out.string())),
                         (truncated / "manifest.json").string() + ": not valid JSON");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(CliInput, PreprocessRejectsBadOptions) {
  const std::string x = (dir / "x").string();
  test::expectInputError(run("preprocess builtin:teapot -o " + x), "teapot");
  test::expectInputError(run("preprocess builtin:torus --resolution 0 -o " + x), "resolution");
  test::expectInputError(run("preprocess " + (dir / "nothing.obj").string() + " -o " + x),
                         "nothing.obj");
  // Bad mesh files and options: exit 2, one line naming the file (or flag) and the problem.
  const fs::path empty = scene("empty.off", "");
  test::expectInputError(run("preprocess " + empty.string() + " -o " + x), empty.string());
  const fs::path garbage = scene("garbage.stl", std::string("\x01\x02\xff\xfe garbage", 12));
  test::expectInputError(run("preprocess " + garbage.string() + " -o " + x), garbage.string());
  const fs::path points = scene("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n");
  test::expectInputError(run("preprocess " + points.string() + " -o " + x), "point cloud");
  const fs::path tetra = scene("tetra.off",
                               "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 "
                               "2\n3 1 2 3\n");
  test::expectInputError(run("preprocess " + tetra.string() + " --fill-holes 5 -o " + x),
                         "fill_holes");
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(CliInput, PreprocessRefusesFlagsThatDoNotApplyToTheSource) {
  const std::string x = (dir / "x").string();
  // Mesh-pipeline flags with a built-in shape.
  for (const char* flag :
       {"--base-faces 3000", "--fill-holes 0.1", "--alpha 0.01", "--threads 1", "--retries 2"})
    test::expectInputError(
        run(fmt::format("preprocess builtin:torus --resolution 64 {} -o {}", flag, x)),
        std::string(flag).substr(0, std::string(flag).find(' ')) +
            ": applies to mesh files only, not to builtin:torus");
  // Parametric flags with a mesh file.
  const fs::path tetra = scene("tetra2.off",
                               "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 "
                               "2\n3 1 2 3\n");
  for (const char* flag : {"--major-radius 2", "--radius 1", "--base-vertices 500"})
    test::expectInputError(
        run(fmt::format("preprocess {} --resolution 64 {} -o {}", tetra.string(), flag, x)),
        std::string(flag).substr(0, std::string(flag).find(' ')) +
            ": applies to builtin:NAME only, not to the mesh file " + tetra.string());
  EXPECT_FALSE(fs::exists(dir / "x"));
  // The flags both kinds take are still accepted.
  const test::CliResult ok = run("preprocess builtin:sphere --resolution 64 --gutter 4 -q -o " + x);
  EXPECT_EQ(ok.code, 0) << ok.log;
}

TEST_F(CliInput, SimulateRefusesToWriteOntoItsInput) {
  // The same directory under other spellings: as given, with "/.", through "..", a symlink.
  fs::create_directory_symlink(model, dir / "link");
  for (const fs::path& out : {model, model / ".", dir / "sub" / ".." / "model", dir / "link"}) {
    if (out.string().find("sub") != std::string::npos) fs::create_directories(dir / "sub");
    const test::CliResult r =
        run(fmt::format("simulate {} -o {} --steps 1 -q", model.string(), out.string()));
    test::expectInputError(r, out.string() + ": is the input " + model.string());
  }
  EXPECT_FALSE(isStateBundle(model));
  EXPECT_NO_THROW(readModelBundle(model));
}

TEST_F(CliInput, ResumeRefusesAnOutputThatIsNotAState) {
  // A regular file and a model bundle: both exist, neither is a state bundle.
  const fs::path file = test::writeText(dir / "notes.txt", "not a state\n");
  const fs::path other_model = dir / "other-model";
  fs::copy(model, other_model, fs::copy_options::recursive);
  for (const fs::path& out : {file, other_model})
    test::expectInputError(
        run(fmt::format("simulate {} -o {} --steps 1 --resume -q", model.string(), out.string())),
        out.string() + ": cannot resume: not a state bundle");
  EXPECT_EQ(test::readText(file), "not a state\n");
  EXPECT_FALSE(isStateBundle(other_model));
}

TEST_F(CliInput, FrameRangesAreCheckedBeforeAnythingIsWritten) {
  const std::string out = (dir / "ranged").string(), m = model.string();
  test::expectInputError(run(fmt::format("render {} -o {} --turntable 6 --frames 2-x", m, out)),
                         "--frames: expected A-B[:STEP]");
  test::expectInputError(run(fmt::format("render {} -o {} --turntable 6 --frames 5-7", m, out)),
                         "--frames: 5-7 outside the turntable frames 1-6");
  test::expectInputError(run(fmt::format("render {} -o {} --frames 1-2", m, out)),
                         "--frames: 1-2: there are no turntable frames");
  test::expectInputError(
      run(fmt::format("render {} -o {} --turntable 6 --frames 1-2 --assemble", m, out)),
      "--assemble: cannot be combined with --frames");
  test::expectInputError(
      run(fmt::format("simulate {} -o {} --steps 3 --frames {} --frame-range 0-2 -q", m, out, out)),
      "--frame-range: '0-2': need 1 <= A <= B");
  test::expectInputError(
      run(fmt::format("simulate {} -o {} --steps 3 --frames {} --frame-range 2-4 -q", m, out, out)),
      "--frame-range: 2-4 outside the steps of this run 1-3");
  test::expectInputError(
      run(fmt::format("simulate {} -o {} --steps 3 --frame-range 1-2 -q", m, out)),
      "--frame-range: needs --frames DIR");
  const fs::path scene = test::writeText(dir / "three.toml", "[simulation]\nsteps = 3\n");
  test::expectInputError(run(fmt::format("run {} -o {} --frames 3-5:2", scene.string(), out)),
                         "--frames: 3-5:2 outside the steps of this run 1-3");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliInput, SweepFilesAndShardsAreChecked) {
  const std::string out = (dir / "swept").string();
  auto sweep = [&](const std::string& name, const std::string& text, const std::string& flags) {
    const fs::path file = test::writeText(dir / name, text);
    return run(fmt::format("sweep {} -o {} -q {}", file.string(), out, flags));
  };
  const std::string axis = "[[axis]]\nkey = \"wind.from\"\nvalues = [[1, 0, 0], [0, 1, 0]]\n";
  const fs::path unknown = dir / "unknown.toml";
  test::expectInputError(
      sweep("unknown.toml", "[[axis]]\nkey = \"wind.speed\"\nvalues = [1]\n", ""),
      unknown.string() + " (run 0000): wind.speed: unknown key");
  test::expectInputError(
      sweep("bad-value.toml", "[[axis]]\nkey = \"simulation.steps\"\nvalues = [2, -1]\n", ""),
      "(run 0001): simulation.steps");
  test::expectInputError(sweep("top.toml", "axes = 3\n", ""), "axes: unknown key");
  test::expectInputError(sweep("heatmap.toml", axis + "[output]\nheatmap = 1\n", ""),
                         "output.heatmap: must be true or false");
  test::expectInputError(
      sweep("empty-axis.toml", "[[axis]]\nkey = \"wind.from\"\nvalues = []\n", ""),
      "axis[0].values: must be a non-empty array");
  test::expectInputError(
      sweep("index.toml", "[[axis]]\nkey = \"material.3.e_max\"\nvalues = [90]\n", ""),
      "axis material.3.e_max: material is not an array of the base scene");
  test::expectInputError(
      sweep("index2.toml",
            "[scene]\n[[scene.material]]\ne_max = 90\n[[axis]]\nkey = \"material.3.e_max\"\n"
            "values = [90]\n",
            ""),
      "axis material.3.e_max: 3: not an index of the base scene's array (0..0)");
  test::expectInputError(sweep("labels.toml", axis + "labels = [\"x\"]\n", ""),
                         "axis[0].labels: must be one string per value");
  test::expectInputError(sweep("base.toml", "base = \"nowhere.toml\"\n", ""),
                         (dir / "nowhere.toml").string() + ": no such base scene file");
  test::expectInputError(sweep("ok.toml", axis, "--shard 2/2"), "--shard: '2/2': need 0 <= I < N");
  test::expectInputError(sweep("ok.toml", axis, "--shard two"), "--shard: expected I/N");
  test::expectInputError(sweep("ok.toml", axis, "--shard 0/2 --gather"),
                         "--gather: cannot be combined with --shard");
  test::expectInputError(sweep("ok.toml", axis, "--gather"), out + ": sweep incomplete: 2 of 2");
  test::expectInputError(sweep("ok.toml", axis, "--submit"), "--submit: needs --slurm");
  test::expectInputError(sweep("ok.toml", axis, "--slurm --tasks 0"), "--tasks: 0 outside");
  test::expectInputError(sweep("ok.toml", axis, "--slurm --time '1:00;rm'"),
                         "--time: '1:00;rm' is not a Slurm value");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(CliInput, SlurmScriptsAreWrittenWithoutASubmission) {
  const fs::path sweep = test::writeSmallSweep(dir / "slurm-sweep.toml", model);
  const fs::path out = dir / "slurm-out";
  const test::CliResult r =
      run(fmt::format("sweep {} -o {} --slurm --tasks 9 --mem 2G "
                      "--partition cpu --account lab",
                      sweep.string(), out.string()));
  ASSERT_EQ(r.code, 0) << r.log;
  // Never more tasks than runs (4); each task is one shard, the gather step runs --gather.
  const std::string array = test::readText(out / "slurm" / "array.sbatch");
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --array=0-3\n", "#SBATCH --mem=2G\n", "#SBATCH --partition=cpu\n",
           "#SBATCH --account=lab\n", "--shard \"$SLURM_ARRAY_TASK_ID/4\"\n",
           "#SBATCH --output=" + (out / "slurm" / "logs" / "task.%a.log").string() + "\n"})
    EXPECT_NE(array.find(line), std::string::npos) << line << " in\n" << array;
  const std::string gather = test::readText(out / "slurm" / "gather.sbatch");
  EXPECT_NE(gather.find(" --gather\n"), std::string::npos) << gather;
  EXPECT_EQ(gather.find("--array"), std::string::npos) << gather;
  EXPECT_FALSE(fs::exists(out / "runs"));  // nothing ran

  const fs::path frames = dir / "slurm-frames";
  const test::CliResult t =
      run(fmt::format("render {} -o {} --turntable 7 --size 32 --slurm "
                      "--tasks 3 --time 00:05:00",
                      model.string(), frames.string()));
  ASSERT_EQ(t.code, 0) << t.log;
  const std::string split = test::readText(frames / "slurm" / "array.sbatch");
  EXPECT_NE(split.find("ranges=(1-3 4-5 6-7)\n"), std::string::npos) << split;
  EXPECT_NE(split.find("#SBATCH --time=00:05:00\n"), std::string::npos) << split;
  EXPECT_NE(test::readText(frames / "slurm" / "gather.sbatch").find(" --assemble\n"),
            std::string::npos);
  test::expectInputError(
      run(fmt::format("render {} -o {} --slurm --tasks 2", model.string(), frames.string())),
      "--slurm: needs --turntable N");
}

}  // namespace
}  // namespace windworn
