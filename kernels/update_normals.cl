/* update_normals: the normal N_d of the displaced surface P = S - e * N_B from central
 * differences, n = normalize(P_u x P_v) (seed §3.4 step 5, GPU method: from the position map).
 * The cross product of the central differences equals the sum of the four fan triangles'
 * area-weighted normals around the texel, i.e. the averaged vertex normal N_d of eq. 3.3.
 * Valid texels get the normal; others are left untouched. */
#include "common.cl"

__kernel void update_normals(__constant WwSimParams* params, __global const float* offset,
                             __global const float* base_normal,
                             __global const float* surface_derivatives, __global const uchar* flags,
                             __global float* normal) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  const int n = params->texel_count;
  const int i = y * params->width + x;
  const WwNeighbours o = ww_neighbours(x, y, params->width, params->height);
  const WwVec de = ww_offset_vector(offset, base_normal, n, i + o.e);
  const WwVec dw = ww_offset_vector(offset, base_normal, n, i + o.w);
  const WwVec dn = ww_offset_vector(offset, base_normal, n, i + o.n);
  const WwVec ds = ww_offset_vector(offset, base_normal, n, i + o.s);
  const WwVec pu = ww_sub(ww_load(surface_derivatives, n, i), ww_scale(ww_sub(de, dw), 0.5f));
  const WwVec pv =
      ww_sub(ww_load(surface_derivatives + 3 * n, n, i), ww_scale(ww_sub(dn, ds), 0.5f));
  const WwVec c = ww_cross(pu, pv);
  /* Oriented outward: the ray from B along -N_B enters the solid at P, so the outward normal
   * has n . N_B >= 0. Past a focal point of the base (a crease under a rounded shell) the map
   * from texels to P reverses and P_u x P_v points inward. */
  const float side = ww_dot(c, ww_load(base_normal, n, i)) < 0.0f ? -1.0f : 1.0f;
  const WwVec nd = ww_scale(c, side * rsqrt(fmax(ww_dot(c, c), 1e-30f)));
  if (flags[i] & WW_FLAG_VALID) ww_store(normal, n, i, nd);
}
