// `windworn run [SCENE]` as a function the sweep and tests can call: preprocess or load the
// scene's model, simulate it with step frames, write the state, and a turntable and contact
// sheet of the result, into one directory.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "windworn/frame_range.h"

namespace windworn {

struct RunOptions {
  std::string scene_file;  // empty: the built-in torus demo
  std::filesystem::path output = "windworn-out";
  int frame_width = 800, frame_height = 800;  // --frame-size: step and turntable frames
  bool heatmap = false;                       // step frames tinted by erosion / deposition
  int turntable = 36;                         // --turntable N (0: none)
  std::optional<FrameRange> frames;           // --frames: only these step frames
  bool final_frame_only = false;              // only the last step's frame (the sweep's runs)
  bool profile = true;                        // profile.json and trace.json (they hold timings)
  bool contact_sheet = true;                  // contact_sheet.png of the step frames
  bool quiet = false;                         // fewer progress lines
};

/// Runs a scene; returns simulate's JSON summary (windworn/simulate_command.h).
nlohmann::json runScene(const RunOptions& options);

}  // namespace windworn
