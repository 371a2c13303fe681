/* update_curvature: signed mean curvature of the displaced surface P = S - e * N_B through the
 * fundamental forms (docs/design.md §4): E, F, G from P_u, P_v and L, M, N from P_uu, P_uv, P_vv
 * against the normal, H = -(E N - 2 F M + G L) / (2 (E G - F^2)), the sign chosen so that convex
 * is positive with outward normals. Exact for non-conformal (area-preserving) maps. This is the
 * texel-scale curvature, clamped to |H| <= 8 / texel spacing; the erosion uses it averaged at the
 * feature size (restrict_to_base, smooth_base, prolong_from_base). Valid texels get H; others
 * are left untouched. */
#include "common.cl"

__kernel void update_curvature(__constant WwSimParams* params, __global const float* offset,
                               __global const float* base_normal,
                               __global const float* surface_derivatives,
                               __global const float* normal, __global const uchar* flags,
                               __global float* mean_curvature) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  const int n = params->texel_count;
  const int i = y * params->width + x;
  const WwNeighbours o = ww_neighbours(x, y, params->width, params->height);
  __global const float* sd = surface_derivatives;
  const WwVec dc = ww_offset_vector(offset, base_normal, n, i);
  const WwVec de = ww_offset_vector(offset, base_normal, n, i + o.e);
  const WwVec dw = ww_offset_vector(offset, base_normal, n, i + o.w);
  const WwVec dn = ww_offset_vector(offset, base_normal, n, i + o.n);
  const WwVec ds = ww_offset_vector(offset, base_normal, n, i + o.s);
  const WwVec dne = ww_offset_vector(offset, base_normal, n, i + o.n + o.e);
  const WwVec dnw = ww_offset_vector(offset, base_normal, n, i + o.n + o.w);
  const WwVec dse = ww_offset_vector(offset, base_normal, n, i + o.s + o.e);
  const WwVec dsw = ww_offset_vector(offset, base_normal, n, i + o.s + o.w);
  const WwVec pu = ww_sub(ww_load(sd, n, i), ww_scale(ww_sub(de, dw), 0.5f));
  const WwVec pv = ww_sub(ww_load(sd + 3 * n, n, i), ww_scale(ww_sub(dn, ds), 0.5f));
  const WwVec puu = ww_sub(ww_load(sd + 6 * n, n, i), ww_add(ww_sub(de, ww_scale(dc, 2.0f)), dw));
  const WwVec puv = ww_sub(ww_load(sd + 9 * n, n, i),
                           ww_scale(ww_sub(ww_sub(dne, dse), ww_sub(dnw, dsw)), 0.25f));
  const WwVec pvv = ww_sub(ww_load(sd + 12 * n, n, i), ww_add(ww_sub(dn, ww_scale(dc, 2.0f)), ds));
  const WwVec nrm = ww_load(normal, n, i);
  const float e = ww_dot(pu, pu), f = ww_dot(pu, pv), g = ww_dot(pv, pv);
  const float l = ww_dot(puu, nrm), m = ww_dot(puv, nrm), nn = ww_dot(pvv, nrm);
  const float det = e * g - f * f;
  const float h = -(e * nn - 2.0f * f * m + g * l) / (2.0f * det);
  /* A radius far below the texel spacing is not resolved: |H| is kept below 8 / spacing, so
   * that one spiked texel (a bake outlier, a crease) cannot dominate the average at the
   * feature size. */
  const float limit = 8.0f * rsqrt(sqrt(fmax(det, 1e-30f)));
  if (flags[i] & WW_FLAG_VALID) mean_curvature[i] = clamp(h, -limit, limit);
}
