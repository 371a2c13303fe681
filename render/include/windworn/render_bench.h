// The render benchmarks of docs/design.md §7 for `windworn bench`: ms per 800x800 frame in relief
// and mesh mode at the same atlas, their ratio and image difference (PSNR, silhouette IoU), and
// the frame rate of a turntable including PNG encoding. Figures, not pass/fail; each result is
// one JSON object.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "windworn/bundle.h"
#include "windworn/renderer.h"

namespace windworn {

struct RenderBenchOptions {
  int width = 800, height = 800;  // frame size, pixels
  int repetitions = 5;            // timed frames per mode (after one warm-up frame), >= 1
  int turntable_frames = 36;      // frames of the turntable measurement; 0 skips it
  std::array<double, 3> wind_from = {-1.0, 0.0, 0.0};
  Camera camera;                                 // the default view
  std::optional<std::filesystem::path> png_dir;  // turntable PNGs go here (default: a temporary
                                                 //   directory, removed afterwards)
};

/// Benchmarks one model with displacement `d` (e.g. a torus state after 10 steps, or
/// syntheticErosion). Returns
///   {"bench":"render","atlas":"WxH","relief_ms":..,"mesh_ms":..,"mesh_over_relief":..,
///    "psnr_db":..,"silhouette_iou":..,"base_triangles":..,"mesh_triangles":..,"renderer":..}
/// and, when turntable_frames > 0,
///   {"bench":"render_turntable","frames":N,"fps":..(with PNG encoding),"render_fps":..,
///    "png_ms":..}.
std::vector<nlohmann::json> renderBenchmark(const ModelBundle& model, const PlanarImage& d,
                                            const RenderBenchOptions& options = {});

/// A plausible eroded displacement without running the simulation (for tests and benchmarks
/// where no OpenCL is wanted): d = d0 + k * depth * (0.25 + 0.75 * max(0, N . w)^1.5), where N
/// is the original normal, w the unit wind-from direction, depth = depth_fraction * bbox
/// diagonal and k = 1 for the soft material (id 0), 0.3 for harder ones; clamped to
/// [0, max_displacement]. Seams stay consistent (gutters get the value of their partners).
PlanarImage syntheticErosion(const ModelBundle& model, const std::array<double, 3>& wind_from,
                             double depth_fraction = 0.012);

}  // namespace windworn
