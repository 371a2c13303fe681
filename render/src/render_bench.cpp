// Render benchmarks (docs/design.md §7) and the synthetic erosion used where no simulation runs.
#include "windworn/render_bench.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include <fmt/format.h>
#include <glm/glm.hpp>

#include "windworn/error.h"
#include "windworn/image_output.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {
double processCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}
}  // namespace

PlanarImage syntheticErosion(const ModelBundle& model, const std::array<double, 3>& wind_from,
                             double depth_fraction) {
  const int W = model.width, H = model.height;
  const size_t n = size_t(W) * size_t(H);
  if (model.displacement.data.size() != n || model.original_normal.data.size() != 3 * n)
    throw InputError("model", "displacement or original_normal map missing");
  const double diag = model.diagonal();
  const double len = std::hypot(wind_from[0], wind_from[1], wind_from[2]);
  if (!(len > 0)) throw InputError("wind_from", "must be non-zero");
  const glm::dvec3 w = glm::dvec3(wind_from[0], wind_from[1], wind_from[2]) / len;
  const double depth = depth_fraction * diag;
  PlanarImage d = model.displacement;
  for (size_t i = 0; i < n; ++i) {
    const double facing = model.original_normal.plane(0)[i] * w.x +
                          model.original_normal.plane(1)[i] * w.y +
                          model.original_normal.plane(2)[i] * w.z;
    const double hardness = model.material.size() == n && model.material[i] >= 1 ? 0.3 : 1.0;
    const double e = hardness * depth * (0.25 + 0.75 * std::pow(std::max(facing, 0.0), 1.5));
    d.data[i] = float(
        std::clamp(double(model.displacement.data[i]) + e, 0.0, double(model.max_displacement)));
  }
  for (const SeamEntry& s : model.seams) {
    if (s.dst >= n) continue;
    double v = 0;
    for (int k = 0; k < 4; ++k)
      v += double(s.weight[k]) * d.data[std::min<size_t>(s.src[k], n - 1)];
    d.data[s.dst] = float(v);
  }
  return d;
}

std::vector<nlohmann::json> renderBenchmark(const ModelBundle& model, const PlanarImage& d,
                                            const RenderBenchOptions& o) {
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  const int reps = std::max(1, o.repetitions);
  RenderOptions ro;
  ro.width = o.width;
  ro.height = o.height;
  Renderer renderer(ro);
  renderer.setModel(model);
  const auto upload_start = Clock::now();
  renderer.setDisplacement(d);
  const double upload_ms = ms_since(upload_start);

  // Wall time per frame, and the process CPU time (all llvmpipe threads): on a shared machine
  // the CPU time still says what a frame costs.
  struct Timing {
    double mean_ms, best_ms, cpu_ms;
  };
  auto time_mode = [&](RenderMode mode, RenderResult& last) {
    RenderOptions opt = renderer.options();
    opt.mode = mode;
    renderer.setOptions(opt);
    last = renderer.render(o.camera, o.wind_from);  // warm-up (and lazy buffers)
    double best = 1e300, total = 0;
    const double cpu0 = processCpuMs();
    for (int i = 0; i < reps; ++i) {
      last = renderer.render(o.camera, o.wind_from);
      best = std::min(best, last.render_ms);
      total += last.render_ms;
    }
    return Timing{total / reps, best, (processCpuMs() - cpu0) / reps};
  };
  RenderResult relief, mesh;
  const Timing relief_t = time_mode(RenderMode::kRelief, relief);
  const Timing mesh_t = time_mode(RenderMode::kMesh, mesh);
  const double relief_ms = relief_t.mean_ms, mesh_ms = mesh_t.mean_ms;

  size_t mesh_triangles = 0;
  {
    std::vector<uint8_t> data(model.valid.begin(), model.valid.end());
    for (const SeamEntry& s : model.seams)
      if (s.dst < data.size()) data[s.dst] = 1;
    for (int y = 0; y + 1 < model.height; ++y)
      for (int x = 0; x + 1 < model.width; ++x) {
        const size_t a = size_t(y) * model.width + x;
        if (data[a] && data[a + 1] && data[a + model.width] && data[a + model.width + 1])
          mesh_triangles += 2;
      }
  }
  std::vector<nlohmann::json> results;
  results.push_back({{"bench", "render"},
                     {"atlas", fmt::format("{}x{}", model.width, model.height)},
                     {"frame", fmt::format("{}x{}", o.width, o.height)},
                     {"relief_ms", relief_ms},
                     {"relief_best_ms", relief_t.best_ms},
                     {"relief_cpu_ms", relief_t.cpu_ms},
                     {"mesh_ms", mesh_ms},
                     {"mesh_best_ms", mesh_t.best_ms},
                     {"mesh_cpu_ms", mesh_t.cpu_ms},
                     {"mesh_over_relief", mesh_ms / std::max(relief_ms, 1e-9)},
                     {"mesh_over_relief_cpu", mesh_t.cpu_ms / std::max(relief_t.cpu_ms, 1e-9)},
                     {"psnr_db", psnrRgb(relief.rgba, mesh.rgba)},
                     {"silhouette_iou", maskIoU(relief.coverage, mesh.coverage)},
                     {"displacement_upload_ms", upload_ms},
                     {"linear_steps", ro.linear_steps},
                     {"binary_steps", ro.binary_steps},
                     {"base_triangles", model.base_mesh.position_indices.size()},
                     {"mesh_triangles", mesh_triangles},
                     {"renderer", renderer.glDescription()}});

  if (o.turntable_frames > 0) {
    RenderOptions opt = renderer.options();
    opt.mode = RenderMode::kRelief;
    renderer.setOptions(opt);
    fs::path dir;
    bool temporary = false;
    if (o.png_dir) {
      dir = *o.png_dir;
    } else {
      dir = fs::temp_directory_path() / fmt::format("windworn-bench-{}", ::getpid());
      temporary = true;
    }
    prepareOutputDirectory(dir);
    double render_total = 0, png_total = 0;
    // Serial PNG encoding time of one frame (for the report), then the turntable as `windworn
    // render --turntable` runs it: encoding on a background thread.
    {
      const RenderResult frame = renderer.render(o.camera, o.wind_from);
      const auto t1 = Clock::now();
      writeFrame(dir / "encode-probe.png", frame, FrameFormat::kPng);
      png_total = ms_since(t1);
    }
    const auto start = Clock::now();
    const double cpu0 = processCpuMs();
    {
      AsyncFrameWriter writer;
      for (int i = 1; i <= o.turntable_frames; ++i) {
        Camera c = o.camera;
        c.azimuth += 360.0 * (i - 1) / o.turntable_frames;
        const auto t0 = Clock::now();
        RenderResult frame = renderer.render(c, o.wind_from);
        render_total += ms_since(t0);
        writer.write(dir / turntableFrameName(i), std::move(frame), FrameFormat::kPng);
      }
      writer.finish();
    }
    const double total = ms_since(start);
    const double cpu_total = processCpuMs() - cpu0;
    if (temporary) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
    const int n = o.turntable_frames;
    results.push_back({{"bench", "render_turntable"},
                       {"atlas", fmt::format("{}x{}", model.width, model.height)},
                       {"frame", fmt::format("{}x{}", o.width, o.height)},
                       {"frames", n},
                       {"fps", 1000.0 * n / total},
                       {"render_fps", 1000.0 * n / render_total},
                       {"render_ms", render_total / n},
                       {"cpu_ms_per_frame", cpu_total / n},
                       {"png_ms", png_total}});
  }
  return results;
}

}  // namespace windworn
