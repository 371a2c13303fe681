// `windworn run`: preprocess (or load) the scene's model, simulate it, write the state bundle,
// the per-kernel profile and the trace into one output directory.
#include <chrono>
#include <iostream>

#include <fmt/format.h>

#include "windworn/bench.h"
#include "windworn/commands.h"
#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

int runDemo(const std::string& scene_file, const std::string& out_dir, bool json) {
  Scene scene;  // the default scene is the seed's torus demo: wind from the left, 10 steps
  if (!scene_file.empty()) scene = readScene(scene_file);
  validateScene(scene);
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw InputError(out_dir, "cannot create output directory" + (ec ? ": " + ec.message() : ""));

  const auto t0 = std::chrono::steady_clock::now();
  std::cerr << fmt::format("windworn: model {} at {}x{}\n", scene.model, scene.resolution,
                           scene.resolution);
  const fs::path model_dir = out / "model";
  if (scene.model.rfind("builtin:", 0) == 0) {
    writeModelBundle(model_dir, loadModelSource(scene.model, scene.resolution));
  } else {
    // A bundle is used in place (loadModelSource rejects what it can't read).
    (void)loadModelSource(scene.model, scene.resolution);
  }
  const fs::path model_path =
      scene.model.rfind("builtin:", 0) == 0 ? model_dir : fs::path(scene.model);

  SimulateOptions sim;
  sim.input = model_path;
  sim.output = out / "state";
  if (!scene_file.empty())
    sim.scene_file = scene_file;
  else
    sim.steps = scene.simulation.steps;
  sim.profile = out / "profile.json";
  sim.trace = out / "trace.json";
  const std::string summary = simulateCommand(sim);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << fmt::format(
      "windworn: done in {:.1f} s: {}/state, {}/profile.json, "
      "{}/trace.json\n",
      seconds, out_dir, out_dir, out_dir);
  if (json) std::cout << summary << "\n";
  return 0;
}

}  // namespace windworn
