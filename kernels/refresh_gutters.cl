/* refresh_gutters: copies data across seams (docs/design.md §2, seam table): every gutter texel
 * takes the bilinear sample of its partner location on the other side of the seam, with the taps
 * the seam table holds (valid texels only, so the refresh is order independent). One work-item per
 * seam entry; `map` is one plane of `channels` planes of `texel_count` floats. */
#include "common.cl"

__kernel void refresh_gutters(__global const WwSeam* seams, ww_uint seam_count, ww_uint texel_count,
                              ww_uint channels, __global float* map) {
  const ww_uint s = get_global_id(0);
  if (s >= seam_count) return;
  const WwSeam e = seams[s];
  for (ww_uint c = 0; c < channels; ++c) {
    __global float* plane = map + c * texel_count;
    plane[e.dst] = e.weight[0] * plane[e.src[0]] + e.weight[1] * plane[e.src[1]] +
                   e.weight[2] * plane[e.src[2]] + e.weight[3] * plane[e.src[3]];
  }
}
