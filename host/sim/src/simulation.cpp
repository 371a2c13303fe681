// The simulation driver (see simulation.h): set-up, the kernel launches of a step, read-backs.
// Device buffers mirror the model's planar maps; the host only touches them at start-up and for
// read-backs.
#include "windworn/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/kernel_params.h"

namespace windworn {

static_assert(sizeof(WwMaterial) == 16);
static_assert(sizeof(WwSimParams) == 64 + 16 * WW_MAX_MATERIALS);
static_assert(offsetof(WwSimParams, wind) == 16);
static_assert(offsetof(WwSimParams, materials) == 64);
// SeamEntry is uploaded as it is: the layout of the kernels' WwSeam (windworn_shared.h).
static_assert(sizeof(SeamEntry) == 36 && offsetof(SeamEntry, src) == 4 &&
              offsetof(SeamEntry, weight) == 20);

namespace {

/// The auto curvature scale: the given percentile of |H| over the base vertices (H at the
/// base-mesh scale); scale-invariant.
double curvaturePercentile(const std::vector<float>& vertex_curvature, double percentile,
                           double diagonal) {
  std::vector<float> values;
  values.reserve(vertex_curvature.size());
  for (float v : vertex_curvature)
    if (std::isfinite(v)) values.push_back(std::abs(v));
  if (values.empty()) return 1.0 / diagonal;
  const size_t k =
      std::min(values.size() - 1, size_t(percentile * double(values.size() - 1) + 0.5));
  std::nth_element(values.begin(), values.begin() + ptrdiff_t(k), values.end());
  const double v = values[k];
  // A flat model has no curvature to normalize by: fall back to the curvature of a sphere
  // with the model's diagonal.
  return v > 1e-9 / diagonal ? v : 1.0 / diagonal;
}

/// The steepest slope of H(kappa) over [-1, 1] for any material, soil units per unit kappa,
/// with the strongest wind (Wt = 1 + basicW).
double steepestErosionSlope(const WwSimParams& p) {
  double slope = 0;
  const double wt = 1.0 + p.basic_wind;
  for (int m = 0; m < p.material_count; ++m) {
    const WwMaterial& mat = p.materials[m];
    for (int i = 0; i <= 100; ++i) {
      const double k = i / 100.0;
      const double r = reference::erosionResistance(mat, k);
      const double dr = double(mat.r[1]) + 2.0 * k * double(mat.r[2]);
      slope = std::max(slope, wt * std::abs(dr) / (r * r));
    }
    slope = std::max(slope, double(p.deposition_rate) * wt * double(mat.r[3]));
  }
  return slope;
}

}  // namespace

Simulation::Simulation(OpenClContext& cl, const ModelBundle& model, const Scene& scene,
                       const StateData* resume)
    : cl_(cl),
      width_(model.width),
      height_(model.height),
      texels_(size_t(model.width) * size_t(model.height)),
      seam_count_(cl_uint(model.seams.size())),
      scene_(scene) {
  const cl::Context& ctx = cl_.context();
  auto upload = [&](const std::string& name, const void* data, size_t bytes) {
    buffers_[name] =
        cl::Buffer(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(data));
  };
  auto zeros = [&](const std::string& name, size_t floats) {
    const std::vector<float> z(floats, 0.0f);
    upload(name, z.data(), floats * sizeof(float));
  };
  projection_ = buildBaseProjection(model);
  try {
    const std::vector<uint8_t> flags = simulationFlags(model);
    upload("flags", flags.data(), flags.size());
    upload("material", model.material.data(), model.material.size());
    upload("d0", model.displacement.data.data(), texels_ * sizeof(float));
    upload("base_normal", model.base_normal.data.data(), 3 * texels_ * sizeof(float));
    upload("surface_derivatives", model.surface_derivatives.data.data(),
           15 * texels_ * sizeof(float));
    if (resume) {
      upload("offset", resume->offset.data.data(), texels_ * sizeof(float));
      upload("eroded_total", resume->eroded_total.data.data(), texels_ * sizeof(float));
      upload("deposited_total", resume->deposited_total.data.data(), texels_ * sizeof(float));
      step_ = resume->step;
    } else {
      zeros("offset", texels_);
      zeros("eroded_total", texels_);
      zeros("deposited_total", texels_);
    }
    zeros("normal", 3 * texels_);
    const BaseProjection& bp = projection_;
    auto upload_vec = [&](const std::string& name, const auto& v) {
      upload(name, v.data(), std::max<size_t>(1, v.size()) * sizeof(v[0]));
    };
    upload_vec("texel_vertices", bp.texel_vertices);
    upload_vec("texel_weights", bp.texel_weights);
    upload_vec("restrict_offsets", bp.restrict_offsets);
    upload_vec("restrict_texels", bp.restrict_texels);
    upload_vec("restrict_weights", bp.restrict_weights);
    upload_vec("adjacency_offsets", bp.adjacency_offsets);
    upload_vec("adjacency", bp.adjacency);
    upload_vec("adjacency_weights", bp.adjacency_weights);
    zeros("vertex_a", bp.vertex_count);
    zeros("vertex_b", bp.vertex_count);
    for (const char* name : {"mean_curvature", "curvature", "height", "erosion", "filtered"})
      zeros(name, texels_);
    const size_t seam_bytes = std::max<size_t>(1, model.seams.size()) * sizeof(SeamEntry);
    seams_buffer_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, seam_bytes);
    if (!model.seams.empty())
      cl_.queue().enqueueWriteBuffer(seams_buffer_, CL_TRUE, 0,
                                     model.seams.size() * sizeof(SeamEntry), model.seams.data());
    for (const char* k : {"erosion_height", "write_erosion", "lowpass", "add_erosion",
                          "update_normals", "update_curvature", "restrict_to_base", "smooth_base",
                          "prolong_from_base", "refresh_gutters"})
      kernels_[k] = cl_.kernel(k);

    // Initial geometry: normals and curvature of the current surface. The curvature scale is
    // fixed once per run (stored in the state, so resumed runs normalize identically).
    const double diagonal = model.diagonal();
    double scale = 1.0;
    if (resume && resume->info.contains("curvature_scale"))
      scale = resume->info["curvature_scale"].get<double>();
    else if (scene.simulation.curvature_scale)
      scale = *scene.simulation.curvature_scale;
    // The curvature scale comes from the base-scale curvature before smoothing (the smoother
    // iterations depend on it through the stability bound).
    ResolvedParams resolved =
        resolveParams(scene, width_, height_, diagonal, model.max_displacement, scale);
    params_ = resolved.params;
    warnings_ = resolved.warnings;
    params_buffer_ =
        cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof params_, &params_);
    refresh(buffer("offset"), 1);
    if (!resume && !scene.simulation.curvature_scale) {
      smoothing_iterations_ = 0;
      updateGeometry();
      std::vector<float> vertex(projection_.vertex_count);
      cl_.queue().enqueueReadBuffer(buffer("vertex_a"), CL_TRUE, 0, vertex.size() * sizeof(float),
                                    vertex.data());
      scale = curvaturePercentile(vertex, scene.simulation.curvature_percentile, diagonal);
      params_.inv_curvature_scale = float(1.0 / scale);
      cl_.queue().enqueueWriteBuffer(params_buffer_, CL_TRUE, 0, sizeof params_, &params_);
    }
    // Stability: the curvature feedback is a diffusion with coefficient
    // D = erosion_scale * max |dH/dkappa| / (2 * curvature_scale) (mean curvature changes by
    // half the Laplacian of a normal offset); the base-scale smoothing must be at least that
    // wide (docs/simulation.md, "Stability").
    diffusion_ = double(params_.erosion_scale) * steepestErosionSlope(params_) / (2.0 * scale);
    smoothing_iterations_ = stableSmoothingIterations(diffusion_, projection_);
    updateGeometry();
    curvature_scale_ = scale;
    cl_.queue().finish();
    pending_.clear();
    record_ = true;
  } catch (const cl::Error& e) {
    throw Error("setting up the simulation: " + describeClError(e));
  }
}

cl::Buffer& Simulation::buffer(const std::string& name) {
  auto it = buffers_.find(name);
  WINDWORN_CHECK(it != buffers_.end());
  return it->second;
}

const cl::Buffer& Simulation::buffer(const std::string& name) const {
  auto it = buffers_.find(name);
  WINDWORN_CHECK(it != buffers_.end());
  return it->second;
}

void Simulation::enqueue(const std::string& name, cl::Kernel& k, const cl::NDRange& global) {
  cl::Event event;
  cl_.queue().enqueueNDRangeKernel(k, cl::NullRange, global, cl::NullRange, nullptr, &event);
  if (record_) pending_.push_back({name, step_, event});
}

void Simulation::refresh(cl::Buffer& map, cl_uint channels) {
  if (seam_count_ == 0) return;
  launch("refresh_gutters", cl::NDRange(seam_count_), seams_buffer_, seam_count_, cl_uint(texels_),
         channels, map);
}

void Simulation::updateGeometry() {
  const cl::NDRange grid{size_t(width_), size_t(height_)};
  launch("update_normals", grid, params_buffer_, buffer("offset"), buffer("base_normal"),
         buffer("surface_derivatives"), buffer("flags"), buffer("normal"));
  launch("update_curvature", grid, params_buffer_, buffer("offset"), buffer("base_normal"),
         buffer("surface_derivatives"), buffer("normal"), buffer("flags"),
         buffer("mean_curvature"));
  restrictCurvature();
}

void Simulation::restrictCurvature() {
  const cl_uint vertices = projection_.vertex_count;
  launch("restrict_to_base", cl::NDRange(vertices), buffer("restrict_offsets"),
         buffer("restrict_texels"), buffer("restrict_weights"), buffer("mean_curvature"), vertices,
         buffer("vertex_a"));
  // Ping-pong between the two vertex buffers; prolongation reads whichever holds the result.
  for (int it = 0; it < smoothing_iterations_; ++it) {
    const bool even = it % 2 == 0;
    launch("smooth_base", cl::NDRange(vertices), buffer("adjacency_offsets"), buffer("adjacency"),
           buffer("adjacency_weights"), buffer(even ? "vertex_a" : "vertex_b"), vertices,
           kSmoothingLambda, buffer(even ? "vertex_b" : "vertex_a"));
  }
  const bool in_b = smoothing_iterations_ % 2 == 1;
  launch("prolong_from_base", cl::NDRange(texels_), params_buffer_, buffer("texel_vertices"),
         buffer("texel_weights"), buffer(in_b ? "vertex_b" : "vertex_a"), buffer("flags"),
         buffer("curvature"));
}

void Simulation::step() {
  ++step_;  // every launch of this step is tagged with its 1-based index
  try {
    const cl::NDRange texels{texels_}, grid{size_t(width_), size_t(height_)};
    launch("erosion_height", texels, params_buffer_, buffer("normal"), buffer("curvature"),
           buffer("material"), buffer("flags"), buffer("height"));
    launch("write_erosion", texels, params_buffer_, buffer("height"), buffer("flags"),
           buffer("erosion"));
    refresh(buffer("erosion"), 1);
    launch("lowpass", grid, params_buffer_, buffer("erosion"), buffer("flags"), buffer("filtered"));
    launch("add_erosion", texels, params_buffer_, buffer("filtered"), buffer("d0"), buffer("flags"),
           buffer("offset"), buffer("eroded_total"), buffer("deposited_total"));
    refresh(buffer("offset"), 1);
    updateGeometry();
    // Keep the event list short on long runs: resolve timings every few steps.
    if (pending_.size() > 256) collectTimings();
  } catch (const cl::Error& e) {
    throw Error(fmt::format("simulation step {}: {}", step_, describeClError(e)));
  }
}

PlanarImage Simulation::readMap(const std::string& name) const {
  const int channels = name == "normal" ? 3 : 1;
  PlanarImage image(width_, height_, channels);
  try {
    cl_.queue().enqueueReadBuffer(buffer(name), CL_TRUE, 0, image.data.size() * sizeof(float),
                                  image.data.data());
  } catch (const cl::Error& e) {
    throw Error("reading back " + name + ": " + describeClError(e));
  }
  return image;
}

StateData Simulation::state() const {
  StateData s;
  s.step = step_;
  s.offset = readMap("offset");
  s.eroded_total = readMap("eroded_total");
  s.deposited_total = readMap("deposited_total");
  std::vector<float> d0(texels_);
  cl_.queue().enqueueReadBuffer(buffer("d0"), CL_TRUE, 0, texels_ * sizeof(float), d0.data());
  s.displacement = PlanarImage(width_, height_, 1);
  for (size_t i = 0; i < texels_; ++i) s.displacement.data[i] = d0[i] + s.offset.data[i];
  s.info["scene"] = nlohmann::json::parse(sceneToJson(scene_));
  s.info["curvature_scale"] = curvature_scale_;
  s.info["smoothing_iterations"] = smoothing_iterations_;
  s.info["feedback_diffusion"] = diffusion_;
  s.info["resolved"] = {{"basic_wind", params_.basic_wind},
                        {"erosion_scale", params_.erosion_scale},
                        {"wind_from_unit", {params_.wind[0], params_.wind[1], params_.wind[2]}}};
  s.info["warnings"] = warnings_;
  return s;
}

std::vector<NamedMap> Simulation::dumpMaps() const {
  std::vector<NamedMap> maps;
  maps.push_back({"displacement", state().displacement});
  maps.push_back({"erosion", readMap("filtered")});
  maps.push_back({"normal", readMap("normal")});
  maps.push_back({"mean_curvature", readMap("mean_curvature")});
  maps.push_back({"curvature", readMap("curvature")});
  return maps;
}

reference::State Simulation::referenceState(const ModelBundle& model) const {
  reference::State s;
  s.params = params_;
  s.offset.assign(texels_, 0.0f);
  s.d0 = model.displacement.data;
  s.base_normal = model.base_normal.data;
  s.surface_derivatives = model.surface_derivatives.data;
  s.normal.assign(3 * texels_, 0.0f);
  for (auto* v : {&s.mean_curvature, &s.curvature, &s.height, &s.erosion, &s.filtered,
                  &s.eroded_total, &s.deposited_total})
    v->assign(texels_, 0.0f);
  s.material = model.material;
  s.flags = simulationFlags(model);
  s.seams = model.seams;
  s.vertex_count = projection_.vertex_count;
  s.smoothing_iterations = smoothing_iterations_;
  s.smoothing_lambda = kSmoothingLambda;
  s.texel_vertices = projection_.texel_vertices;
  s.texel_weights = projection_.texel_weights;
  s.restrict_offsets = projection_.restrict_offsets;
  s.restrict_texels = projection_.restrict_texels;
  s.restrict_weights = projection_.restrict_weights;
  s.adjacency_offsets = projection_.adjacency_offsets;
  s.adjacency = projection_.adjacency;
  s.adjacency_weights = projection_.adjacency_weights;
  reference::updateGeometry(s);
  return s;
}

}  // namespace windworn
