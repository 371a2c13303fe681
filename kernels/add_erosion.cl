/* add_erosion: updates the displacement map with the filtered erosion map (seed §3.4 step 4).
 * Eroding moves the surface inward: d = d0 + offset grows by E, clamped to [0, max_displacement]
 * (never above the base shell, never through the shell depth). Accumulates what was actually
 * removed and deposited. Valid texels only (gutters are refreshed afterwards). */
#include "common.cl"

__kernel void add_erosion(__constant WwSimParams* params, __global const float* filtered,
                          __global const float* d0, __global const uchar* flags,
                          __global float* offset, __global float* eroded_total,
                          __global float* deposited_total) {
  const int i = get_global_id(0);
  if (i >= params->texel_count || !(flags[i] & WW_FLAG_VALID)) return;
  const float e = offset[i];
  const float base = d0[i];
  const float e_new = clamp(e + filtered[i], -base, params->max_displacement - base);
  const float delta = e_new - e;
  offset[i] = e_new;
  eroded_total[i] += fmax(delta, 0.0f);
  deposited_total[i] += fmax(-delta, 0.0f);
}
