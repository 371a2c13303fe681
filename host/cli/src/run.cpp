// `windworn run`: preprocess (a built-in shape or a mesh file) or load (a bundle) the scene's
// model, simulate it with a frame per step, write the state bundle, the per-kernel profile and
// the trace, a turntable of the result and a contact sheet into one output directory.
#include <chrono>
#include <iostream>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "subcommands.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/model_source.h"
#include "windworn/render_command.h"
#include "windworn/scene_file.h"
#include "windworn/simulate_command.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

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
  // A bundle is used in place; a built-in shape or a mesh file is preprocessed into OUT/model.
  const bool bundle = fs::is_directory(scene.model);
  const fs::path model_path = bundle ? fs::path(scene.model) : out / "model";
  if (!bundle)
    writeModelBundle(model_path, loadModelSource(scene.model, scene.resolution, scene.mesh));

  SimulateOptions sim;
  sim.input = model_path;
  sim.output = out / "state";
  if (!scene_file.empty())
    sim.scene_file = scene_file;
  else
    sim.steps = scene.simulation.steps;
  sim.profile = out / "profile.json";
  sim.trace = out / "trace.json";
  sim.frames = out;  // step.0001.png ... after every step
  const std::string summary = simulateCommand(sim);
  // The seed's figure conventions: a frame per step, then a turntable of the result, and a
  // contact sheet of the steps.
  std::vector<fs::path> step_frames;
  const int last = nlohmann::json::parse(summary)["step"].get<int>();
  for (int s = 1; s <= last; ++s)
    if (fs::exists(out / stepFrameName(s))) step_frames.push_back(out / stepFrameName(s));
  RenderCommandOptions turntable;
  turntable.input = out / "state";
  turntable.output = out;
  turntable.turntable = 36;
  turntable.contact_sheet = false;
  std::cerr << "windworn: rendering a 36-frame turntable\n";
  renderCommand(turntable);
  writeContactSheet(step_frames, out / "contact_sheet.png");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << fmt::format(
      "windworn: done in {:.1f} s: {}/state, {}/profile.json, "
      "{}/trace.json\n",
      seconds, out_dir, out_dir, out_dir);
  if (json) std::cout << summary << "\n";
  return 0;
}

}  // namespace

Subcommand addRunCommand(CLI::App& app) {
  struct Flags {
    std::string scene, output = "windworn-out";
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand("run",
                                     "Preprocess, simulate and write the results of a "
                                     "scene (default: the seed's torus demo)");
  cmd->add_option("scene", f->scene, "Scene file (TOML); default: built-in torus demo");
  cmd->add_option("-o,--output", f->output, "Output directory")->capture_default_str();
  cmd->add_flag("--json", f->json, "Print a JSON summary on stdout");
  return {cmd, [f] { return runDemo(f->scene, f->output, f->json); }};
}

}  // namespace windworn
