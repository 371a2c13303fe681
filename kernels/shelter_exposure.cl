/* shelter_exposure: how exposed each texel is to the wind (docs/simulation.md, "Sheltering"):
 * per pixel of a small window around the texel's place in the wind-view depth map, the distance
 * delta along the wind between the texel and the surface nearest the wind source there, and
 * exposure = the tent-weighted mean of exp(-max(delta - bias, 0) / shelter_distance). The bias is
 * the depth the texel's own tilted surface spans out to that pixel (its distance plus one, in
 * pixels, times tan of the angle between N_d and W_d), so a surface facing the wind does not
 * shelter itself. Surfaces behind others (lee sides, hollows behind their upwind rims) get
 * exposure towards 0, and a shadow's edge fades over about two pixels. Texels facing away from the
 * wind (N_d . W_d < -0.1) get 0 without the window: only the weathering reaches them anyway. */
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
  const float facing = params->wind[0] * normal[i] + params->wind[1] * normal[n + i] +
                       params->wind[2] * normal[2 * n + i];
  if (facing < -0.1f) {
    exposure[i] = 0.0f;
    return;
  }
  const float c = fmax(facing, 0.05f);
  /* The depth the texel's own surface spans per pixel of distance (tan of its angle to W_d). */
  const float slope = sqrt(fmax(1.0f - c * c, 0.0f)) / c / params->shelter_inv_pixel;
  /* A 4 x 4 tent-weighted window of pixels around the projection: the shadow of an edge
   * fades over about two pixels (a third of the feature size) instead of stepping. */
  const int x0 = (int)floor(px - 0.5f) - 1, y0 = (int)floor(py - 0.5f) - 1;
  const float fx = px - 0.5f - floor(px - 0.5f), fy = py - 0.5f - floor(py - 0.5f);
  /* Unrolled, so that the work-item loop PoCL wraps around the kernel has no inner loop; a
   * pixel where nothing lies in front of the texel's own surface adds exp(0) = 1 without the
   * exponential. */
  float sum = 0.0f, weight = 0.0f;
#pragma unroll
  for (int dy = 0; dy < 4; ++dy)
#pragma unroll
    for (int dx = 0; dx < 4; ++dx) {
      const int x = x0 + dx, y = y0 + dy;
      const float ox = (float)(dx - 1) - fx, oy = (float)(dy - 1) - fy; /* pixel - point */
      const float w = fmax(2.0f - fabs(ox), 0.0f) * fmax(2.0f - fabs(oy), 0.0f);
      float nearest = z;
      if (x >= 0 && y >= 0 && x < s && y < s) nearest = fmin(z, as_float(depth[y * s + x]));
      const float bias = (1.0f + sqrt(ox * ox + oy * oy)) * slope;
      const float behind = z - nearest - bias;
      sum += behind > 0.0f ? w * exp(-behind / params->shelter_distance) : w;
      weight += w;
    }
  exposure[i] = sum / weight;
}
