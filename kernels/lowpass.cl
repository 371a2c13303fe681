/* lowpass: the low-pass filter of the erosion map (seed §3.4 step 3): a 3x3 binomial kernel
 * (1 2 1)^T (1 2 1) / 16 over the texels that hold data (valid or gutter; weights renormalized
 * where a neighbour is empty), blended with the unfiltered value by `smoothing`. Seam-aware
 * because gutters were refreshed from their partners across the seam. Valid texels only. */
#include "common.cl"

__kernel void lowpass(__constant WwSimParams* params, __global const float* erosion,
                      __global const uchar* flags, __global float* filtered) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  const int width = params->width;
  if (x >= width || y >= params->height) return;
  const int i = y * width + x;
  if (!(flags[i] & WW_FLAG_VALID)) {
    filtered[i] = 0.0f;
    return;
  }
  float sum = 0.0f;
  float weight = 0.0f;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int j = i + dy * width + dx;
      const float w = (float)((2 - abs(dx)) * (2 - abs(dy)));
      const float has = flags[j] ? 1.0f : 0.0f;
      sum += has * w * erosion[j];
      weight += has * w;
    }
  }
  const float e = erosion[i];
  filtered[i] = e + params->smoothing * (sum / weight - e);
}
