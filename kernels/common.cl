/* Helpers shared by the windworn kernels: planar map access and the displaced-surface
 * derivatives of DESIGN.md §4. The displaced position is P = B - d * N_B; with the rest surface
 * S = B - d0 * N_B and the simulation's offset e = d - d0 it is P = S - e * N_B. The base-surface
 * terms (S_u, S_v, S_uu, S_uv, S_vv) are precomputed in double at preprocess; at run time only
 * D = e * N_B is differenced, which is small, so the float32 second differences keep their
 * digits as the resolution grows (differencing absolute positions would lose them as 1/h^2). */
#ifndef WINDWORN_COMMON_CL
#define WINDWORN_COMMON_CL

#include "windworn_shared.h"

inline float3 ww_load3(__global const float* map, int n, int i) {
  return (float3)(map[i], map[n + i], map[2 * n + i]);
}

inline void ww_store3(__global float* map, int n, int i, float3 v) {
  map[i] = v.x;
  map[n + i] = v.y;
  map[2 * n + i] = v.z;
}

/* D = e * N_B at texel i. */
inline float3 ww_offset_vector(__global const float* offset, __global const float* base_normal,
                               int n, int i) {
  return offset[i] * ww_load3(base_normal, n, i);
}

/* First derivatives of P at texel i (texel-step units, central differences). */
inline void ww_first_derivatives(__global const float* offset, __global const float* base_normal,
                                 __global const float* sd, int n, int width, int i, float3* pu,
                                 float3* pv) {
  const float3 de = ww_offset_vector(offset, base_normal, n, i + 1);
  const float3 dw = ww_offset_vector(offset, base_normal, n, i - 1);
  const float3 dn = ww_offset_vector(offset, base_normal, n, i + width);
  const float3 ds = ww_offset_vector(offset, base_normal, n, i - width);
  *pu = ww_load3(sd, n, i) - 0.5f * (de - dw);
  *pv = ww_load3(sd + 3 * n, n, i) - 0.5f * (dn - ds);
}

#endif /* WINDWORN_COMMON_CL */
