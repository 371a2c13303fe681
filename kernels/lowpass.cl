/* lowpass: the low-pass filter of the erosion map (seed §3.4 step 3): a 3x3 binomial kernel
 * (1 2 1)^T (1 2 1) / 16 over the texels that hold data (valid or gutter; weights renormalized
 * where a neighbour is empty), blended with the unfiltered value by `smoothing`. Seam-aware
 * because gutters were refreshed from their partners across the seam. Valid texels only; the
 * others are written 0. Branch-free so the work-items vectorize. */
#include "common.cl"

__kernel void lowpass(__constant WwSimParams* params, __global const float* erosion,
                      __global const uchar* flags, __global float* filtered) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  const int w = params->width;
  const int h = params->height;
  const int i = y * w + x;
  const WwNeighbours o = ww_neighbours(x, y, w, h);
  /* Binomial weights times "has data" (valid or gutter): rows south, centre, north. */
  const int j0 = i + o.s + o.w, j1 = i + o.s, j2 = i + o.s + o.e;
  const int j3 = i + o.w, j5 = i + o.e;
  const int j6 = i + o.n + o.w, j7 = i + o.n, j8 = i + o.n + o.e;
  const float w0 = flags[j0] ? 1.0f : 0.0f, w1 = flags[j1] ? 2.0f : 0.0f;
  const float w2 = flags[j2] ? 1.0f : 0.0f, w3 = flags[j3] ? 2.0f : 0.0f;
  const float w4 = flags[i] ? 4.0f : 0.0f, w5 = flags[j5] ? 2.0f : 0.0f;
  const float w6 = flags[j6] ? 1.0f : 0.0f, w7 = flags[j7] ? 2.0f : 0.0f;
  const float w8 = flags[j8] ? 1.0f : 0.0f;
  const float sum = w0 * erosion[j0] + w1 * erosion[j1] + w2 * erosion[j2] + w3 * erosion[j3] +
                    w4 * erosion[i] + w5 * erosion[j5] + w6 * erosion[j6] + w7 * erosion[j7] +
                    w8 * erosion[j8];
  const float weight = w0 + w1 + w2 + w3 + w4 + w5 + w6 + w7 + w8;
  const float e = erosion[i];
  const float out = e + params->smoothing * (sum / fmax(weight, 1.0f) - e);
  filtered[i] = (flags[i] & WW_FLAG_VALID) ? out : 0.0f;
}
