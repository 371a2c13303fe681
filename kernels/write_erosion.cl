/* write_erosion: writes the erosion height into the erosion map in model units,
 * E = erosion_scale * H, on valid texels and 0 elsewhere (seed §3.4 step 2). Gutter texels are
 * filled right after by refresh_gutters, so the low-pass filter sees data across seams. */
#include "common.cl"

__kernel void write_erosion(__constant WwSimParams* params, __global const float* height,
                            __global const uchar* flags, __global float* erosion) {
  const int i = get_global_id(0);
  if (i >= params->texel_count) return;
  erosion[i] = (flags[i] & WW_FLAG_VALID) ? params->erosion_scale * height[i] : 0.0f;
}
