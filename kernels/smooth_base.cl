/* smooth_base: one Jacobi iteration of the heat equation on the welded base mesh,
 * v <- v + lambda * (sum_j w_ij v_j / sum_j w_ij - v) with w_ij = 1 / |edge_ij|^2, so the added
 * variance is isotropic in model units. Run as many times as the feature size asks
 * (docs/simulation.md, "Curvature at the feature size"); ping-pong buffers. */
#include "common.cl"

__kernel void smooth_base(__global const uint* offsets, __global const uint* neighbours,
                          __global const float* weights, __global const float* in,
                          uint vertex_count, float lambda, __global float* out) {
  const uint v = get_global_id(0);
  if (v >= vertex_count) return;
  float sum = 0.0f, weight = 0.0f;
  for (uint k = offsets[v]; k < offsets[v + 1]; ++k) {
    sum += weights[k] * in[neighbours[k]];
    weight += weights[k];
  }
  const float c = in[v];
  out[v] = weight > 0.0f ? c + lambda * (sum / weight - c) : c;
}
