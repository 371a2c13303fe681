/* erosion_height: the two coefficients of the erosion speed at texel x (docs/simulation.md,
 * "Erosion height"), in soil units per step: the surface moves inward along its normal with
 * H = h0 + h1 * max(W_d . N_d, 0), h0 the isotropic part (the seed's basic wind, or the aeolian
 * model's weathering) and h1 the directional part (times the texel's wind exposure in the
 * aeolian model). Both are the wind term times the material's curvature response C(kappa):
 * C = 1 / R(kappa) for kappa >= 0 (seed eq. 3.2-3.4 with the errata of docs/design.md §4),
 * C = -rate * |kappa| / R(0) below kappa = -transition (deposition), and linear in between, so H
 * is continuous across kappa = 0. write_erosion turns them into a displacement of the surface
 * along its current normal. Invalid texels get 0. */
#include "common.cl"

__kernel void erosion_height(__constant WwSimParams* params, __global const float* curvature,
                             __global const float* exposure, __global const uchar* material,
                             __global const uchar* flags, __global float* height) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  if (i >= n) return;
  if (!(flags[i] & WW_FLAG_VALID)) {
    height[i] = 0.0f;
    height[n + i] = 0.0f;
    return;
  }
  const int m = min((int)material[i], params->material_count - 1);
  __constant const float* r = params->materials[m].r;
  const float k = curvature[i];
  const float t = params->transition;
  float c;
  if (k >= 0.0f) {
    c = 1.0f / (r[0] + k * (r[1] + k * r[2]));
  } else if (k > -t) {
    c = r[3] * (1.0f + k * (1.0f + params->deposition_rate * t) / t);
  } else {
    c = params->deposition_rate * k * r[3];
  }
  const int aeolian = params->model == WW_MODEL_AEOLIAN;
  const float iso = aeolian ? params->wind_gain * params->weathering : params->basic_wind;
  const float dir = params->wind_strength * (aeolian ? params->wind_gain * exposure[i] : 1.0f);
  height[i] = iso * c;
  height[n + i] = dir * c;
}
