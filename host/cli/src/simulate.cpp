// `windworn simulate MODEL|STATE -o STATE`: its flags and the command (see simulate_command.h):
// the scene from a file, the input state or the defaults, then flags; resume and checkpoints;
// per-step frames; the state bundle, profile and trace at the end.
#include "windworn/simulate_command.h"

#include <chrono>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arguments.h"
#include "subcommands.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/opencl_context.h"
#include "windworn/scene_file.h"
#include "windworn/simulation.h"
#include "windworn/step_frames.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

/// Everything that identifies a run for --resume: the model's checksums and the scene.
nlohmann::json runIdentity(const ModelBundle& model, const Scene& scene) {
  nlohmann::json scene_json = nlohmann::json::parse(sceneToJson(scene));
  scene_json["simulation"].erase("steps");
  scene_json.erase("resolution");
  scene_json.erase("model");
  return {{"model_checksums", model.manifest.value("checksums", nlohmann::json::object())},
          {"scene", scene_json}};
}

}  // namespace

std::string simulateCommand(const SimulateOptions& o) {
  if (sameLocation(o.input, o.output))
    throw InputError(o.output.string(), fmt::format("is the input {}; write the state to another "
                                                    "directory",
                                                    o.input.string()));
  const bool input_is_state = fs::is_directory(o.input) && isStateBundle(o.input);
  ModelBundle model = readModelBundle(o.input);
  std::optional<StateData> start;
  if (input_is_state) start = readState(o.input, model);

  Scene scene;
  if (o.scene_file) {
    scene = readScene(*o.scene_file);
  } else if (start && start->info.contains("scene")) {
    scene = sceneFromJson(start->info["scene"].dump(), o.input / "state.json");
  }
  if (o.steps) scene.simulation.steps = *o.steps;
  if (o.wind_from) scene.wind.from = *o.wind_from;
  scene.model = o.input.string();
  validateScene(scene);

  int start_step = start ? start->step : 0;
  int target = start_step + scene.simulation.steps;
  const nlohmann::json identity = runIdentity(model, scene);
  if (start && start->info.contains("run") && start->info["run"].contains("identity") &&
      start->info["run"]["identity"]["scene"] != identity["scene"])
    progress(o.quiet,
             "windworn: note: the scene differs from the one this state was made with; "
             "the result will differ from an uninterrupted run");

  if (o.resume && fs::exists(o.output)) {
    if (!fs::is_directory(o.output) || !isStateBundle(o.output))
      throw InputError(o.output.string(),
                       "cannot resume: not a state bundle (no state.json); remove it or drop "
                       "--resume");
    StateData previous = readState(o.output, model);
    const nlohmann::json& run = previous.info.value("run", nlohmann::json::object());
    if (run.value("identity", nlohmann::json()) != identity)
      throw InputError((o.output / "state.json").string(),
                       "cannot resume: it was made from another model or scene");
    target = run.value("target_step", previous.step);
    start_step = run.value("start_step", 0);
    progress(o.quiet, fmt::format("windworn: resuming {} at step {} of {}", o.output.string(),
                                  previous.step, target));
    start = std::move(previous);
  }

  if (o.frame_range) {
    if (!o.frames) throw InputError("--frame-range", "needs --frames DIR (where the frames go)");
    checkFrameRange(*o.frame_range, start_step + 1, target, "steps of this run", "--frame-range");
  }
  // A frame range renders a subset of the frames of a full run; every step still runs.
  auto wants_frame = [&](int step) {
    if (o.final_frame_only) return step == target;
    return !o.frame_range || o.frame_range->contains(step);
  };
  std::optional<FrameWriter> frames;
  if (o.frames) {
    RenderOptions ro;
    ro.width = o.frame_width;
    ro.height = o.frame_height;
    ro.heatmap = o.frame_heatmap;
    frames.emplace(model, *o.frames, ro);
  }
  OpenClContext cl;
  Simulation sim(cl, model, scene, start ? &*start : nullptr);
  for (const std::string& w : sim.warnings()) progress(o.quiet, "windworn: warning: " + w);

  auto write_state = [&](bool final_write) {
    StateData s = sim.state();
    s.info["run"] = {{"identity", identity},
                     {"start_step", start_step},
                     {"target_step", target},
                     {"complete", sim.stepIndex() >= target}};
    s.info["device"] = cl.info().device;
    std::vector<NamedMap> extra;
    if (final_write && o.dump_maps) extra = sim.dumpMaps();
    writeStateBundle(o.output, model, s, extra);
  };

  const auto t0 = std::chrono::steady_clock::now();
  const int first = sim.stepIndex();
  while (sim.stepIndex() < target) {
    sim.step();
    if (!o.quiet) {
      cl.queue().finish();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << fmt::format("\rwindworn: step {}/{}  {:.1f} s", sim.stepIndex(), target, s)
                << std::flush;
    }
    if (frames && wants_frame(sim.stepIndex())) {
      const StateData now = sim.state();
      frames->write(sim.stepIndex(), now.displacement, scene.wind.from, &now.eroded_total,
                    &now.deposited_total, &now.eroded_through);
    }
    if (o.checkpoint > 0 && sim.stepIndex() % o.checkpoint == 0 && sim.stepIndex() < target)
      write_state(false);
    if (o.after_step) o.after_step(sim.stepIndex());
  }
  cl.queue().finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.quiet && target > first) std::cerr << "\n";
  write_state(true);

  nlohmann::json profile = sim.profileJson();
  if (o.profile) writeFileAtomic(*o.profile, profile.dump(2) + "\n");
  if (o.trace) writeFileAtomic(*o.trace, sim.traceJson().dump() + "\n");
  nlohmann::json summary = {{"output", o.output.string()},
                            {"step", sim.stepIndex()},
                            {"steps_run", sim.stepIndex() - first},
                            {"seconds", seconds},
                            {"step_ms", profile["step_ms"]},
                            {"curvature_scale", sim.curvatureScale()},
                            {"warnings", sim.warnings()}};
  return summary.dump();
}

Subcommand addSimulateCommand(CLI::App& app, const CliHooks& hooks) {
  struct Flags {
    SimulateOptions options;
    std::string scene, wind, profile, trace, frames, frame_range, frame_size = "800x800";
    int steps = -1;
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  SimulateOptions& o = f->options;
  o.after_step = hooks.after_step;
  CLI::App* cmd = app.add_subcommand("simulate", "Run erosion steps on a model or state");
  cmd->add_option("input", o.input, "Model or state bundle")->required();
  cmd->add_option("-o,--output", o.output, "State bundle to write")->required();
  cmd->add_option("--steps", f->steps, "Steps to run (default: the scene's, 10)");
  cmd->add_option("--scene", f->scene, "Scene file (TOML)");
  cmd->add_option("--wind-from", f->wind, "Where the wind comes from, X,Y,Z");
  cmd->add_flag("--dump-maps", o.dump_maps,
                "Also write displacement, erosion, normal, "
                "mean_curvature, curvature EXR maps");
  cmd->add_option("--profile", f->profile, "Write per-kernel timings (JSON)");
  cmd->add_option("--trace", f->trace, "Write a Chrome trace-event file (Perfetto)");
  cmd->add_flag("--resume", o.resume, "Continue the run recorded in the output bundle");
  cmd->add_option("--checkpoint", o.checkpoint, "Write the state every N steps");
  cmd->add_option("--frames", f->frames, "Render step.NNNN.png into DIR after every step");
  cmd->add_option("--frame-range", f->frame_range,
                  "Only the frames of steps A-B[:STEP] (1-based, inclusive)");
  cmd->add_option("--frame-size", f->frame_size, "Frame size WxH")->capture_default_str();
  cmd->add_flag("--json", f->json, "Print a JSON summary on stdout");
  cmd->add_flag("-q,--quiet", o.quiet, "No progress on stderr");
  return {cmd, [f, cmd] {
            SimulateOptions& so = f->options;
            if (!f->scene.empty()) so.scene_file = f->scene;
            if (f->steps >= 0)
              so.steps = f->steps;
            else if (cmd->count("--steps"))
              throw InputError("--steps: must be >= 0");
            if (!f->wind.empty()) so.wind_from = parseVector(f->wind, "--wind-from");
            if (!f->profile.empty()) so.profile = f->profile;
            if (!f->trace.empty()) so.trace = f->trace;
            if (!f->frame_range.empty())
              so.frame_range = parseFrameRange(f->frame_range, "--frame-range");
            if (!f->frames.empty()) {
              so.frames = f->frames;
              std::tie(so.frame_width, so.frame_height) =
                  parseFrameSize(f->frame_size, "--frame-size");
            }
            const std::string summary = simulateCommand(so);
            if (f->json) std::cout << summary << "\n";
            return 0;
          }};
}

}  // namespace windworn
