// The erosion simulation on an OpenCL device (seed §3.4, docs/design.md §4): the model's maps live
// in device buffers; each step runs the six kernels of kernels/ in order with the gutter refreshes
// between them, and every enqueue is timed with OpenCL profiling events (simulation.cpp drives
// the kernels, simulation_profile.cpp turns the events into profiles and traces).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CL/opencl.hpp>
#include <nlohmann/json.hpp>

#include "windworn/base_projection.h"
#include "windworn/bundle.h"
#include "windworn/opencl_context.h"
#include "windworn/reference.h"
#include "windworn/scene.h"
#include "windworn/simulation_inputs.h"
#include "windworn/thin_parts.h"

namespace windworn {

/// Timing of one kernel over a run, from profiling events (milliseconds).
struct KernelProfile {
  std::string name;
  uint64_t count = 0;
  double total_ms = 0, min_ms = 0, max_ms = 0;
  double mean_ms() const { return count ? total_ms / double(count) : 0.0; }
};

class Simulation {
 public:
  /// Uploads the model. With `resume`, continues from that state (same scene parameters,
  /// curvature scale and step) bit-identically; otherwise starts at step 0 from d0.
  Simulation(OpenClContext& cl, const ModelBundle& model, const Scene& scene,
             const StateData* resume = nullptr);

  /// Runs one step: per sub-step erosion_height, write_erosion, refresh, lowpass, add_erosion,
  /// refresh; on the simulated clock (docs/simulation.md, "Stability and time") update_normals,
  /// update_curvature and the curvature at the feature size, then the sheltering pass when due
  /// (aeolian model, every shelter_interval units of simulated time). At the step's end, with
  /// thin parts on, the host passes of updateThinParts.
  void step();
  int stepIndex() const { return step_; }

  /// The state after the last step (reads device buffers back; blocks).
  StateData state() const;
  /// The maps `--dump-maps` writes: displacement, erosion, normal, mean_curvature, curvature.
  std::vector<NamedMap> dumpMaps() const;
  /// Reads back one device map by name ("offset", "normal", "mean_curvature", "curvature",
  /// "height" (2 planes: isotropic and directional coefficient), "erosion", "filtered",
  /// "eroded_total", "deposited_total", "through", "exposure", "thickness").
  PlanarImage readMap(const std::string& name) const;

  const std::vector<std::string>& warnings() const { return warnings_; }
  double curvatureScale() const { return curvature_scale_; }
  const WwSimParams& params() const { return params_; }
  /// Base-mesh smoother iterations per curvature update (from the feature size).
  int smoothingIterations() const { return smoothing_iterations_; }
  /// Sub-steps per step (from the stability bounds) and the physics run.
  int substeps() const { return substeps_; }
  ErosionModel model() const { return model_; }
  /// Diffusion coefficient of the curvature feedback, model units^2 per step.
  double feedbackDiffusion() const { return diffusion_; }
  const BaseProjection& projection() const { return projection_; }

  /// A host mirror of the initial device state for the scalar reference (tests, bench).
  reference::State referenceState(const ModelBundle& model) const;

  /// Per-kernel profile since construction (the init pass excluded), in launch order.
  std::vector<KernelProfile> profile() const;
  /// profile.json contents: device, per-kernel count/total/mean/min/max, per-step totals.
  nlohmann::json profileJson() const;
  /// Chrome trace-event JSON (opens in Perfetto / chrome://tracing).
  nlohmann::json traceJson() const;
  /// Bytes the per-texel kernels and the refreshes read and write per step (all sub-steps, the
  /// sheltering pass amortized over its interval), counting each buffer element once per texel
  /// touched (the memory traffic that bounds a step). The base smoother's few-thousand-vertex
  /// buffers and the shelter map stay in cache and are not counted.
  double bytesPerStep() const;
  /// Drops collected timings (bench warm-up).
  void resetProfile();

 private:
  struct Launch {
    std::string name;
    int step;
    cl::Event event;
  };
  struct Timing {
    std::string name;
    int step;
    cl_ulong start, end;
  };
  cl::Buffer& buffer(const std::string& name);
  const cl::Buffer& buffer(const std::string& name) const;
  void enqueue(const std::string& name, cl::Kernel& k, const cl::NDRange& global);
  /// Sets the kernel's arguments in order and enqueues it.
  template <typename... Args>
  void launch(const std::string& name, const cl::NDRange& global, const Args&... args) {
    cl::Kernel& k = kernels_.at(name);
    cl_uint index = 0;
    (k.setArg(index++, args), ...);
    enqueue(name, k, global);
  }
  void refresh(cl::Buffer& map, cl_uint channels);
  void updateGeometry();  // update_normals, update_curvature, base-scale curvature
  void setUpShelter(const ModelBundle& model, double diagonal);
  void shelter();  // shelter_clear, shelter_splat, shelter_exposure
  void restrictCurvature();
  void collectTimings() const;
  /// After a step's kernels, with thin parts on (docs/simulation.md, "Thin parts"): the walls
  /// whose two sides met are eroded through on both, the pieces erosion cut off fall away, and
  /// the clamp follows the far sides' erosion. A host pass over the read-back maps.
  void updateThinParts();

  OpenClContext& cl_;
  int width_, height_;
  size_t texels_;
  cl_uint seam_count_;
  int step_ = 0;
  double curvature_scale_ = 1.0;
  double diffusion_ = 0.0;
  int smoothing_iterations_ = 0;
  int substeps_ = 1;
  int geometry_interval_ = 1;  // sub-steps between curvature updates
  ErosionModel model_ = ErosionModel::Seed;
  double erosion_scale_ = 0;  // model units per soil unit (per step, dt = 1)
  double feature_size_ = 0;
  double shelter_distance_ = 0, shelter_pixel_ = 0;
  int shelter_interval_ = 1;
  std::vector<float> thickness_;  // add_erosion's clamp map as uploaded (thinPartClamp)
  // With thin parts on: what the clamp is made of, the texels across each thin part, the
  // surface's pieces, and `through` as the last pass left it.
  ThinPartLimits thin_limits_;
  OppositeTexels opposite_;
  std::optional<SurfacePieces> pieces_;
  std::vector<float> through_before_;
  BaseProjection projection_;
  Scene scene_;
  WwSimParams params_{};
  std::vector<std::string> warnings_;
  std::map<std::string, cl::Buffer> buffers_;
  cl::Buffer params_buffer_, seams_buffer_;
  std::map<std::string, cl::Kernel> kernels_;
  mutable std::vector<Launch> pending_;
  mutable std::vector<Timing> timings_;
  bool record_ = false;
};

}  // namespace windworn
