// Parameter sweeps (`windworn sweep SWEEP.toml -o DIR`, docs/cluster.md): a base scene and axes
// of values for scene keys (dotted paths), expanded into the cartesian grid of runs. Each run
// has its own folder (its resolved scene.toml, the state, the final frame) and a completion
// marker written last; the gather step writes the index (JSON, CSV) and a contact sheet.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "windworn/frame_range.h"

namespace windworn {

/// One varied key: `values` in order (JSON copies of the TOML values), `labels` for the index
/// and the contact sheet (the axis's `labels`, or the values as TOML).
struct SweepAxis {
  std::string key;  // dotted scene path, e.g. "wind.from", "material.0.e_max"
  std::vector<nlohmann::json> values;
  std::vector<std::string> labels;
};

/// One point of the grid: run k takes value digit_i(k) of axis i, the last axis varying fastest.
struct SweepRun {
  int index = 0;
  std::string dir;          // relative to the output: runs/NNNN
  std::string scene_toml;   // the resolved scene (model paths absolute)
  std::vector<int> choice;  // per axis, the index of its value
};

struct Sweep {
  std::filesystem::path file;
  std::vector<SweepAxis> axes;
  std::vector<SweepRun> runs;
  int frame_width = 512, frame_height = 512;  // [output] frame_size: each run's final frame
  bool heatmap = false;                       // [output] heatmap: final frames tinted by erosion
  int thumb_width = 256;                      // [output] thumb_width: contact sheet tiles
};

/// Reads a sweep file and resolves and validates every run's scene. InputError "FILE: problem"
/// (an unknown key, a bad value, an axis without values, a grid of more than 10000 runs).
Sweep readSweep(const std::filesystem::path& file);

/// True when run `run`'s outputs under `out` are complete (its marker exists).
bool sweepRunComplete(const std::filesystem::path& out, const SweepRun& run);

struct SweepCounts {
  int ran = 0, skipped = 0;
};

/// Runs the runs of `shard` that are not complete yet (a run left half-done is redone from
/// scratch); the marker runs/NNNN/complete.json is written last, atomically.
SweepCounts runSweep(const Sweep& sweep, const std::filesystem::path& out, const Shard& shard,
                     bool quiet);

/// index.json, index.csv and contact_sheet.png of a complete sweep. InputError naming the
/// output when runs are missing (listing them), before anything is written.
void gatherSweep(const Sweep& sweep, const std::filesystem::path& out);

}  // namespace windworn
