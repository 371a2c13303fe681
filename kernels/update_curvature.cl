/* update_curvature: signed mean curvature of the displaced surface P = S - e * N_B through the
 * fundamental forms (DESIGN.md §4): E, F, G from P_u, P_v and L, M, N from P_uu, P_uv, P_vv
 * against the normal, H = -(E N - 2 F M + G L) / (2 (E G - F^2)), the sign chosen so that convex
 * is positive with outward normals. Exact for non-conformal (area-preserving) maps. This is the
 * texel-scale curvature; the erosion uses it measured at the base-mesh scale (restrict_to_base,
 * smooth_base, prolong_from_base). Valid texels only. */
#include "common.cl"

__kernel void update_curvature(__constant WwSimParams* params, __global const float* offset,
                               __global const float* base_normal,
                               __global const float* surface_derivatives,
                               __global const float* normal, __global const uchar* flags,
                               __global float* mean_curvature) {
  const int i = get_global_id(0);
  const int n = params->texel_count;
  const int w = params->width;
  if (i >= n || !(flags[i] & WW_FLAG_VALID)) return;
  __global const float* sd = surface_derivatives;
  const float3 dc = ww_offset_vector(offset, base_normal, n, i);
  const float3 de = ww_offset_vector(offset, base_normal, n, i + 1);
  const float3 dw = ww_offset_vector(offset, base_normal, n, i - 1);
  const float3 dn = ww_offset_vector(offset, base_normal, n, i + w);
  const float3 ds = ww_offset_vector(offset, base_normal, n, i - w);
  const float3 dne = ww_offset_vector(offset, base_normal, n, i + w + 1);
  const float3 dnw = ww_offset_vector(offset, base_normal, n, i + w - 1);
  const float3 dse = ww_offset_vector(offset, base_normal, n, i - w + 1);
  const float3 dsw = ww_offset_vector(offset, base_normal, n, i - w - 1);
  const float3 pu = ww_load3(sd, n, i) - 0.5f * (de - dw);
  const float3 pv = ww_load3(sd + 3 * n, n, i) - 0.5f * (dn - ds);
  const float3 puu = ww_load3(sd + 6 * n, n, i) - (de - 2.0f * dc + dw);
  const float3 puv = ww_load3(sd + 9 * n, n, i) - 0.25f * ((dne - dse) - (dnw - dsw));
  const float3 pvv = ww_load3(sd + 12 * n, n, i) - (dn - 2.0f * dc + ds);
  const float3 nrm = ww_load3(normal, n, i);
  const float e = dot(pu, pu), f = dot(pu, pv), g = dot(pv, pv);
  const float l = dot(puu, nrm), m = dot(puv, nrm), nn = dot(pvv, nrm);
  const float h = -(e * nn - 2.0f * f * m + g * l) / (2.0f * (e * g - f * f));
  mean_curvature[i] = h;
}
