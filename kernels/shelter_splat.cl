/* shelter_splat: draws the current displaced surface P = B - (d0 + e) N_B into an orthographic
 * depth map seen from the wind source (docs/simulation.md, "Sheltering"). Every valid texel
 * writes its depth along the wind into the 2 x 2 pixels around its projection with atomic_min
 * on the depth's bits (positive floats order like their bit patterns), so the map holds, per
 * pixel, the surface nearest the wind source; min is order independent, so the map is the same
 * on every run. Map pixels are at least the texel spacing, so the footprints leave no holes. */
#include "common.cl"

__kernel void shelter_splat(__constant WwSimParams* params, __global const float* base_position,
                            __global const float* base_normal, __global const float* d0,
                            __global const float* offset, __global const uchar* flags,
                            __global uint* depth) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  if (i >= n || !(flags[i] & WW_FLAG_VALID)) return;
  const WwVec pos = ww_position(base_position, base_normal, d0, offset, n, i);
  const float px = ww_shelter_x(params, pos), py = ww_shelter_y(params, pos);
  const uint z = as_uint(ww_shelter_depth(params, pos));
  const int s = params->shelter_size;
  const int x0 = (int)floor(px - 0.5f), y0 = (int)floor(py - 0.5f);
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int x = x0 + dx, y = y0 + dy;
      if (x >= 0 && y >= 0 && x < s && y < s) atomic_min(&depth[y * s + x], z);
    }
}
