// The simulation driver (see simulation.h): set-up, the kernel launches of a step, read-backs.
// Device buffers mirror the model's planar maps; the host only touches them at start-up and for
// read-backs.
#include "windworn/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "windworn/error.h"
#include "windworn/kernel_params.h"

namespace windworn {

static_assert(sizeof(WwMaterial) == 16);
static_assert(sizeof(WwSimParams) == 128 + 16 * WW_MAX_MATERIALS);
static_assert(offsetof(WwSimParams, wind) == 16);
static_assert(offsetof(WwSimParams, shelter_u) == 32 && offsetof(WwSimParams, shelter_v) == 48);
static_assert(offsetof(WwSimParams, basic_wind) == 64 && offsetof(WwSimParams, model) == 112);
static_assert(offsetof(WwSimParams, materials) == 128);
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

/// The wind terms' largest values (soil units): the isotropic part and the directional part at
/// full exposure, for the kernels' model.
double isotropicWind(const WwSimParams& p) {
  return p.model == WW_MODEL_AEOLIAN ? double(p.wind_gain) * p.weathering : double(p.basic_wind);
}
double directionalWind(const WwSimParams& p) {
  return double(p.wind_strength) * (p.model == WW_MODEL_AEOLIAN ? double(p.wind_gain) : 1.0);
}

/// The steepest slope of H(kappa) over [-1, 1] for any material, soil units per unit kappa,
/// with the strongest wind (the curvature response C of erosion_height).
double steepestErosionSlope(const WwSimParams& p) {
  double slope = 0;
  const double wt = isotropicWind(p) + directionalWind(p);
  const double t = p.transition;
  for (int m = 0; m < p.material_count; ++m) {
    const WwMaterial& mat = p.materials[m];
    for (int i = 0; i <= 100; ++i) {
      const double k = i / 100.0;
      const double r = reference::erosionResistance(mat, k);
      const double dr = double(mat.r[1]) + 2.0 * k * double(mat.r[2]);
      slope = std::max(slope, wt * std::abs(dr) / (r * r));
    }
    slope = std::max(slope, wt * double(mat.r[3]) * (1.0 + double(p.deposition_rate) * t) / t);
    slope = std::max(slope, double(p.deposition_rate) * wt * double(mat.r[3]));
  }
  return slope;
}

/// The largest erosion or deposition speed, soil units per step.
double fastestErosion(const WwSimParams& p) {
  double c = 0;
  for (int m = 0; m < p.material_count; ++m) {
    const WwMaterial& mat = p.materials[m];
    c = std::max({c, 1.0 / reference::erosionResistance(mat, 1.0), double(mat.r[3]),
                  double(p.deposition_rate) * double(mat.r[3])});
  }
  return c * (isotropicWind(p) + directionalWind(p));
}

/// The texel spacing (model units, |S_u| and |S_v|) at quantile q over the valid texels.
/// |S_u| (c = 0) or |S_v| (c = 3) at texel i: the texel spacing along that axis.
double texelStep(const ModelBundle& model, size_t c, size_t i) {
  const size_t n = size_t(model.width) * size_t(model.height);
  const std::vector<float>& sd = model.surface_derivatives.data;
  const double x = sd[c * n + i], y = sd[(c + 1) * n + i], z = sd[(c + 2) * n + i];
  return std::sqrt(x * x + y * y + z * z);
}

double texelSpacing(const ModelBundle& model, double q) {
  const size_t n = size_t(model.width) * size_t(model.height);
  std::vector<double> h;
  h.reserve(2 * n);
  for (size_t i = 0; i < n; ++i) {
    if (!model.valid[i]) continue;
    for (size_t c : {size_t(0), size_t(3)}) {
      const double len = texelStep(model, c, i);
      if (len > 0 && std::isfinite(len)) h.push_back(len);
    }
  }
  if (h.empty()) return model.diagonal() / std::max(model.width, model.height);
  const size_t k = std::min(h.size() - 1, size_t(q * double(h.size() - 1)));
  std::nth_element(h.begin(), h.begin() + ptrdiff_t(k), h.end());
  return h[k];
}

/// The global size of the kernels that cover WW_ROW_SPAN texels of a row per work-item
/// (write_erosion, update_curvature).
cl::NDRange rowSpanGrid(int width, int height) {
  return cl::NDRange{size_t((width + WW_ROW_SPAN - 1) / WW_ROW_SPAN), size_t(height)};
}

/// How deep a texel may erode before its rays cross, as a fraction of the depth below the base
/// at which they do (the surface passes it only by turning inside out).
constexpr double kFocalFraction = 0.95;
/// The cut applies to thin parts only: where half the part's thickness is at most this many
/// times the depth left to the crossing. Under the rims of thin parts both sides' fronts meet
/// there; under a sharp edge of a thick part (a relief's rim, the bottom rim of a statue) the
/// rays cross too, but the surface beyond is still there, only parameterized backwards, and a
/// cut would open slits into the solid (docs/simulation.md, "Thin parts").
constexpr double kCutThinness = 8.0;

/// What the erosion clamp is made of (docs/simulation.md, "Thin parts"; thinPartClamp combines
/// them): the model's thickness, limited so that it grows by at most twice the texel spacing
/// from texel to texel (the clamp then has no cliff steeper than 45 degrees where the bake's
/// rays exit different parts from neighbouring texels; two raster passes of a chamfer transform
/// over the valid texels); and, in thin parts (kCutThinness), the cut at twice the depth below
/// the rest surface at which the texel's rays cross their neighbours' (kFocalFraction of
/// focalDepths, less d0): a texel that gets there is eroded through rather than folded.
ThinPartLimits limitedThickness(const ModelBundle& model) {
  const int W = model.width, H = model.height;
  const size_t n = size_t(W) * size_t(H);
  ThinPartLimits out;
  std::vector<float>& t = out.thickness;
  t.assign(n, kUnknownThickness);
  out.cut.assign(n, kUnknownThickness);
  if (model.thickness.data.size() == n) t = model.thickness.data;
  std::vector<float> step(n, 0.0f);  // twice the mean spacing
  for (size_t i = 0; i < n; ++i)
    if (model.valid[i]) step[i] = float(texelStep(model, 0, i) + texelStep(model, 3, i));
  auto relax = [&](size_t i, size_t j) {
    if (model.valid[i] && model.valid[j] && t[j] < kUnknownThickness)
      t[i] = std::min(t[i], t[j] + step[i]);
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      if (x > 0) relax(i, i - 1);
      if (y > 0) relax(i, i - size_t(W));
    }
  for (int y = H - 1; y >= 0; --y)
    for (int x = W - 1; x >= 0; --x) {
      const size_t i = size_t(y) * W + x;
      if (x + 1 < W) relax(i, i + 1);
      if (y + 1 < H) relax(i, i + size_t(W));
    }
  const std::vector<double> focal_depths = focalDepths(model);
  for (size_t i = 0; i < n; ++i) {
    if (!model.valid[i]) continue;
    const double focal = focal_depths[i];
    if (!std::isfinite(focal)) continue;
    const double limit = 2.0 * (kFocalFraction * focal - double(model.displacement.data[i]));
    if (double(t[i]) > kCutThinness * limit) continue;  // a thick part: no cut
    out.cut[i] = float(std::max(limit, 0.0));
  }
  return out;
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
  const double diagonal = model.diagonal();
  feature_size_ =
      scene.simulation.feature_size ? *scene.simulation.feature_size : kAutoFeatureSize * diagonal;
  projection_ = buildBaseProjection(model, kSmoothingEdgePerFeature * feature_size_);
  try {
    const std::vector<uint8_t> flags = simulationFlags(model);
    upload("flags", flags.data(), flags.size());
    upload("material", model.material.data(), model.material.size());
    upload("d0", model.displacement.data.data(), texels_ * sizeof(float));
    upload("base_position", model.base_position.data.data(), 3 * texels_ * sizeof(float));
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
    if (resume && resume->eroded_through.data.size() == texels_)
      through_before_ = resume->eroded_through.data;
    else
      through_before_.assign(texels_, 0.0f);
    upload("through", through_before_.data(), texels_ * sizeof(float));
    if (scene.simulation.thin_parts) {
      thin_limits_ = limitedThickness(model);
      opposite_ = findOppositeTexels(model);
      pieces_.emplace(model);
      thinPartClamp(thin_limits_, opposite_,
                    resume ? resume->offset.data : std::vector<float>(texels_, 0.0f), thickness_);
    } else {
      thickness_.assign(texels_, kUnknownThickness);
    }
    upload("thickness", thickness_.data(), texels_ * sizeof(float));
    zeros("normal", 3 * texels_);
    zeros("height", 2 * texels_);
    const std::vector<float> ones(texels_, 1.0f);
    upload("exposure", ones.data(), texels_ * sizeof(float));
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
    for (const char* name : {"mean_curvature", "area_ratio", "curvature", "erosion", "filtered"})
      zeros(name, texels_);
    const size_t seam_bytes = std::max<size_t>(1, model.seams.size()) * sizeof(SeamEntry);
    seams_buffer_ = cl::Buffer(ctx, CL_MEM_READ_ONLY, seam_bytes);
    if (!model.seams.empty())
      cl_.queue().enqueueWriteBuffer(seams_buffer_, CL_TRUE, 0,
                                     model.seams.size() * sizeof(SeamEntry), model.seams.data());
    for (const char* k :
         {"erosion_height", "write_erosion", "lowpass", "add_erosion", "update_normals",
          "update_curvature", "restrict_to_base", "smooth_base", "prolong_from_base",
          "refresh_gutters", "shelter_clear", "shelter_splat", "shelter_exposure"})
      kernels_[k] = cl_.kernel(k);

    // Curvature at the feature size: the restriction to the base mesh plus as many smoother
    // iterations as make the kernel's variance (feature_size / 2)^2 (docs/simulation.md).
    smoothing_iterations_ =
        windworn::smoothingIterations(0.25 * feature_size_ * feature_size_, projection_);
    const double kernel_variance =
        projection_.iteration_variance * (smoothing_iterations_ + 1.0 / 3.0);

    // The curvature scale is fixed once per run (stored in the state, so resumed runs normalize
    // identically); "auto" measures it on the initial surface at the feature size.
    double scale = 1.0;
    if (resume && resume->info.contains("curvature_scale"))
      scale = resume->info["curvature_scale"].get<double>();
    else if (scene.simulation.curvature_scale)
      scale = *scene.simulation.curvature_scale;
    ResolvedParams resolved =
        resolveParams(scene, width_, height_, diagonal, model.max_displacement, scale,
                      model.manifest.contains("shape"));
    params_ = resolved.params;
    model_ = resolved.model;
    erosion_scale_ = resolved.erosion_scale;
    warnings_ = resolved.warnings;
    params_buffer_ =
        cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof params_, &params_);
    refresh(buffer("offset"), 1);
    if (!resume && !scene.simulation.curvature_scale) {
      updateGeometry();
      std::vector<float> vertex(projection_.vertex_count);
      const bool in_b = smoothing_iterations_ % 2 == 1;
      cl_.queue().enqueueReadBuffer(buffer(in_b ? "vertex_b" : "vertex_a"), CL_TRUE, 0,
                                    vertex.size() * sizeof(float), vertex.data());
      scale = curvaturePercentile(vertex, scene.simulation.curvature_percentile, diagonal);
      params_.inv_curvature_scale = float(1.0 / scale);
    }
    curvature_scale_ = scale;

    // Sub-steps (docs/simulation.md, "Stability and time"): the monotone update needs the erosion
    // of a sub-step below the texel spacing (CFL), and the curvature feedback, a diffusion with
    // coefficient D = erosion * max |dH/dkappa| / (2 * curvature_scale) per step, needs
    // D * dt_sub < e/2 * the variance of the curvature kernel (asked with a factor 2).
    const double per_step = erosion_scale_ * scene.simulation.dt;
    diffusion_ = per_step * steepestErosionSlope(params_) / (2.0 * scale);
    const double spacing = texelSpacing(model, 0.02);
    const double cfl = per_step * fastestErosion(params_) * 2.0 / spacing / kCflNumber;
    const double feedback = 4.0 * diffusion_ / (std::exp(1.0) * kernel_variance);
    const int needed =
        int(std::clamp(std::ceil(std::max({cfl, feedback, 1.0})), 1.0, double(kMaxSubsteps)));
    if (std::max(cfl, feedback) > kMaxSubsteps)
      warnings_.push_back(fmt::format(
          "the erosion per step needs {:.0f} sub-steps to stay stable; capped at {} (lower "
          "simulation.dt or erosion_scale, or raise feature_size)",
          std::ceil(std::max(cfl, feedback)), kMaxSubsteps));
    // The curvature (and the normals) follow the surface on the simulated clock rather than per
    // step: as often per unit of dt as the feedback bound asks, at least kMinCurvatureUpdates
    // times, and at every step's end; the sub-steps are a multiple of the updates per step. So
    // steps = 2N, dt = 0.5 updates at the same times as steps = N, dt = 1, and the schedule does
    // not change with the atlas resolution (or, with curvature_every_substep, at every
    // sub-step). The monotone update itself needs only the offsets.
    const double dt = scene.simulation.dt;
    const double per_time = std::max(std::ceil(feedback / dt - 1e-9), kMinCurvatureUpdates);
    const int updates = int(std::clamp(std::ceil(per_time * dt - 1e-9), 1.0, double(kMaxSubsteps)));
    substeps_ = std::min(updates * ((needed + updates - 1) / updates), kMaxSubsteps);
    params_.erosion_scale = float(per_step / substeps_);
    geometry_interval_ =
        scene.simulation.curvature_every_substep ? 1 : std::max(1, substeps_ / updates);

    shelter_interval_ = scene.wind.shelter_interval;
    shelter_distance_ = scene.wind.shelter_distance ? *scene.wind.shelter_distance
                                                    : kAutoShelterDistance * diagonal;
    if (model_ == ErosionModel::Aeolian) setUpShelter(model, diagonal);
    cl_.queue().enqueueWriteBuffer(params_buffer_, CL_TRUE, 0, sizeof params_, &params_);
    updateGeometry();
    // A resumed run goes on with the exposure the state was using (the clock may be between two
    // sheltering passes); a fresh run, or an older state without one, shelters now.
    if (model_ == ErosionModel::Aeolian) {
      if (resume && resume->exposure.data.size() == texels_)
        cl_.queue().enqueueWriteBuffer(buffer("exposure"), CL_TRUE, 0, texels_ * sizeof(float),
                                       resume->exposure.data.data());
      else
        shelter();
    }
    cl_.queue().finish();
    pending_.clear();
    record_ = true;
  } catch (const cl::Error& e) {
    throw Error("setting up the simulation: " + describeClError(e));
  }
}

void Simulation::setUpShelter(const ModelBundle& model, double diagonal) {
  // An orthonormal wind frame (t1, t2, W) and the map over the shell's bounding box seen along W.
  const glm::dvec3 w(params_.wind[0], params_.wind[1], params_.wind[2]);
  const glm::dvec3 a =
      std::abs(w.x) <= std::abs(w.y) && std::abs(w.x) <= std::abs(w.z)
          ? glm::dvec3(1, 0, 0)
          : (std::abs(w.y) <= std::abs(w.z) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
  const glm::dvec3 t1 = glm::normalize(glm::cross(w, a));
  const glm::dvec3 t2 = glm::cross(w, t1);
  const double grow = double(model.max_displacement) + 0.01 * diagonal;
  double lo1 = 1e300, hi1 = -1e300, lo2 = 1e300, hi2 = -1e300, front = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 corner(
        (c & 1 ? model.bbox.max[0] : model.bbox.min[0]) + (c & 1 ? grow : -grow),
        (c & 2 ? model.bbox.max[1] : model.bbox.min[1]) + (c & 2 ? grow : -grow),
        (c & 4 ? model.bbox.max[2] : model.bbox.min[2]) + (c & 4 ? grow : -grow));
    lo1 = std::min(lo1, glm::dot(corner, t1));
    hi1 = std::max(hi1, glm::dot(corner, t1));
    lo2 = std::min(lo2, glm::dot(corner, t2));
    hi2 = std::max(hi2, glm::dot(corner, t2));
    front = std::max(front, glm::dot(corner, w));
  }
  // Pixels of a sixth of the feature size, never finer than the texels (no holes between
  // the splats), so the map does not change with the atlas resolution.
  double pixel = std::max(feature_size_ / 6.0, 1.5 * texelSpacing(model, 0.9));
  const double extent = std::max(hi1 - lo1, hi2 - lo2);
  int size = int(std::ceil(extent / pixel)) + 2;
  if (size > kMaxShelterSize) {
    size = kMaxShelterSize;
    pixel = extent / (size - 2);
  }
  size = std::max(size, 4);
  for (int k = 0; k < 3; ++k) {
    params_.shelter_u[k] = float(t1[k]);
    params_.shelter_v[k] = float(t2[k]);
  }
  params_.shelter_u[3] = float(pixel - lo1);
  params_.shelter_v[3] = float(pixel - lo2);
  params_.shelter_inv_pixel = float(1.0 / pixel);
  params_.shelter_depth_offset = float(front + 0.01 * diagonal);
  params_.shelter_distance = float(shelter_distance_);
  params_.shelter_size = size;
  shelter_pixel_ = pixel;
  const size_t pixels = size_t(size) * size_t(size);
  buffers_["shelter_depth"] =
      cl::Buffer(cl_.context(), CL_MEM_READ_WRITE, pixels * sizeof(cl_uint));
}

void Simulation::shelter() {
  const cl_int pixels = params_.shelter_size * params_.shelter_size;
  const cl::NDRange texels{texels_};
  launch("shelter_clear", cl::NDRange(size_t(pixels)), buffer("shelter_depth"), pixels);
  launch("shelter_splat", texels, params_buffer_, buffer("base_position"), buffer("base_normal"),
         buffer("d0"), buffer("offset"), buffer("flags"), buffer("shelter_depth"));
  launch("shelter_exposure", texels, params_buffer_, buffer("base_position"), buffer("base_normal"),
         buffer("d0"), buffer("offset"), buffer("normal"), buffer("flags"), buffer("shelter_depth"),
         buffer("exposure"));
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
  launch("update_curvature", rowSpanGrid(width_, height_), params_buffer_, buffer("offset"),
         buffer("base_normal"), buffer("surface_derivatives"), buffer("normal"), buffer("flags"),
         buffer("mean_curvature"), buffer("area_ratio"));
  restrictCurvature();
}

void Simulation::restrictCurvature() {
  const cl_uint vertices = projection_.vertex_count;
  launch("restrict_to_base", cl::NDRange(vertices), buffer("restrict_offsets"),
         buffer("restrict_texels"), buffer("restrict_weights"), buffer("mean_curvature"),
         buffer("area_ratio"), vertices, buffer("vertex_a"));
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
    const cl::NDRange erosion_grid = rowSpanGrid(width_, height_);
    for (int sub = 0; sub < substeps_; ++sub) {
      launch("erosion_height", texels, params_buffer_, buffer("curvature"), buffer("exposure"),
             buffer("material"), buffer("flags"), buffer("height"));
      launch("write_erosion", erosion_grid, params_buffer_, buffer("height"), buffer("offset"),
             buffer("base_normal"), buffer("surface_derivatives"), buffer("flags"),
             buffer("erosion"));
      refresh(buffer("erosion"), 1);
      launch("lowpass", grid, params_buffer_, buffer("erosion"), buffer("flags"),
             buffer("filtered"));
      launch("add_erosion", texels, params_buffer_, buffer("filtered"), buffer("d0"),
             buffer("thickness"), buffer("flags"), buffer("offset"), buffer("eroded_total"),
             buffer("deposited_total"), buffer("through"));
      refresh(buffer("offset"), 1);
      if ((sub + 1) % geometry_interval_ == 0 || sub + 1 == substeps_) {
        updateGeometry();
        if (model_ == ErosionModel::Aeolian &&
            reference::shelterDue(step_, sub, substeps_, geometry_interval_, scene_.simulation.dt,
                                  shelter_interval_))
          shelter();
      }
    }
    updateThinParts();
    // Keep the event list short on long runs: resolve timings every few steps.
    if (pending_.size() > 256) collectTimings();
  } catch (const cl::Error& e) {
    throw Error(fmt::format("simulation step {}: {}", step_, describeClError(e)));
  }
}

void Simulation::updateThinParts() {
  if (!pieces_) return;
  std::vector<float> through(texels_);
  cl_.queue().enqueueReadBuffer(buffer("through"), CL_TRUE, 0, texels_ * sizeof(float),
                                through.data());
  if (through != through_before_) {  // newly eroded through: walls may have opened, pieces split
    // In this order (each pass marks `through`): the walls whose sides met, the strips that are
    // too narrow, the strands, the pieces cut off.
    const size_t met = closeMetWalls(thin_limits_, opposite_, thickness_, through_before_, through);
    size_t dropped = pieces_->openStrips(through, kStripWidthPerFeature * feature_size_);
    std::vector<uint32_t> changed;
    for (size_t i = 0; i < texels_; ++i)
      if (through[i] != through_before_[i]) changed.push_back(uint32_t(i));
    dropped += pieces_->peelStrands(through, changed);
    dropped += pieces_->dropDetached(through);
    if (met + dropped > 0)
      cl_.queue().enqueueWriteBuffer(buffer("through"), CL_TRUE, 0, texels_ * sizeof(float),
                                     through.data());
    through_before_ = std::move(through);
  }
  if (opposite_.paired > 0) {  // the clamp follows the far sides' offsets
    std::vector<float> offset(texels_);
    cl_.queue().enqueueReadBuffer(buffer("offset"), CL_TRUE, 0, texels_ * sizeof(float),
                                  offset.data());
    thinPartClamp(thin_limits_, opposite_, offset, thickness_);
    cl_.queue().enqueueWriteBuffer(buffer("thickness"), CL_TRUE, 0, texels_ * sizeof(float),
                                   thickness_.data());
  }
}

PlanarImage Simulation::readMap(const std::string& name) const {
  const int channels = name == "normal" ? 3 : name == "height" ? 2 : 1;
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
  s.eroded_through = readMap("through");
  if (model_ == ErosionModel::Aeolian) s.exposure = readMap("exposure");
  size_t through = 0, detached = 0;
  for (float v : s.eroded_through.data) {
    through += v != 0.0f;
    detached += v == kThroughDetached;
  }
  std::vector<float> d0(texels_);
  cl_.queue().enqueueReadBuffer(buffer("d0"), CL_TRUE, 0, texels_ * sizeof(float), d0.data());
  s.displacement = PlanarImage(width_, height_, 1);
  for (size_t i = 0; i < texels_; ++i) s.displacement.data[i] = d0[i] + s.offset.data[i];
  s.info["scene"] = nlohmann::json::parse(sceneToJson(scene_));
  s.info["curvature_scale"] = curvature_scale_;
  s.info["smoothing_iterations"] = smoothing_iterations_;
  s.info["feedback_diffusion"] = diffusion_;
  s.info["substeps_per_step"] = substeps_;
  s.info["curvature_updates_per_step"] = (substeps_ + geometry_interval_ - 1) / geometry_interval_;
  if (model_ == ErosionModel::Aeolian)
    s.info["shelter_passes_per_step"] = scene_.simulation.dt / shelter_interval_;
  s.info["substeps"] = int64_t(step_) * substeps_;
  s.info["eroded_through_texels"] = through;
  s.info["detached_texels"] = detached;
  nlohmann::json resolved = {
      {"model", modelName(model_)},
      {"basic_wind", params_.basic_wind},
      {"erosion_scale", erosion_scale_},
      {"dt", scene_.simulation.dt},
      {"feature_size", feature_size_},
      {"transition", params_.transition},
      {"wind_from_unit", {params_.wind[0], params_.wind[1], params_.wind[2]}}};
  if (model_ == ErosionModel::Aeolian) {
    resolved["weathering"] = params_.weathering;
    resolved["shelter_distance"] = shelter_distance_;
    resolved["shelter_interval"] = shelter_interval_;
    resolved["shelter_map"] = {{"size", params_.shelter_size}, {"pixel", shelter_pixel_}};
  }
  s.info["resolved"] = resolved;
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
  if (model_ == ErosionModel::Aeolian) maps.push_back({"exposure", readMap("exposure")});
  return maps;
}

reference::State Simulation::referenceState(const ModelBundle& model) const {
  reference::State s;
  s.params = params_;
  s.offset.assign(texels_, 0.0f);
  s.d0 = model.displacement.data;
  s.base_position = model.base_position.data;
  s.base_normal = model.base_normal.data;
  s.surface_derivatives = model.surface_derivatives.data;
  s.thickness = thickness_;
  s.normal.assign(3 * texels_, 0.0f);
  s.height.assign(2 * texels_, 0.0f);
  s.exposure.assign(texels_, 1.0f);
  for (auto* v : {&s.mean_curvature, &s.area_ratio, &s.curvature, &s.erosion, &s.filtered,
                  &s.eroded_total, &s.deposited_total, &s.through})
    v->assign(texels_, 0.0f);
  s.material = model.material;
  s.flags = simulationFlags(model);
  s.seams = model.seams;
  s.substeps = substeps_;
  s.geometry_interval = geometry_interval_;
  s.shelter_interval = shelter_interval_;
  s.dt = scene_.simulation.dt;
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
  if (model_ == ErosionModel::Aeolian)
    reference::shelter(s.params, s.base_position.data(), s.base_normal.data(), s.d0.data(),
                       s.offset.data(), s.normal.data(), s.flags.data(), s.exposure.data());
  return s;
}

}  // namespace windworn
