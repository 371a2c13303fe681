// The subcommands behind the CLI, as functions a test or another tool can call. Each takes a
// plain options struct; errors are thrown (InputError for the user's mistakes).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "windworn/bundle.h"
#include "windworn/scene.h"

namespace windworn {

/// A model from a source string: "builtin:NAME" (parametric producer), a model/state bundle
/// directory, or a mesh file (the mesh pipeline, with `mesh`'s settings over its defaults).
ModelBundle loadModelSource(const std::string& source, int resolution, const MeshSpec& mesh = {});

struct SimulateOptions {
  std::filesystem::path input;   // model or state bundle
  std::filesystem::path output;  // state bundle to write
  std::optional<std::filesystem::path> scene_file;
  std::optional<int> steps;                        // overrides the scene's simulation.steps
  std::optional<std::array<double, 3>> wind_from;  // overrides wind.from
  bool dump_maps = false;
  bool resume = false;  // continue the run recorded in `output`, if any
  int checkpoint = 0;   // write the state every N steps (0: only at the end)
  std::optional<std::filesystem::path> profile, trace;
  std::optional<std::filesystem::path> frames;  // render step.NNNN.png after every step
  int frame_width = 800, frame_height = 800;    // frame size, pixels
  bool quiet = false;                           // no progress on stderr
};

/// True when this build has the renderer (OSMesa).
bool haveRenderer();

/// `windworn simulate`. Returns a JSON summary (steps, ms per step, output).
std::string simulateCommand(const SimulateOptions& options);

}  // namespace windworn
