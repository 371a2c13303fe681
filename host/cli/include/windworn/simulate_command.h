// `windworn simulate` as a function `windworn run` and tests can call: a plain options struct;
// errors are thrown (InputError for the user's mistakes).
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "windworn/frame_range.h"

namespace windworn {

struct SimulateOptions {
  std::filesystem::path input;   // model or state bundle
  std::filesystem::path output;  // state bundle to write; never the input
  std::optional<std::filesystem::path> scene_file;
  std::optional<int> steps;                        // overrides the scene's simulation.steps
  std::optional<std::array<double, 3>> wind_from;  // overrides wind.from
  bool dump_maps = false;
  bool resume = false;  // continue the run recorded in `output`, if it exists (then it must be
                        //   a state bundle)
  int checkpoint = 0;   // write the state every N steps (0: only at the end)
  std::optional<std::filesystem::path> profile, trace;
  std::optional<std::filesystem::path> frames;  // render step.NNNN.png after every step
  std::optional<FrameRange> frame_range;        // only these steps' frames (every step still runs);
                                                //   must lie within the steps this run makes
  bool final_frame_only = false;                // only the frame of the run's last step
  int frame_width = 800, frame_height = 800;    // frame size, pixels
  bool frame_heatmap = false;                   // frames tinted by erosion / deposition
  bool quiet = false;                           // no progress on stderr
  std::function<void(int step)> after_step;     // called after every step and its checkpoint
};

/// Runs the simulation. Returns a JSON summary (output, step, steps run, seconds, ms per step,
/// curvature scale, warnings).
std::string simulateCommand(const SimulateOptions& options);

}  // namespace windworn
