// sRGB transfer functions of the renderer's CPU side (atlas albedo, background composite).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace windworn::render_detail {

inline float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

/// Linear [0, 1] -> 8-bit sRGB, through a table.
inline uint8_t linearToSrgb8(float v) {
  static const std::array<uint8_t, 4097> table = [] {
    std::array<uint8_t, 4097> t{};
    for (int i = 0; i <= 4096; ++i) {
      const double c = i / 4096.0;
      const double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      t[size_t(i)] = uint8_t(std::lround(std::clamp(e, 0.0, 1.0) * 255.0));
    }
    return t;
  }();
  return table[size_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 4096.0f))];
}

}  // namespace windworn::render_detail
