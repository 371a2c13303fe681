// `windworn bench` (docs/design.md §7), after clpeak's run_kernel: per atlas size, ms per step of
// the six kernels and the refreshes from profiling events after warm-up, per-kernel ms, bytes moved
// per step, the bandwidth of a triad kernel on the same device in the same run, their ratio, and
// the scalar C++ reference's ms per step; the renderer's lines; the mesh pipeline's seconds per
// stage and quality metrics on the bunny at 1024^2. One JSON object per line on stdout.
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "subcommands.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/opencl_context.h"
#include "windworn/parametric.h"
#include "windworn/reference.h"
#include "windworn/render_bench.h"
#include "windworn/simulation.h"

namespace windworn {
namespace {

struct BenchOptions {
  bool quick = false;  // fewer steps and repetitions
  bool json = true;    // output is JSON lines either way
  // Meshes for the preprocess benchmark (--mesh); empty: the bunny of the libcgal-demo corpus
  // when it is installed.
  std::vector<std::string> meshes;
};

/// Best-of-N triad bandwidth in GB/s (12 bytes per element: two reads and a write).
double triadBandwidth(OpenClContext& cl, size_t elements, int repetitions) {
  const cl::Context& ctx = cl.context();
  const std::vector<float> ones(elements, 1.0f);
  cl::Buffer a(ctx, CL_MEM_READ_WRITE, elements * sizeof(float));
  cl::Buffer b(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, elements * sizeof(float),
               const_cast<float*>(ones.data()));
  cl::Buffer c(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, elements * sizeof(float),
               const_cast<float*>(ones.data()));
  cl::Kernel k = cl.kernel("triad");
  k.setArg(0, a);
  k.setArg(1, b);
  k.setArg(2, c);
  k.setArg(3, 3.0f);
  double best = 1e30;
  for (int r = 0; r < repetitions + 1; ++r) {  // the first launch is warm-up
    cl::Event e;
    cl.queue().enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(elements), cl::NullRange, nullptr,
                                    &e);
    e.wait();
    const double s = double(e.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                            e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
                     1e-9;
    if (r > 0) best = std::min(best, s);
  }
  return 12.0 * double(elements) / best * 1e-9;
}

/// The libcgal-demo corpus archive (Debian's libcgal-demo); the preprocess benchmark's default
/// mesh is its bunny, extracted with tar into a temporary directory.
constexpr const char* kCorpusArchive = "/usr/share/doc/libcgal-dev/data.tar.gz";
constexpr const char* kCorpusBunny = "data/meshes/bunny00.off";

/// One line per mesh: preprocess at 1024^2, seconds per stage and the quality metrics against
/// the preprocess targets (<= 30 s in all, hausdorff_rel <= 0.005, hits >= 0.995, 0 violations).
void preprocessBench(const BenchOptions& options) {
  namespace fs = std::filesystem;
  std::vector<std::string> meshes = options.meshes;
  fs::path extracted;
  if (meshes.empty()) {
    if (!fs::exists(kCorpusArchive)) {
      std::cout << nlohmann::json{{"bench", "preprocess"},
                                  {"skipped",
                                   std::string(kCorpusArchive) +
                                       " not found (install libcgal-demo) and no --mesh"}}
                       .dump()
                << std::endl;
      return;
    }
    extracted = fs::temp_directory_path() / fmt::format("windworn-bench-{}", ::getpid());
    fs::create_directories(extracted);
    const std::string cmd =
        fmt::format("tar -xzf {} -C {} {}", kCorpusArchive, extracted.string(), kCorpusBunny);
    if (std::system(cmd.c_str()) != 0) {
      fs::remove_all(extracted);
      throw Error("cannot extract " + std::string(kCorpusBunny) + " from " + kCorpusArchive);
    }
    meshes.push_back((extracted / kCorpusBunny).string());
  }
  for (const std::string& mesh : meshes) {
    MeshPreprocessOptions mo;
    mo.resolution = 1024;
    mo.progress = false;
    PreprocessReport r;
    const auto t0 = std::chrono::steady_clock::now();
    (void)preprocessMesh(mesh, mo, &r);
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& [name, sec] : r.seconds) stages[name] = sec;
    const bool quality = r.hausdorff_rel <= 0.005 && r.ray_hit_fraction >= 0.995 &&
                         r.heightfield_violations == 0 && r.base_watertight &&
                         !r.base_self_intersects;
    nlohmann::json line = {{"bench", "preprocess"},
                           {"mesh", fs::path(mesh).filename().string()},
                           {"input_faces", r.input_faces},
                           {"resolution", mo.resolution},
                           {"seconds", stages},
                           {"total_s", total},
                           {"hausdorff_rel", r.hausdorff_rel},
                           {"ray_hit_fraction", r.ray_hit_fraction},
                           {"atlas_coverage", r.atlas_coverage},
                           {"heightfield_violations", r.heightfield_violations},
                           {"base_faces", r.base_faces},
                           {"charts", r.charts},
                           {"holes_filled", r.holes.filled},
                           {"quality_targets_met", quality},
                           {"target_total_s", 30.0}};
    std::cout << line.dump() << std::endl;
  }
  if (!extracted.empty()) fs::remove_all(extracted);
}

int runBench(const BenchOptions& options) {
  OpenClContext cl;
  const DeviceInfo info = cl.info();
  const std::vector<int> sizes = {512, 1024, 2048};
  const int steps = options.quick ? 3 : 10;
  // Triad arrays: 3 x 128 MiB, far beyond any cache, measured once per size next to the steps.
  const size_t triad_elements = options.quick ? (size_t(1) << 24) : (size_t(1) << 25);
  for (int size : sizes) {
    ParametricOptions popt;
    popt.shape = "torus";
    popt.resolution = size;
    const ModelBundle model = makeParametricModel(popt);
    // Both physics on the same model and device: the aeolian step includes its sheltering pass.
    for (ErosionModel physics : {ErosionModel::Seed, ErosionModel::Aeolian}) {
      Scene scene;
      scene.simulation.model = physics;
      Simulation sim(cl, model, scene);
      sim.step();  // warm-up: first launches build and JIT the work-group functions
      sim.step();
      sim.resetProfile();
      for (int s = 0; s < steps; ++s) sim.step();
      const nlohmann::json profile = sim.profileJson();
      const double step_ms = profile["step_ms"]["mean"].get<double>();
      const double triad_gbps = triadBandwidth(cl, triad_elements, options.quick ? 3 : 5);
      const double bytes = sim.bytesPerStep();
      const double limit_ms = bytes / (triad_gbps * 1e9) * 1e3;

      // The scalar reference for the same step (single thread, double where the kernels use
      // float); fewer repetitions at the large sizes.
      reference::State ref = sim.referenceState(model);
      const int ref_steps = size >= 2048 || options.quick ? 1 : 2;
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 0; s < ref_steps; ++s) reference::step(ref);
      const double ref_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
          ref_steps;

      nlohmann::json line;
      line["bench"] = "simulation";
      line["model"] = modelName(physics);
      line["substeps"] = sim.substeps();
      line["device"] = info.device;
      line["atlas"] = size;
      line["texels"] = size_t(size) * size;
      line["steps_timed"] = steps;
      line["step_ms"] = step_ms;
      line["step_ms_min"] = profile["step_ms"]["min"];
      nlohmann::json kernels;
      for (const auto& k : profile["kernels"]) kernels[k["name"].get<std::string>()] = k["mean_ms"];
      line["kernel_ms"] = kernels;
      line["bytes_per_step"] = bytes;
      line["smoothing_iterations"] = sim.smoothingIterations();
      line["achieved_gbps"] = bytes / (step_ms * 1e-3) * 1e-9;
      line["triad_gbps"] = triad_gbps;
      line["bandwidth_limit_ms"] = limit_ms;
      line["ratio_to_bandwidth_limit"] = step_ms / limit_ms;
      line["reference_ms_per_step"] = ref_ms;
      line["speedup_vs_reference"] = ref_ms / step_ms;
      std::cout << line.dump() << std::endl;
    }
  }
  // Rendering: relief vs the tessellated reference on the torus after 10 real erosion steps,
  // at two atlas resolutions, and a 36-frame turntable with PNG encoding.
  for (int size : {512, 1024}) {
    ParametricOptions popt;
    popt.shape = "torus";
    popt.resolution = size;
    const ModelBundle model = makeParametricModel(popt);
    Simulation sim(cl, model, Scene{});
    for (int s = 0; s < 10; ++s) sim.step();
    RenderBenchOptions ro;
    ro.repetitions = options.quick ? 2 : 5;
    ro.turntable_frames = size == 1024 ? 36 : 0;
    for (const nlohmann::json& line : renderBenchmark(model, sim.state().displacement, ro))
      std::cout << line.dump() << std::endl;
  }
  preprocessBench(options);
  return 0;
}

}  // namespace

Subcommand addBenchCommand(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Benchmarks: one JSON object per line");
  cmd->add_flag("--quick", options->quick, "Fewer repetitions, smaller sizes");
  cmd->add_flag("--json", options->json, "JSON lines only (the default output is JSON too)");
  cmd->add_option("--mesh", options->meshes,
                  "Mesh to preprocess at 1024^2 (repeatable; default: the libcgal-demo bunny)");
  return {cmd, [options] { return runBench(*options); }};
}

}  // namespace windworn
