/* shelter_clear: resets the wind-view depth map of the sheltering pass (docs/simulation.md,
 * "Sheltering") to "nothing seen" before shelter_splat draws the surface into it. */
__kernel void shelter_clear(__global uint* depth, int count) {
  const int i = get_global_id(0);
  if (i < count) depth[i] = 0xffffffffu;
}
