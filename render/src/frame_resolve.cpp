// Supersample filter, flip and background composite of a read-back frame (see frame_resolve.h).
#include "frame_resolve.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "color.h"

namespace windworn::render_detail {

RenderResult resolveFrame(const FramePixels& px, int ss, const Background& bg,
                          const RenderOutputs& outputs, const glm::dmat4& proj) {
  const int W = px.width, H = px.height;
  const int w = W / ss, h = H / ss;
  RenderResult r;
  r.width = w;
  r.height = h;
  auto background = [&](int y, int c) {  // sRGB
    const float t = h > 1 ? float(y) / float(h - 1) : 0.0f;
    return bg.top[size_t(c)] + (bg.bottom[size_t(c)] - bg.top[size_t(c)]) * t;
  };
  const bool transparent = bg.kind == Background::Kind::kTransparent;
  r.coverage.resize(size_t(w) * h);
  if (!outputs.linear) {
    // 8-bit path (PNG frames): integer box filter and composite; colours are premultiplied
    // (background texels read (0, 0, 0, 0)).
    r.rgba.resize(4 * size_t(w) * h);
    const int n = ss * ss;
    for (int y = 0; y < h; ++y) {
      uint32_t back[3];
      for (int c = 0; c < 3; ++c)
        back[c] = uint32_t(std::lround(std::clamp(background(y, c), 0.0f, 1.0f) * 255.0f));
      uint8_t* out = &r.rgba[4 * size_t(y) * w];
      uint8_t* cov = &r.coverage[size_t(y) * w];
      if (ss == 1) {  // no filter: every texel is background (alpha 0) or object (alpha 1)
        const uint8_t* src = &px.color8[4 * size_t(H - 1 - y) * W];
        const uint8_t bg_px[4] = {uint8_t(back[0]), uint8_t(back[1]), uint8_t(back[2]),
                                  uint8_t(transparent ? 0 : 255)};
        for (int x = 0; x < w; ++x, out += 4, src += 4) {
          const bool object = src[3] >= 128;
          cov[x] = src[3];
          std::memcpy(out, object ? src : bg_px, 4);
          if (object) out[3] = 255;
        }
        continue;
      }
      for (int x = 0; x < w; ++x, out += 4) {
        uint32_t acc[4] = {0, 0, 0, 0};
        for (int sy = 0; sy < ss; ++sy) {
          const uint8_t* src = &px.color8[4 * (size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss))];
          for (int sx = 0; sx < ss; ++sx, src += 4)
            for (int c = 0; c < 4; ++c) acc[c] += src[c];
        }
        const uint32_t alpha = (acc[3] + uint32_t(n / 2)) / uint32_t(n);
        cov[x] = uint8_t(alpha);
        for (int c = 0; c < 3; ++c) {
          uint32_t v;
          if (transparent)
            v = acc[3] ? (acc[c] * 255u + acc[3] / 2) / acc[3] : 0u;
          else
            v = (acc[c] * 255u + back[c] * (255u * uint32_t(n) - acc[3]) + 255u * uint32_t(n) / 2) /
                (255u * uint32_t(n));
          out[c] = uint8_t(std::min(v, 255u));
        }
        out[3] = transparent ? uint8_t(alpha) : uint8_t(255);
      }
    }
  } else {
    const float inv = 1.0f / float(ss * ss);
    r.rgba_linear.resize(4 * size_t(w) * h);
    for (int y = 0; y < h; ++y) {
      float back[3];
      for (int c = 0; c < 3; ++c) back[c] = srgbToLinear(background(y, c));
      for (int x = 0; x < w; ++x) {
        float acc[4] = {0, 0, 0, 0};
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const size_t src = size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss + sx);
            for (int c = 0; c < 4; ++c) acc[c] += px.colorf[4 * src + size_t(c)];
          }
        for (float& a : acc) a *= inv;
        const size_t dst = size_t(y) * w + x;
        const float alpha = std::clamp(acc[3], 0.0f, 1.0f);
        r.coverage[dst] = uint8_t(std::lround(alpha * 255.0f));
        for (int c = 0; c < 3; ++c)
          r.rgba_linear[4 * dst + size_t(c)] =
              transparent ? (alpha > 0 ? acc[c] / alpha : 0.0f) : acc[c] + back[c] * (1.0f - alpha);
        r.rgba_linear[4 * dst + 3] = transparent ? alpha : 1.0f;
      }
    }
  }
  // Depth and normals: the nearest sample of each pixel's block (no averaging across edges).
  if (outputs.depth || outputs.normal) {
    if (outputs.depth) r.depth.assign(size_t(w) * h, std::numeric_limits<float>::infinity());
    if (outputs.normal) r.normal.assign(3 * size_t(w) * h, 0.0f);
    const glm::dmat4 inv_proj = glm::inverse(proj);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        size_t best = 0;
        float best_z = 2.0f;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const size_t src = size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss + sx);
            const float z =
                outputs.depth ? px.depth[src] : (px.normal[4 * src + 3] > 0 ? 0.5f : 1.0f);
            if (z < best_z) {
              best_z = z;
              best = src;
            }
          }
        const size_t dst = size_t(y) * w + x;
        if (best_z >= 1.0f) continue;
        if (outputs.depth) {
          const glm::dvec4 e = inv_proj * glm::dvec4(0.0, 0.0, 2.0 * best_z - 1.0, 1.0);
          r.depth[dst] = float(-e.z / e.w);
        }
        if (outputs.normal)
          for (int c = 0; c < 3; ++c)
            r.normal[3 * dst + size_t(c)] = px.normal[4 * best + size_t(c)];
      }
  }
  return r;
}

}  // namespace windworn::render_detail
