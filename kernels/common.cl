/* Helpers shared by the windworn kernels: planar map access and the displaced-surface
 * derivatives of docs/design.md §4. The displaced position is P = B - d * N_B; with the rest
 * surface S = B - d0 * N_B and the simulation's offset e = d - d0 it is P = S - e * N_B. The
 * base-surface terms (S_u, S_v, S_uu, S_uv, S_vv) are precomputed in double at preprocess; at run
 * time only D = e * N_B is differenced, which is small, so the float32 second differences keep
 * their digits as the resolution grows (differencing absolute positions would lose them as 1/h^2).
 */
#ifndef WINDWORN_COMMON_CL
#define WINDWORN_COMMON_CL

#include "windworn_shared.h"

/* Scalar 3-vectors: PoCL's loop vectorizer (the work-items of a work-group become SIMD lanes)
 * gives up on calls that return vector types, so the per-texel math is written on scalars. */
typedef struct {
  float x, y, z;
} WwVec;

inline WwVec ww_vec(float x, float y, float z) {
  WwVec v;
  v.x = x;
  v.y = y;
  v.z = z;
  return v;
}
inline WwVec ww_load(__global const float* map, int n, int i) {
  return ww_vec(map[i], map[n + i], map[2 * n + i]);
}
inline void ww_store(__global float* map, int n, int i, WwVec v) {
  map[i] = v.x;
  map[n + i] = v.y;
  map[2 * n + i] = v.z;
}
inline WwVec ww_sub(WwVec a, WwVec b) {
  return ww_vec(a.x - b.x, a.y - b.y, a.z - b.z);
}
inline WwVec ww_add(WwVec a, WwVec b) {
  return ww_vec(a.x + b.x, a.y + b.y, a.z + b.z);
}
inline WwVec ww_scale(WwVec a, float s) {
  return ww_vec(a.x * s, a.y * s, a.z * s);
}
inline float ww_dot(WwVec a, WwVec b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline WwVec ww_cross(WwVec a, WwVec b) {
  return ww_vec(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

/* The same for the 8 consecutive texels i .. i + 7 of a row in OpenCL's float8, for kernels that
 * cover a span of a row per work-item (PoCL's loop vectorizer does not turn their scalar code
 * into SIMD: LLVM's SLP pass in its front end pairs the u and v arithmetic into two-wide
 * vectors first, and the loop vectorizer refuses vector types). */
typedef struct {
  float8 x, y, z;
} WwVec8;

inline WwVec8 ww_load8(__global const float* map, int n, int i) {
  WwVec8 v;
  v.x = vload8(0, map + i);
  v.y = vload8(0, map + n + i);
  v.z = vload8(0, map + 2 * n + i);
  return v;
}
inline WwVec8 ww_sub8(WwVec8 a, WwVec8 b) {
  a.x -= b.x;
  a.y -= b.y;
  a.z -= b.z;
  return a;
}
inline WwVec8 ww_add8(WwVec8 a, WwVec8 b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
inline WwVec8 ww_scale8(WwVec8 a, float8 s) {
  a.x *= s;
  a.y *= s;
  a.z *= s;
  return a;
}
inline float8 ww_dot8(WwVec8 a, WwVec8 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

inline WwVec8 ww_offset_vector8(__global const float* offset, __global const float* base_normal,
                                int n, int i) {
  return ww_scale8(ww_load8(base_normal, n, i), vload8(0, offset + i));
}

/* Whether the span of WW_ROW_SPAN texels from (x0, y) lies away from the atlas border, so that
 * its neighbours need no clamping and it can run in float8. */
inline int ww_span_inside(int x0, int y, int width, int height) {
  return x0 >= 1 && x0 + WW_ROW_SPAN <= width - 1 && y >= 1 && y + 1 < height;
}

/* D = e * N_B at texel i. */
inline WwVec ww_offset_vector(__global const float* offset, __global const float* base_normal,
                              int n, int i) {
  return ww_scale(ww_load(base_normal, n, i), offset[i]);
}

/* Offsets of the 3x3 neighbourhood of texel (x, y), clamped into the atlas so that kernels can
 * run branch-free over every texel (only never-valid border texels clamp): west, east, south,
 * north in linear-index units. */
typedef struct {
  int w, e, s, n;
} WwNeighbours;

inline WwNeighbours ww_neighbours(int x, int y, int width, int height) {
  WwNeighbours o;
  o.w = max(x - 1, 0) - x;
  o.e = min(x + 1, width - 1) - x;
  o.s = (max(y - 1, 0) - y) * width;
  o.n = (min(y + 1, height - 1) - y) * width;
  return o;
}

/* The displaced position P = B - (d0 + e) N_B at texel i. */
inline WwVec ww_position(__global const float* base_position, __global const float* base_normal,
                         __global const float* d0, __global const float* offset, int n, int i) {
  return ww_sub(ww_load(base_position, n, i),
                ww_scale(ww_load(base_normal, n, i), d0[i] + offset[i]));
}

/* The wind view of the sheltering pass: P's depth along the wind (> 0, growing away from the
 * wind source) and its continuous pixel coordinates in the shelter map. */
inline float ww_shelter_depth(__constant WwSimParams* p, WwVec pos) {
  return fmax(
      p->shelter_depth_offset - (p->wind[0] * pos.x + p->wind[1] * pos.y + p->wind[2] * pos.z),
      0.0f);
}
inline float ww_shelter_x(__constant WwSimParams* p, WwVec pos) {
  __constant const float* u = p->shelter_u;
  return (pos.x * u[0] + pos.y * u[1] + pos.z * u[2] + u[3]) * p->shelter_inv_pixel;
}
inline float ww_shelter_y(__constant WwSimParams* p, WwVec pos) {
  __constant const float* v = p->shelter_v;
  return (pos.x * v[0] + pos.y * v[1] + pos.z * v[2] + v[3]) * p->shelter_inv_pixel;
}

#endif /* WINDWORN_COMMON_CL */
