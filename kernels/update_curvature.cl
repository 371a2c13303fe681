/* update_curvature: signed mean curvature of the displaced surface P = S - e * N_B, from the
 * Laplace-Beltrami operator in finite-volume form (docs/simulation.md, "Normals and
 * curvature"): the net flux of the conormal through the four faces of the texel's cell, over
 * the cell's area, is Delta_S P = -2 H N, the sign chosen so that convex is positive with
 * outward normals. A face's flux is the unit conormal times the face's length, so a crease
 * between two texels adds its turning however steep its sides (the fundamental forms' L, M, N
 * from second differences gave a crease's texels |H| in the tens of thousands, of either sign,
 * and a sum that moved with the crease's sub-texel position). This is the texel-scale
 * curvature, clamped to |H| <= 8 / texel spacing; the erosion uses it averaged at the feature
 * size (restrict_to_base, smooth_base, prolong_from_base), weighted by the cell's area ratio
 * (current over rest area, also written here). Valid texels get H and the ratio; others are
 * left untouched. */
#include "common.cl"

/* The conormal flux through a face of a texel's cell: across the face the surface's derivative
 * is `across`, along it `along`; sqrt(det) g^-1 gives (|along|^2 across - (along . across)
 * along) / |along x across|, the unit conormal times the face's length |along| (for the faces
 * crossed along v, across = P_v and along = P_u: the same expression). */
inline WwVec ww_face_flux(WwVec across, WwVec along) {
  const float aa = ww_dot(along, along), ac = ww_dot(along, across), cc = ww_dot(across, across);
  const float area = sqrt(fmax(aa * cc - ac * ac, 1e-30f));
  return ww_scale(ww_sub(ww_scale(across, aa), ww_scale(along, ac)), 1.0f / area);
}

/* H at texel (x, y), clamped; *ratio: the cell's current area over its rest area. */
float ww_mean_curvature_at(__constant WwSimParams* params, __global const float* offset,
                           __global const float* base_normal,
                           __global const float* surface_derivatives, __global const float* normal,
                           int x, int y, float* ratio) {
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
  const WwVec su = ww_load(sd, n, i), sv = ww_load(sd + 3 * n, n, i);
  const WwVec pu = ww_sub(su, ww_scale(ww_sub(de, dw), 0.5f));
  const WwVec pv = ww_sub(sv, ww_scale(ww_sub(dn, ds), 0.5f));
  const WwVec puv = ww_sub(ww_load(sd + 9 * n, n, i),
                           ww_scale(ww_sub(ww_sub(dne, dse), ww_sub(dnw, dsw)), 0.25f));
  const WwVec nrm = ww_load(normal, n, i);
  const float e = ww_dot(pu, pu), f = ww_dot(pu, pv), g = ww_dot(pv, pv);
  const float det = e * g - f * f;
  /* Finite volumes: the Laplace-Beltrami operator of P over the texel's cell is the net flux of
   * the conormal through its four faces, sqrt(det) g^ab P_b per face, divided by the cell's
   * area, and 2 H N = -Delta_S P. Each face's slope across it is the one-sided difference of D
   * (the rest surface's part to second order from S_u +- S_uu / 2), so a crease between two
   * texels contributes its turning, bounded by the face length, however steep its sides. */
  const WwVec h_uv = ww_scale(puv, 0.5f);
  const WwVec suu = ww_scale(ww_load(sd + 6 * n, n, i), 0.5f);
  const WwVec svv = ww_scale(ww_load(sd + 12 * n, n, i), 0.5f);
  const WwVec fe = ww_face_flux(ww_sub(ww_add(su, suu), ww_sub(de, dc)), ww_add(pv, h_uv));
  const WwVec fw = ww_face_flux(ww_sub(ww_sub(su, suu), ww_sub(dc, dw)), ww_sub(pv, h_uv));
  const WwVec fn = ww_face_flux(ww_sub(ww_add(sv, svv), ww_sub(dn, dc)), ww_add(pu, h_uv));
  const WwVec fs = ww_face_flux(ww_sub(ww_sub(sv, svv), ww_sub(dc, ds)), ww_sub(pu, h_uv));
  const WwVec laplace = ww_add(ww_sub(fe, fw), ww_sub(fn, fs));
  const float h = -0.5f * ww_dot(laplace, nrm) * rsqrt(fmax(det, 1e-30f));
  /* A radius far below the texel spacing is not resolved: |H| is kept below 8 / spacing, so
   * that one spiked texel (a bake outlier, a crease) cannot dominate the average at the
   * feature size. */
  const float limit = 8.0f * rsqrt(sqrt(fmax(det, 1e-30f)));
  /* The cell's area against its rest area |S_u x S_v|: restrict_to_base weights H by it, so
   * that the feature-size average is of the curvature integral H dA (the net turning of the
   * normal, bounded however far a cell has shrunk), not of H itself. */
  const WwVec rest = ww_cross(su, sv);
  *ratio = sqrt(fmax(det, 0.0f)) * rsqrt(fmax(ww_dot(rest, rest), 1e-30f));
  return clamp(h, -limit, limit);
}

inline WwVec8 ww_face_flux8(WwVec8 across, WwVec8 along) {
  const float8 aa = ww_dot8(along, along), ac = ww_dot8(along, across),
               cc = ww_dot8(across, across);
  const float8 area = sqrt(fmax(aa * cc - ac * ac, 1e-30f));
  return ww_scale8(ww_sub8(ww_scale8(across, aa), ww_scale8(along, ac)), 1.0f / area);
}

/* The same for the 8 texels i .. i + 7 of a row away from the atlas border, lane by lane (kept
 * in step with the scalar code above: Kernels.UpdateNormalsAndCurvatureMatchReference checks
 * both paths against the reference). */
float8 ww_mean_curvature_at8(__constant WwSimParams* params, __global const float* offset,
                             __global const float* base_normal,
                             __global const float* surface_derivatives,
                             __global const float* normal, int i, float8* ratio) {
  const int n = params->texel_count, w = params->width;
  __global const float* sd = surface_derivatives;
  const WwVec8 dc = ww_offset_vector8(offset, base_normal, n, i);
  const WwVec8 de = ww_offset_vector8(offset, base_normal, n, i + 1);
  const WwVec8 dw = ww_offset_vector8(offset, base_normal, n, i - 1);
  const WwVec8 dn = ww_offset_vector8(offset, base_normal, n, i + w);
  const WwVec8 ds = ww_offset_vector8(offset, base_normal, n, i - w);
  const WwVec8 dne = ww_offset_vector8(offset, base_normal, n, i + w + 1);
  const WwVec8 dnw = ww_offset_vector8(offset, base_normal, n, i + w - 1);
  const WwVec8 dse = ww_offset_vector8(offset, base_normal, n, i - w + 1);
  const WwVec8 dsw = ww_offset_vector8(offset, base_normal, n, i - w - 1);
  const WwVec8 su = ww_load8(sd, n, i), sv = ww_load8(sd + 3 * n, n, i);
  const float8 one_half = 0.5f;
  const WwVec8 pu = ww_sub8(su, ww_scale8(ww_sub8(de, dw), one_half));
  const WwVec8 pv = ww_sub8(sv, ww_scale8(ww_sub8(dn, ds), one_half));
  const WwVec8 puv = ww_sub8(ww_load8(sd + 9 * n, n, i),
                             ww_scale8(ww_sub8(ww_sub8(dne, dse), ww_sub8(dnw, dsw)), 0.25f));
  const WwVec8 nrm = ww_load8(normal, n, i);
  const float8 e = ww_dot8(pu, pu), f = ww_dot8(pu, pv), g = ww_dot8(pv, pv);
  const float8 det = e * g - f * f;
  const WwVec8 h_uv = ww_scale8(puv, one_half);
  const WwVec8 suu = ww_scale8(ww_load8(sd + 6 * n, n, i), one_half);
  const WwVec8 svv = ww_scale8(ww_load8(sd + 12 * n, n, i), one_half);
  const WwVec8 fe = ww_face_flux8(ww_sub8(ww_add8(su, suu), ww_sub8(de, dc)), ww_add8(pv, h_uv));
  const WwVec8 fw = ww_face_flux8(ww_sub8(ww_sub8(su, suu), ww_sub8(dc, dw)), ww_sub8(pv, h_uv));
  const WwVec8 fn = ww_face_flux8(ww_sub8(ww_add8(sv, svv), ww_sub8(dn, dc)), ww_add8(pu, h_uv));
  const WwVec8 fs = ww_face_flux8(ww_sub8(ww_sub8(sv, svv), ww_sub8(dc, ds)), ww_sub8(pu, h_uv));
  const WwVec8 laplace = ww_add8(ww_sub8(fe, fw), ww_sub8(fn, fs));
  const float8 h = -0.5f * ww_dot8(laplace, nrm) * rsqrt(fmax(det, 1e-30f));
  const float8 limit = 8.0f * rsqrt(sqrt(fmax(det, 1e-30f)));
  const float8 rx = su.y * sv.z - su.z * sv.y, ry = su.z * sv.x - su.x * sv.z,
               rz = su.x * sv.y - su.y * sv.x;
  *ratio = sqrt(fmax(det, 0.0f)) * rsqrt(fmax(rx * rx + ry * ry + rz * rz, 1e-30f));
  return clamp(h, -limit, limit);
}

/* One work-item per WW_ROW_SPAN texels of a row: float8 away from the atlas border,
 * texel by texel next to it and at the row's end. */
__kernel void update_curvature(__constant WwSimParams* params, __global const float* offset,
                               __global const float* base_normal,
                               __global const float* surface_derivatives,
                               __global const float* normal, __global const uchar* flags,
                               __global float* mean_curvature, __global float* area_ratio) {
  const int x0 = get_global_id(0) * WW_ROW_SPAN;
  const int y = get_global_id(1);
  const int w = params->width;
  if (ww_span_inside(x0, y, w, params->height)) {
    const int i = y * w + x0;
    const int8 valid =
        convert_int8((vload8(0, flags + i) & (uchar8)(WW_FLAG_VALID)) != (uchar8)(0));
    float8 ratio;
    const float8 h =
        ww_mean_curvature_at8(params, offset, base_normal, surface_derivatives, normal, i, &ratio);
    vstore8(select(vload8(0, mean_curvature + i), h, valid), 0, mean_curvature + i);
    vstore8(select(vload8(0, area_ratio + i), ratio, valid), 0, area_ratio + i);
    return;
  }
  for (int x = x0; x < min(x0 + WW_ROW_SPAN, w); ++x)
    if (flags[y * w + x] & WW_FLAG_VALID) {
      float ratio;
      mean_curvature[y * w + x] = ww_mean_curvature_at(params, offset, base_normal,
                                                       surface_derivatives, normal, x, y, &ratio);
      area_ratio[y * w + x] = ratio;
    }
}
