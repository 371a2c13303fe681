// A tiny 5x7 bitmap font for the material mask of builtin:cggm-cylinder: only the glyphs the
// builtins spell. Each glyph is 7 rows, top row first; in a row, bit 4 is the leftmost column.
#pragma once

#include <array>
#include <cstdint>

namespace windworn::font5x7 {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;

using Glyph = std::array<uint8_t, kGlyphHeight>;

// clang-format off
inline constexpr Glyph kC = {
    0b01110,
    0b10001,
    0b10000,
    0b10000,
    0b10000,
    0b10001,
    0b01110,
};
inline constexpr Glyph kG = {
    0b01110,
    0b10001,
    0b10000,
    0b10111,
    0b10001,
    0b10001,
    0b01111,
};
inline constexpr Glyph kM = {
    0b10001,
    0b11011,
    0b10101,
    0b10101,
    0b10001,
    0b10001,
    0b10001,
};
inline constexpr Glyph kBlank = {0, 0, 0, 0, 0, 0, 0};
// clang-format on

/// The glyph of `c` (C, G, M; anything else is blank).
constexpr const Glyph& glyph(char c) {
  switch (c) {
    case 'C':
      return kC;
    case 'G':
      return kG;
    case 'M':
      return kM;
    default:
      return kBlank;
  }
}

/// True when column `col` (0 = left) of row `row` (0 = top) of glyph `c` is set.
constexpr bool pixel(char c, int col, int row) {
  if (col < 0 || col >= kGlyphWidth || row < 0 || row >= kGlyphHeight) return false;
  return ((glyph(c)[size_t(row)] >> (kGlyphWidth - 1 - col)) & 1u) != 0;
}

}  // namespace windworn::font5x7
