/* update_normals: the normal N_d of the displaced surface P = S - e * N_B from central
 * differences, n = normalize(P_u x P_v) (seed §3.4 step 5, GPU method: from the position map).
 * The cross product of the central differences equals the sum of the four fan triangles'
 * area-weighted normals around the texel, i.e. the averaged vertex normal N_d of eq. 3.3.
 * Valid texels only. */
#include "common.cl"

__kernel void update_normals(__constant WwSimParams* params, __global const float* offset,
                             __global const float* base_normal,
                             __global const float* surface_derivatives, __global const uchar* flags,
                             __global float* normal) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  if (i >= n || !(flags[i] & WW_FLAG_VALID)) return;
  float3 pu, pv;
  ww_first_derivatives(offset, base_normal, surface_derivatives, n, params->width, i, &pu, &pv);
  ww_store3(normal, n, i, normalize(cross(pu, pv)));
}
