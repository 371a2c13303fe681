/* erosion_height: the wind erosion height H(x) = Wt(x) / R(kappa(x)) of seed eq. 3.2-3.4 with the
 * errata of docs/design.md §4, in soil units per step. Wt = W_d . N_d + basicW on the upwind side
 * and basicW on the backwind side (W_d . N_d < 0: only the global wind acts). R is the per-material
 * quadratic through (0, basicW/Emin), (0.5, Emedium), (1, (1+basicW)/Emax), monotonic after the
 * host's bounds correction. Concave texels (kappa < 0) deposit: H = -rate * |kappa| * Wt / R(0).
 * Invalid texels get H = 0. */
#include "common.cl"

__kernel void erosion_height(__constant WwSimParams* params, __global const float* normal,
                             __global const float* curvature, __global const uchar* material,
                             __global const uchar* flags, __global float* height) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  if (i >= n) return;
  if (!(flags[i] & WW_FLAG_VALID)) {
    height[i] = 0.0f;
    return;
  }
  const float facing = params->wind[0] * normal[i] + params->wind[1] * normal[n + i] +
                       params->wind[2] * normal[2 * n + i];
  const float wt = params->basic_wind + fmax(facing, 0.0f);
  const int m = min((int)material[i], params->material_count - 1);
  __constant const float* r = params->materials[m].r;
  const float k = curvature[i];
  const float erode = wt / (r[0] + k * (r[1] + k * r[2]));
  const float deposit = -params->deposition_rate * (-k) * wt * r[3];
  height[i] = k >= 0.0f ? erode : deposit;
}
