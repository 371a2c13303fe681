/* restrict_to_base: the first half of averaging the curvature at the feature size
 * (docs/simulation.md, "Curvature at the feature size"): each welded base vertex takes the
 * current surface's curvature integral H dA over the valid texels its triangles cover, divided
 * by their rest area (the weights are the hat function times the texel's rest area; H is
 * multiplied by the cell's current over rest area). A CSR gather in a fixed order, so the
 * result is deterministic. */
#include "common.cl"

__kernel void restrict_to_base(__global const uint* offsets, __global const uint* texels,
                               __global const float* weights, __global const float* mean_curvature,
                               __global const float* area_ratio, uint vertex_count,
                               __global float* vertex_value) {
  const uint v = get_global_id(0);
  if (v >= vertex_count) return;
  float sum = 0.0f, weight = 0.0f;
  for (uint k = offsets[v]; k < offsets[v + 1]; ++k) {
    sum += weights[k] * area_ratio[texels[k]] * mean_curvature[texels[k]];
    weight += weights[k];
  }
  vertex_value[v] = weight > 0.0f ? sum / weight : 0.0f;
}
