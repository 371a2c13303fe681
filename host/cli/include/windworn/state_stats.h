// The figures `windworn stats STATE` prints: how much a run eroded and deposited, how deep and
// where (windward against lee), how rough the surface became, and what is eroded through, from
// a state bundle and its model (docs/bundles.md) and the exported surfaces (windworn/export.h).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "windworn/bundle.h"
#include "windworn/export.h"

namespace windworn {

/// Median and 99th percentile of a per-vertex figure (linear interpolation between order
/// statistics, as numpy's default percentile).
struct Spread {
  double median = 0;
  double p99 = 0;
};

/// The figures of one state. Lengths in model units; NaN where a figure is undefined (no lee
/// vertices, zero depth everywhere, no wind recorded).
struct StateStats {
  std::string model;  // the model's manifest `source` (e.g. builtin:torus, a mesh file)
  int step = 0;
  std::optional<std::array<double, 3>> wind_from;  // unit, pointing to where the wind comes from
  double diagonal = 0;                             // the model's bbox diagonal
  nlohmann::json substeps;                         // state.json `substeps`; null when absent
  nlohmann::json substeps_per_step;  // state.json `substeps_per_step`; null when absent

  // Volumes (model units³): Σ over valid texels of eroded_total (deposited_total) times the
  // texel's area |S_u × S_v| on the rest surface; net = deposited − eroded.
  double eroded_volume = 0, deposited_volume = 0, net_volume = 0;

  // Erosion depth per vertex of the exported surface: |eroded − uneroded| (same vertex order).
  size_t vertices = 0;
  double depth_mean = 0, depth_p99 = 0, depth_max = 0;

  // Windward (N·W > 0.5) and lee (N·W < −0.5) vertices by the uneroded surface's
  // area-weighted normals N; ratio = windward mean depth / lee mean depth.
  size_t windward_vertices = 0, lee_vertices = 0;
  double windward_mean_depth = 0, lee_mean_depth = 0, windward_lee_ratio = 0;

  // Normal one-ring deviation (degrees): the angle between a vertex normal and the normalized
  // sum of its neighbours' normals, each neighbour counted once per face the two share. Uneroded
  // and eroded: the whole surfaces above (eroded-through texels at the depth they stopped at);
  // export: the eroded surface `windworn export` writes, holes cut and folds untangled.
  Spread deviation_uneroded, deviation_eroded, deviation_export;
  FoldRepair export_folds;  // what the export's untangleFolds did to the eroded surface
  // Texel-scale depth roughness: RMS(depth − its one-ring mean) / RMS(depth).
  double depth_roughness = 0;

  // Faces of the exported surface (holes not cut) and those the erosion turned over: the eroded
  // face's normal points against the uneroded one's, where the map from texels to the surface
  // folds (docs/simulation.md, "Known limits"). Degenerate faces count as not turned over.
  size_t faces = 0, reversed_faces = 0;

  size_t valid_texels = 0;
  size_t eroded_through_texels = 0;  // valid texels with eroded_through > 0.5
  size_t detached_texels = 0;        // of those, the ones that fell away (eroded_through > 1.5,
                                     //   docs/simulation.md, "Thin parts")

  // Pairs of faces that intersect other than along what they share (selfIntersections), on the
  // surfaces `windworn export` writes, the model's and the state's with its holes: before the
  // export untangles them, and left after (FoldRepair). Only when asked for
  // (StatsOptions::self_intersections; the model's costs seconds on a 1024^2 atlas).
  std::optional<size_t> self_intersections_uneroded, self_intersections_eroded;
  std::optional<size_t> self_intersections_left_uneroded, self_intersections_left_eroded;
};

struct StatsOptions {
  bool self_intersections = false;
};

/// Computes the figures of `state` on `model` (the model part of the same state bundle).
/// InputError when the maps do not match the model's atlas.
StateStats computeStateStats(const ModelBundle& model, const StateData& state,
                             const StatsOptions& options = {});

/// Reads the state bundle `dir` and computes its figures. InputError naming the bundle when it
/// is not a directory, is a model bundle rather than a state, or is unreadable.
StateStats readStateStats(const std::filesystem::path& dir, const StatsOptions& options = {});

/// The figures as one JSON object (non-finite numbers as null).
nlohmann::json stateStatsJson(const StateStats& stats);

/// The figures as aligned text, one figure per line with its unit.
std::string stateStatsText(const StateStats& stats);

}  // namespace windworn
