/* erosion_height: the wind erosion height H(x) = Wt(x) / R(kappa(x)) of seed eq. 3.2-3.4 with the
 * errata of DESIGN.md §4, in soil units per step. Wt = W_d . N_d + basicW on the upwind side and
 * basicW on the backwind side (W_d . N_d < 0: only the global wind acts). R is the per-material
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
  const float3 nd = ww_load3(normal, n, i);
  const float3 wd = (float3)(params->wind[0], params->wind[1], params->wind[2]);
  const float facing = dot(wd, nd);
  const float wt = params->basic_wind + fmax(facing, 0.0f);
  const int m = min((int)material[i], params->material_count - 1);
  const float4 r = (float4)(params->materials[m].r[0], params->materials[m].r[1],
                            params->materials[m].r[2], params->materials[m].r[3]);
  const float k = curvature[i];
  float h;
  if (k >= 0.0f) {
    h = wt / (r.x + k * (r.y + k * r.z));
  } else {
    h = -params->deposition_rate * (-k) * wt * r.w;
  }
  height[i] = h;
}
