/* write_erosion: the erosion of one sub-step in model units, E = erosion_scale * (h0 * g + h1 *
 * max(W_d . N g, 0)), for a surface moving along its current normal N with the speed of
 * erosion_height (docs/simulation.md, "Motion along the normal"). In the frame of the base
 * shell the surface is the height field d = d0 + e over B; moving it by V along N changes d by
 * V * g, g = sqrt(1 + |grad d|^2), and W_d . N g = W_d . N_B + w . grad d. Both are evaluated
 * with one-sided differences chosen so that the scheme is monotone (no new extrema, so no
 * texel-scale oscillation can grow): Godunov's choice for the isotropic part (its sign flips
 * between erosion and deposition) and upwinding along the wind's tangential component for the
 * directional part. The rest surface's tilt against N_B comes from its precomputed
 * derivatives; only e is differenced. Gutter texels are filled right after by refresh_gutters,
 * so the low-pass filter sees data across seams. Valid texels get E, the others 0. */
#include "common.cl"

/* Godunov's one-sided slope for an erosion front (e grows): of the backward slope a and the
 * forward slope b, the larger magnitude where the surface has a crest (a <= b), zero in a
 * trough that straddles 0, the smaller magnitude otherwise. Deposition mirrors it. */
inline float ww_godunov(float a, float b, int eroding) {
  if (!eroding) { /* the mirror image e -> -e */
    a = -a;
    b = -b;
  }
  float s;
  if (a <= b)
    s = fabs(a) > fabs(b) ? a : b;
  else if (b <= 0.0f && a >= 0.0f)
    s = 0.0f;
  else
    s = fabs(a) < fabs(b) ? a : b;
  return eroding ? s : -s;
}

/* The base frame's tangent at depth e: the tangential part of the rest surface's derivative,
 * less e dN_B/du (central differences of the base-normal map), i.e. the current surface's frame
 * rather than the rest surface's. Without the second term a deep texel's tangents on a convex
 * base are too long (its slopes too shallow), by an error that also jumps across every base edge
 * (N_B is interpolated linearly over each base triangle). Where the rays converge (e towards the
 * base's radius of curvature, the focal depth) the exact frame shrinks to nothing and the metric
 * turns singular; the change is kept within WW_FRAME_SHRINK_MAX of the tangent's length
 * (docs/simulation.md, "Motion along the normal"). */
inline WwVec ww_current_tangent(__global const float* base_normal, int n, int forward, int backward,
                                WwVec nb, WwVec derivative, float e) {
  const WwVec tangent = ww_sub(derivative, ww_scale(nb, ww_dot(derivative, nb)));
  WwVec dn =
      ww_scale(ww_sub(ww_load(base_normal, n, forward), ww_load(base_normal, n, backward)), 0.5f);
  dn = ww_sub(dn, ww_scale(nb, ww_dot(dn, nb)));
  WwVec change = ww_scale(dn, -e);
  const float ratio = sqrt(ww_dot(change, change) / fmax(ww_dot(tangent, tangent), 1e-30f));
  if (ratio > WW_FRAME_SHRINK_MAX) change = ww_scale(change, WW_FRAME_SHRINK_MAX / ratio);
  return ww_add(tangent, change);
}

/* E at texel (x, y), 0 where it is not valid. */
float ww_erosion_at(__constant WwSimParams* params, __global const float* height,
                    __global const float* offset, __global const float* base_normal,
                    __global const float* surface_derivatives, __global const uchar* flags, int x,
                    int y) {
  const int n = params->texel_count;
  const int i = y * params->width + x;
  if (!(flags[i] & WW_FLAG_VALID)) return 0.0f;
  const WwNeighbours o = ww_neighbours(x, y, params->width, params->height);
  const WwVec nb = ww_load(base_normal, n, i);
  const WwVec su = ww_load(surface_derivatives, n, i);
  const WwVec sv = ww_load(surface_derivatives + 3 * n, n, i);
  /* Tilt of the rest surface (depth per texel step) and the current frame's tangents. */
  const float tilt_u = -ww_dot(su, nb), tilt_v = -ww_dot(sv, nb);
  const float e = offset[i];
  const WwVec tu = ww_current_tangent(base_normal, n, i + o.e, i + o.w, nb, su, e);
  const WwVec tv = ww_current_tangent(base_normal, n, i + o.n, i + o.s, nb, sv, e);
  const float guu = ww_dot(tu, tu), gvv = ww_dot(tv, tv);
  /* Axes closer than WW_MIN_AXIS_SIN2 (sin^2 of their angle), where a chart's parameterization
   * is strongly sheared, make the gradient ill-conditioned: p^T G^-1 p amplifies the one-sided
   * slopes' disagreement by 1 / sin^2 and one texel eroded many times as fast as its
   * neighbours (a pit to the shell depth on the corpus pig). The metric is opened to that
   * angle there. */
  const float guv_max = sqrt((1.0f - WW_MIN_AXIS_SIN2) * guu * gvv);
  const float guv = clamp(ww_dot(tu, tv), -guv_max, guv_max);
  const float inv_det = 1.0f / fmax(guu * gvv - guv * guv, 1e-30f);
  const float au = tilt_u + (e - offset[i + o.w]), bu = tilt_u + (offset[i + o.e] - e);
  const float av = tilt_v + (e - offset[i + o.s]), bv = tilt_v + (offset[i + o.n] - e);
  const float h0 = height[i], h1 = height[n + i];

  /* Isotropic part: g from Godunov's slopes. */
  const int eroding = h0 >= 0.0f;
  const float pu = ww_godunov(au, bu, eroding), pv = ww_godunov(av, bv, eroding);
  const float q = (gvv * pu * pu - 2.0f * guv * pu * pv + guu * pv * pv) * inv_det;
  const float g = sqrt(1.0f + q);

  /* Directional part: W_d . N_B + w . (pu, pv), w = G^-1 (T_u . W, T_v . W); advection with
   * velocity -h1 w, so the slope comes from the side the information arrives from. */
  const WwVec wind = ww_vec(params->wind[0], params->wind[1], params->wind[2]);
  const float tw_u = ww_dot(tu, wind), tw_v = ww_dot(tv, wind);
  const float wu = (gvv * tw_u - guv * tw_v) * inv_det;
  const float wv = (guu * tw_v - guv * tw_u) * inv_det;
  const float su_w = h1 * wu > 0.0f ? bu : au;
  const float sv_w = h1 * wv > 0.0f ? bv : av;
  const float facing = fmax(ww_dot(wind, nb) + wu * su_w + wv * sv_w, 0.0f);

  return params->erosion_scale * (h0 * g + h1 * facing);
}

/* The same for the WW_ROW_SPAN = 8 texels i .. i + 7 of one row, none of them on the
 * atlas border (so no neighbour clamps), in OpenCL's float8: the per-texel code above, lane by
 * lane, with selects for its branches. PoCL's loop vectorizer cannot turn the scalar code into
 * SIMD (LLVM's SLP pass in its front end pairs the u and v arithmetic into two-wide vectors
 * first, and the loop vectorizer refuses vector types), so the kernel says it itself. Keep the
 * two in step: Kernels.WriteErosionMatchesReference checks both paths against the scalar
 * reference (its fixture's rows have border spans and float8 spans). */
inline float8 ww_godunov8(float8 a, float8 b, int8 eroding) {
  a = select(-a, a, eroding);
  b = select(-b, b, eroding);
  const float8 larger = select(b, a, fabs(a) > fabs(b));
  const float8 smaller = select(b, a, fabs(a) < fabs(b));
  const float8 s =
      select(select(smaller, (float8)(0.0f), (b <= 0.0f) & (a >= 0.0f)), larger, a <= b);
  return select(-s, s, eroding);
}

inline WwVec8 ww_current_tangent8(__global const float* base_normal, int n, int forward,
                                  int backward, WwVec8 nb, WwVec8 derivative, float8 e) {
  const WwVec8 tangent = ww_sub8(derivative, ww_scale8(nb, ww_dot8(derivative, nb)));
  WwVec8 dn =
      ww_scale8(ww_sub8(ww_load8(base_normal, n, forward), ww_load8(base_normal, n, backward)),
                (float8)(0.5f));
  dn = ww_sub8(dn, ww_scale8(nb, ww_dot8(dn, nb)));
  WwVec8 change = ww_scale8(dn, -e);
  const float8 ratio = sqrt(ww_dot8(change, change) / fmax(ww_dot8(tangent, tangent), 1e-30f));
  change = ww_scale8(
      change, select((float8)(1.0f), WW_FRAME_SHRINK_MAX / ratio, ratio > WW_FRAME_SHRINK_MAX));
  return ww_add8(tangent, change);
}

float8 ww_erosion_at8(__constant WwSimParams* params, __global const float* height,
                      __global const float* offset, __global const float* base_normal,
                      __global const float* surface_derivatives, __global const uchar* flags,
                      int i) {
  const int n = params->texel_count, w = params->width;
  const WwVec8 nb = ww_load8(base_normal, n, i);
  const WwVec8 su = ww_load8(surface_derivatives, n, i);
  const WwVec8 sv = ww_load8(surface_derivatives + 3 * n, n, i);
  const float8 tilt_u = -ww_dot8(su, nb), tilt_v = -ww_dot8(sv, nb);
  const float8 e = vload8(0, offset + i);
  const WwVec8 tu = ww_current_tangent8(base_normal, n, i + 1, i - 1, nb, su, e);
  const WwVec8 tv = ww_current_tangent8(base_normal, n, i + w, i - w, nb, sv, e);
  const float8 guu = ww_dot8(tu, tu), gvv = ww_dot8(tv, tv);
  const float8 guv_max = sqrt((1.0f - WW_MIN_AXIS_SIN2) * guu * gvv);
  const float8 guv = clamp(ww_dot8(tu, tv), -guv_max, guv_max);
  const float8 inv_det = 1.0f / fmax(guu * gvv - guv * guv, 1e-30f);
  const float8 au = tilt_u + (e - vload8(0, offset + i - 1));
  const float8 bu = tilt_u + (vload8(0, offset + i + 1) - e);
  const float8 av = tilt_v + (e - vload8(0, offset + i - w));
  const float8 bv = tilt_v + (vload8(0, offset + i + w) - e);
  const float8 h0 = vload8(0, height + i), h1 = vload8(0, height + n + i);

  const int8 eroding = h0 >= 0.0f;
  const float8 pu = ww_godunov8(au, bu, eroding), pv = ww_godunov8(av, bv, eroding);
  const float8 q = (gvv * pu * pu - 2.0f * guv * pu * pv + guu * pv * pv) * inv_det;
  const float8 g = sqrt(1.0f + q);

  WwVec8 wind;
  wind.x = (float8)(params->wind[0]);
  wind.y = (float8)(params->wind[1]);
  wind.z = (float8)(params->wind[2]);
  const float8 tw_u = ww_dot8(tu, wind), tw_v = ww_dot8(tv, wind);
  const float8 wu = (gvv * tw_u - guv * tw_v) * inv_det;
  const float8 wv = (guu * tw_v - guv * tw_u) * inv_det;
  const float8 su_w = select(au, bu, h1 * wu > 0.0f);
  const float8 sv_w = select(av, bv, h1 * wv > 0.0f);
  const float8 facing = fmax(ww_dot8(wind, nb) + wu * su_w + wv * sv_w, 0.0f);

  const float8 erosion = params->erosion_scale * (h0 * g + h1 * facing);
  const int8 valid = convert_int8((vload8(0, flags + i) & (uchar8)(WW_FLAG_VALID)) != (uchar8)(0));
  return select((float8)(0.0f), erosion, valid);
}

/* One work-item per WW_ROW_SPAN texels of a row: float8 away from the atlas border,
 * texel by texel next to it and at the row's end. */
__kernel void write_erosion(__constant WwSimParams* params, __global const float* height,
                            __global const float* offset, __global const float* base_normal,
                            __global const float* surface_derivatives, __global const uchar* flags,
                            __global float* erosion) {
  const int x0 = get_global_id(0) * WW_ROW_SPAN;
  const int y = get_global_id(1);
  const int w = params->width;
  if (ww_span_inside(x0, y, w, params->height)) {
    const int i = y * w + x0;
    vstore8(ww_erosion_at8(params, height, offset, base_normal, surface_derivatives, flags, i), 0,
            erosion + i);
    return;
  }
  for (int x = x0; x < min(x0 + WW_ROW_SPAN, w); ++x)
    erosion[y * w + x] =
        ww_erosion_at(params, height, offset, base_normal, surface_derivatives, flags, x, y);
}
