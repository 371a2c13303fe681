// Scalar C++ references of the six simulation kernels and the gutter refresh: straightforward
// loops, in double where the kernels use float, written independently of the OpenCL sources.
// The tests compare every kernel against them; `windworn bench` times a whole step with them.
// Layouts are those of windworn_shared.h (planar maps, texel i = y * width + x).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "windworn/bundle.h"
#include "windworn_shared.h"

namespace windworn::reference {

/// `height` has two planes: the isotropic and the directional coefficient.
void erosionHeight(const WwSimParams& p, const float* curvature, const float* exposure,
                   const uint8_t* material, const uint8_t* flags, float* height);
void writeErosion(const WwSimParams& p, const float* height, const float* offset,
                  const float* base_normal, const float* surface_derivatives, const uint8_t* flags,
                  float* erosion);
void lowpass(const WwSimParams& p, const float* erosion, const uint8_t* flags, float* filtered);
void addErosion(const WwSimParams& p, const float* filtered, const float* d0,
                const float* thickness, const uint8_t* flags, float* offset, float* eroded_total,
                float* deposited_total, float* through);
/// shelter_splat into a fresh depth map, then shelter_exposure.
void shelter(const WwSimParams& p, const float* base_position, const float* base_normal,
             const float* d0, const float* offset, const float* normal, const uint8_t* flags,
             float* exposure);
void updateNormals(const WwSimParams& p, const float* offset, const float* base_normal,
                   const float* surface_derivatives, const uint8_t* flags, float* normal);
void updateCurvature(const WwSimParams& p, const float* offset, const float* base_normal,
                     const float* surface_derivatives, const float* normal, const uint8_t* flags,
                     float* mean_curvature, float* area_ratio);
/// Base-scale curvature: restriction (CSR gather), one smoother iteration, prolongation + kappa.
void restrictToBase(const uint32_t* offsets, const uint32_t* texels, const float* weights,
                    const float* mean_curvature, const float* area_ratio, uint32_t vertex_count,
                    float* vertex_value);
void smoothBase(const uint32_t* offsets, const uint32_t* neighbours, const float* weights,
                const float* in, uint32_t vertex_count, float lambda, float* out);
void prolongFromBase(const WwSimParams& p, const uint32_t* texel_vertices,
                     const float* texel_weights, const float* vertex_value, const uint8_t* flags,
                     float* curvature);
void refreshGutters(const SeamEntry* seams, size_t seam_count, size_t texel_count, int channels,
                    float* map);

/// R(kappa) of a material for kappa in [0, 1].
double erosionResistance(const WwMaterial& m, double kappa);
/// The curvature response C(kappa) of erosion_height for kappa in [-1, 1].
double curvatureResponse(const WwSimParams& p, const WwMaterial& m, double kappa);

/// Host mirror of the device state, for whole-step references (tests, bench).
struct State {
  WwSimParams params{};
  std::vector<float> offset, d0, base_position, base_normal, surface_derivatives, thickness, normal,
      mean_curvature, area_ratio, curvature, height, erosion, filtered, eroded_total,
      deposited_total, through, exposure;
  int step = 0, substeps = 1, geometry_interval = 1, shelter_interval = 1;
  double dt = 1.0;  // simulated time per step (the shelter's clock)
  std::vector<uint8_t> material, flags;
  std::vector<SeamEntry> seams;
  // Base-scale curvature (see host/sim/include/windworn/base_projection.h).
  uint32_t vertex_count = 0;
  int smoothing_iterations = 0;
  float smoothing_lambda = 0.5f;
  std::vector<uint32_t> texel_vertices, restrict_offsets, restrict_texels, adjacency_offsets,
      adjacency;
  std::vector<float> texel_weights, restrict_weights, adjacency_weights, vertex_value;
};

/// update_normals, update_curvature and the base-scale curvature on the current offset.
void updateGeometry(State& s);
/// One whole step in the device's order: per sub-step the six kernels and both gutter
/// refreshes, every geometry_interval sub-steps and at the step's end the curvature update,
/// followed by sheltering where shelterDue says so. The kernels only: the host passes over thin
/// parts that end Simulation::step (the clamp following the far side, the walls and pieces
/// that open or fall away) are not mirrored, so `thickness` stays as the state was made.
void step(State& s);
/// Whether the sheltering pass runs after the curvature update that ends sub-step `sub`
/// (0-based) of step `step` (1-based; updates end every `geometry_interval`-th sub-step and the
/// step): when the simulated clock, dt per step, reached a multiple of `interval` since the
/// previous update (at dt = 1, at the end of every interval-th step).
bool shelterDue(int step, int sub, int substeps, int geometry_interval, double dt, int interval);

}  // namespace windworn::reference
