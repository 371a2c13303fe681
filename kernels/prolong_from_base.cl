/* prolong_from_base: the second half of measuring curvature at the base-mesh scale: each valid
 * texel interpolates the smoothed vertex curvature with its base triangle's barycentric
 * weights and normalizes it, kappa = clamp(H / curvature_scale, -1, 1), the curvature the
 * erosion height uses (docs/simulation.md, "Curvature at the feature size"). */
#include "common.cl"

__kernel void prolong_from_base(__constant WwSimParams* params, __global const uint* texel_vertices,
                                __global const float* texel_weights,
                                __global const float* vertex_value, __global const uchar* flags,
                                __global float* curvature) {
  const int i = get_global_id(0);
  if (i >= params->texel_count) return;
  if (!(flags[i] & WW_FLAG_VALID)) {
    curvature[i] = 0.0f;
    return;
  }
  const float h = texel_weights[3 * i] * vertex_value[texel_vertices[3 * i]] +
                  texel_weights[3 * i + 1] * vertex_value[texel_vertices[3 * i + 1]] +
                  texel_weights[3 * i + 2] * vertex_value[texel_vertices[3 * i + 2]];
  curvature[i] = clamp(h * params->inv_curvature_scale, -1.0f, 1.0f);
}
