/* add_erosion: updates the displacement map with the filtered erosion map (seed §3.4 step 4).
 * Eroding moves the surface inward: d = d0 + offset grows by E, clamped to [0, max_displacement]
 * (never above the base shell, never through the shell depth) and never past half the clamp
 * map `thickness`, which the host sets from the model's thickness map after every step (a thin
 * part's wall left at a quarter of its thickness to the far side as it is now, the part's
 * middle where no far side was found, short of where the texel's rays cross): a texel that
 * reaches it is eroded through and stays as it is (docs/simulation.md, "Thin parts").
 * Accumulates what was actually removed and deposited. Valid texels only (gutters are
 * refreshed afterwards). */
#include "common.cl"

__kernel void add_erosion(__constant WwSimParams* params, __global const float* filtered,
                          __global const float* d0, __global const float* thickness,
                          __global const uchar* flags, __global float* offset,
                          __global float* eroded_total, __global float* deposited_total,
                          __global float* through) {
  const int i = get_global_id(0);
  if (i >= params->texel_count || !(flags[i] & WW_FLAG_VALID) || through[i] != 0.0f) return;
  const float e = offset[i];
  const float base = d0[i];
  const float limit = 0.5f * thickness[i];
  const float e_max = fmin(params->max_displacement - base, limit);
  const float e_new = clamp(e + filtered[i], -base, fmax(e_max, e));
  const float delta = e_new - e;
  offset[i] = e_new;
  eroded_total[i] += fmax(delta, 0.0f);
  deposited_total[i] += fmax(-delta, 0.0f);
  if (e_new >= limit) through[i] = 1.0f;
}
