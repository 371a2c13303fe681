/* Host <-> kernel layouts, written in the common subset of C++ and OpenCL C (after embree's
 * *_device.h headers). The simulation driver static_asserts their sizes and offsets where it
 * uploads them; the kernels read SimParams from a __constant buffer.
 *
 * Map layout: every map is planar (channel c of texel i at c * texel_count + i), row-major,
 * texel i = y * width + x. Flags: bit 0 = valid (a simulated chart texel), bit 1 = gutter (a
 * texel refreshed from the seam table every step). */
#ifndef WINDWORN_SHARED_H
#define WINDWORN_SHARED_H

#ifdef __OPENCL_C_VERSION__
typedef int ww_int;
typedef uint ww_uint;
#else
#include <cstdint>
typedef int32_t ww_int;
typedef uint32_t ww_uint;
#endif

#define WW_MAX_MATERIALS 16
#define WW_FLAG_VALID 1
#define WW_FLAG_GUTTER 2

/* R(kappa) = r[0] + r[1] * kappa + r[2] * kappa^2 for kappa in [0, 1] (the quadratic through
 * (0, y0), (0.5, Emedium), (1, y2), docs/design.md §4); r[3] = 1 / R(0). */
typedef struct {
  float r[4];
} WwMaterial;

/* write_erosion's frame (docs/simulation.md, "Motion along the normal"): the base frame's
 * tangents follow the surface's depth e by -e dN_B until that change reaches this fraction of
 * their length, and a texel's axes are kept at least asin(sqrt(WW_MIN_AXIS_SIN2)) apart. */
#define WW_FRAME_SHRINK_MAX 0.1f
#define WW_MIN_AXIS_SIN2 0.1f

/* write_erosion and update_curvature cover this many consecutive texels of a row per work-item
 * (float8 away from the atlas border): their global size is (ceil(width / WW_ROW_SPAN),
 * height). */
#define WW_ROW_SPAN 8

#define WW_MODEL_SEED 0    /* the thesis's equations (docs/simulation.md, "Two models") */
#define WW_MODEL_AEOLIAN 1 /* sheltered directional wind plus weathering */

typedef struct {
  ww_int width;          /* atlas width, texels */
  ww_int height;         /* atlas height, texels */
  ww_int texel_count;    /* width * height */
  ww_int material_count; /* entries used in materials[], >= 1 */
  float wind[4];         /* W_d: unit vector to where the wind comes FROM; [3] unused */
  /* Wind view for sheltering: pixel (x, y) = ((P . u.xyz + u.w), (P . v.xyz + v.w)) *
   * shelter_inv_pixel; depth along the wind = shelter_depth_offset - P . W_d (> 0). */
  float shelter_u[4];
  float shelter_v[4];
  float basic_wind;          /* basicW, soil units, > Emin / (Emax - Emin) */
  float erosion_scale;       /* model units per soil unit and sub-step (scale * dt / substeps) */
  float deposition_rate;     /* concave texels: C = -rate * |kappa| / R(0) below -transition */
  float inv_curvature_scale; /* kappa = clamp(H * inv_curvature_scale, -1, 1) */
  float max_displacement;    /* shell depth: d = d0 + offset is kept in [0, max] */
  float smoothing;           /* low-pass blend in [0, 1]: 0 = off, 1 = full 3x3 binomial */
  float weathering;          /* aeolian: the isotropic part, in units of the full wind */
  float wind_gain;           /* aeolian: (1 + basicW) / (1 + weathering); seed: 1 */
  float transition;          /* kappa band [-transition, 0] of the erosion/deposition blend */
  float shelter_distance;    /* exposure = exp(-depth behind the first surface / this) */
  float shelter_inv_pixel;   /* 1 / shelter map pixel size, model units */
  float shelter_depth_offset;
  ww_int model;        /* WW_MODEL_SEED or WW_MODEL_AEOLIAN */
  ww_int shelter_size; /* shelter map width = height, pixels (0: no sheltering) */
  float wind_strength; /* weight of the directional part: 1 = the full wind, 0 = none */
  ww_int pad;
  WwMaterial materials[WW_MAX_MATERIALS];
} WwSimParams;

/* One gutter texel: map[dst] = sum_k weight[k] * map[src[k]] (taps are valid texels only).
 * The kernels' view of the seam table; C++ uses the bundle's own windworn::SeamEntry
 * (windworn/bundle.h), whose layout the simulation driver static_asserts equal to this one, and
 * uploads the table as it is. */
#ifdef __OPENCL_C_VERSION__
typedef struct {
  ww_uint dst;
  ww_uint src[4];
  float weight[4];
} WwSeam;
#endif

#endif /* WINDWORN_SHARED_H */
