// A planar float image: the in-memory layout of every bundle map and of the OpenCL buffers.
#pragma once

#include <cstddef>
#include <vector>

namespace windworn {

/// A planar float image: `channels` planes of width*height floats.
struct PlanarImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;  // size channels*width*height, plane c at offset c*width*height

  PlanarImage() = default;
  PlanarImage(int w, int h, int c, float fill = 0.0f)
      : width(w), height(h), channels(c), data(size_t(w) * size_t(h) * size_t(c), fill) {}
  size_t pixels() const { return size_t(width) * size_t(height); }
  float& at(int c, int x, int y) { return data[size_t(c) * pixels() + size_t(y) * width + x]; }
  float at(int c, int x, int y) const { return data[size_t(c) * pixels() + size_t(y) * width + x]; }
  float* plane(int c) { return data.data() + size_t(c) * pixels(); }
  const float* plane(int c) const { return data.data() + size_t(c) * pixels(); }
};

}  // namespace windworn
