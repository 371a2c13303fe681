// `windworn run` (see run_command.h): preprocess (a built-in shape or a mesh file) or load (a
// bundle) the scene's model, simulate it with a frame per step, write the state bundle, the
// per-kernel profile and the trace, a turntable of the result and a contact sheet into one
// output directory.
#include <chrono>
#include <iostream>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arguments.h"
#include "subcommands.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/model_source.h"
#include "windworn/render_command.h"
#include "windworn/run_command.h"
#include "windworn/scene_file.h"
#include "windworn/simulate_command.h"

namespace windworn {
namespace fs = std::filesystem;

nlohmann::json runScene(const RunOptions& o) {
  Scene scene;  // the default scene is the seed's torus demo: wind from the left, 10 steps
  if (!o.scene_file.empty()) scene = readScene(o.scene_file);
  validateScene(scene);
  // Checked before anything is written; a state bundle's own step count is checked by simulate.
  if (o.frames && !(fs::is_directory(scene.model) && isStateBundle(scene.model)))
    checkFrameRange(*o.frames, 1, scene.simulation.steps, "steps of this run", "--frames");
  const fs::path& out = o.output;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw InputError(out.string(),
                     "cannot create output directory" + (ec ? ": " + ec.message() : ""));

  progress(o.quiet, fmt::format("windworn: model {} at {}x{}", scene.model, scene.resolution,
                                scene.resolution));
  // A bundle is used in place; a built-in shape or a mesh file is preprocessed into OUT/model.
  const bool bundle = fs::is_directory(scene.model);
  const fs::path model_path = bundle ? fs::path(scene.model) : out / "model";
  if (!bundle)
    writeModelBundle(model_path, loadModelSource(scene.model, scene.resolution, scene.mesh));

  SimulateOptions sim;
  sim.input = model_path;
  sim.output = out / "state";
  if (!o.scene_file.empty())
    sim.scene_file = o.scene_file;
  else
    sim.steps = scene.simulation.steps;
  if (o.profile) {
    sim.profile = out / "profile.json";
    sim.trace = out / "trace.json";
  }
  sim.frames = out;  // step.0001.png ... after every step (or those of the range)
  sim.frame_range = o.frames;
  sim.final_frame_only = o.final_frame_only;
  sim.frame_width = o.frame_width;
  sim.frame_height = o.frame_height;
  sim.frame_heatmap = o.heatmap;
  sim.quiet = o.quiet;
  const nlohmann::json summary = nlohmann::json::parse(simulateCommand(sim));
  // The seed's figure conventions: a frame per step, then a turntable of the result, and a
  // contact sheet of the steps.
  std::vector<fs::path> step_frames;
  const int last = summary["step"].get<int>();
  for (int s = 1; s <= last; ++s)
    if (fs::exists(out / stepFrameName(s))) step_frames.push_back(out / stepFrameName(s));
  if (o.turntable > 0) {
    RenderCommandOptions turntable;
    turntable.input = out / "state";
    turntable.output = out;
    turntable.width = o.frame_width;
    turntable.height = o.frame_height;
    turntable.turntable = o.turntable;
    turntable.contact_sheet = false;
    turntable.quiet = o.quiet;
    progress(o.quiet, fmt::format("windworn: rendering a {}-frame turntable", o.turntable));
    renderCommand(turntable);
  }
  if (o.contact_sheet) writeContactSheet(step_frames, out / "contact_sheet.png");
  return summary;
}

namespace {

int runDemo(const RunOptions& o, bool json) {
  const auto t0 = std::chrono::steady_clock::now();
  const nlohmann::json summary = runScene(o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = o.output.string();
  std::cerr << fmt::format(
      "windworn: done in {:.1f} s: {}/state, {}/profile.json, "
      "{}/trace.json\n",
      seconds, dir, dir, dir);
  if (json) std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace

Subcommand addRunCommand(CLI::App& app) {
  struct Flags {
    RunOptions options;
    std::string frames, frame_size = "800x800";
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand("run",
                                     "Preprocess, simulate and write the results of a "
                                     "scene (default: the seed's torus demo)");
  RunOptions& o = f->options;
  cmd->add_option("scene", o.scene_file, "Scene file (TOML); default: built-in torus demo");
  cmd->add_option("-o,--output", o.output, "Output directory")->capture_default_str();
  cmd->add_option("--frames", f->frames,
                  "Only the frames of steps A-B[:STEP] (1-based, inclusive; every step runs)");
  cmd->add_option("--frame-size", f->frame_size, "Frame size WxH")->capture_default_str();
  cmd->add_option("--turntable", o.turntable, "Turntable frames of the result (0: none)")
      ->capture_default_str();
  cmd->add_flag("--json", f->json, "Print a JSON summary on stdout");
  return {
      cmd, [f] {
        RunOptions& ro = f->options;
        if (!f->frames.empty()) ro.frames = parseFrameRange(f->frames, "--frames");
        std::tie(ro.frame_width, ro.frame_height) = parseFrameSize(f->frame_size, "--frame-size");
        if (ro.turntable < 0 || ro.turntable > 3600)
          throw InputError("--turntable", fmt::format("{} frames outside [0, 3600]", ro.turntable));
        return runDemo(ro, f->json);
      }};
}

}  // namespace windworn
