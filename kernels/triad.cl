/* triad: the STREAM triad a = b + s * c, the bandwidth reference that `windworn bench` measures
 * on the same device in the same run (12 bytes moved per element). */
__kernel void triad(__global float* a, __global const float* b, __global const float* c, float s) {
  const int i = get_global_id(0);
  a[i] = b[i] + s * c[i];
}
