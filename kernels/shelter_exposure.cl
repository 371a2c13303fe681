/* shelter_exposure: how exposed each texel is to the wind (docs/simulation.md, "Sheltering"):
 * the distance delta along the wind between the texel and the surface nearest the wind source
 * at its place in the wind-view depth map (the minimum over the same 2 x 2 pixels shelter_splat
 * wrote), exposure = exp(-max(delta - bias, 0) / shelter_distance). The bias is the depth the
 * texel's own tilted surface spans across the footprint (two pixels times tan of the angle
 * between N_d and W_d), so a surface facing the wind does not shelter itself. Surfaces behind
 * others (lee sides, hollows behind their upwind rims) get exposure towards 0. */
#include "common.cl"

__kernel void shelter_exposure(__constant WwSimParams* params, __global const float* base_position,
                               __global const float* base_normal, __global const float* d0,
                               __global const float* offset, __global const float* normal,
                               __global const uchar* flags, __global const uint* depth,
                               __global float* exposure) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  if (i >= n) return;
  if (!(flags[i] & WW_FLAG_VALID)) {
    exposure[i] = 0.0f;
    return;
  }
  const WwVec pos = ww_position(base_position, base_normal, d0, offset, n, i);
  const float px = ww_shelter_x(params, pos), py = ww_shelter_y(params, pos);
  const float z = ww_shelter_depth(params, pos);
  const int s = params->shelter_size;
  const int x0 = (int)floor(px - 0.5f), y0 = (int)floor(py - 0.5f);
  float nearest = z;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int x = x0 + dx, y = y0 + dy;
      if (x >= 0 && y >= 0 && x < s && y < s) nearest = fmin(nearest, as_float(depth[y * s + x]));
    }
  const float c = fmax(params->wind[0] * normal[i] + params->wind[1] * normal[n + i] +
                           params->wind[2] * normal[2 * n + i],
                       0.05f);
  const float bias = 2.0f * sqrt(fmax(1.0f - c * c, 0.0f)) / c / params->shelter_inv_pixel;
  exposure[i] = exp(-fmax(z - nearest - bias, 0.0f) / params->shelter_distance);
}
