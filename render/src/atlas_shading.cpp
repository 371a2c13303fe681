// The per-texel appearance maps (see atlas_shading.h), on two or more threads.
#include "atlas_shading.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "color.h"
#include "parallel_rows.h"
#include "windworn/error.h"

namespace windworn::render_detail {

namespace {

/// Material palette (sRGB): 0 soft sandstone, 1 hard grey rock, then other stones.
constexpr float kPaletteSrgb[16][3] = {
    {0.80f, 0.63f, 0.45f}, {0.47f, 0.47f, 0.50f}, {0.70f, 0.45f, 0.33f}, {0.62f, 0.60f, 0.52f},
    {0.85f, 0.78f, 0.62f}, {0.40f, 0.34f, 0.30f}, {0.72f, 0.52f, 0.40f}, {0.55f, 0.58f, 0.60f},
    {0.80f, 0.63f, 0.45f}, {0.47f, 0.47f, 0.50f}, {0.70f, 0.45f, 0.33f}, {0.62f, 0.60f, 0.52f},
    {0.85f, 0.78f, 0.62f}, {0.40f, 0.34f, 0.30f}, {0.72f, 0.52f, 0.40f}, {0.55f, 0.58f, 0.60f}};

float smoothstep01(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x * x * (3.0f - 2.0f * x);
}

}  // namespace

void prepareDisplacement(const AtlasMaps& atlas, const PlanarImage& d, const PlanarImage* eroded,
                         const PlanarImage* deposited, const PlanarImage* holes, double diagonal,
                         DisplacementMaps& out) {
  const int aw = atlas.width, ah = atlas.height;
  auto need = [&](const PlanarImage& img, const char* name) {
    if (img.width != aw || img.height != ah || img.channels != 1 ||
        img.data.size() != size_t(aw) * size_t(ah))
      throw InputError(name, fmt::format("map is {}x{}x{}, the model's atlas is {}x{}x1", img.width,
                                         img.height, img.channels, aw, ah));
  };
  need(d, "displacement");
  if (eroded) need(*eroded, "eroded_total");
  if (deposited) need(*deposited, "deposited_total");
  if (holes) need(*holes, "eroded_through");
  const size_t n = atlas.texels();
  DisplacementStats& stats = out.stats;
  stats = {};
  for (size_t i = 0; i < n; ++i)
    if (atlas.has_data[i] && std::isfinite(d.data[i]))
      stats.max_depth = std::max(stats.max_depth, d.data[i]);
  auto refresh = [&](std::vector<float>& map) {
    for (const SeamEntry& e : atlas.seams)
      map[e.dst] = e.weight[0] * map[e.src[0]] + e.weight[1] * map[e.src[1]] +
                   e.weight[2] * map[e.src[2]] + e.weight[3] * map[e.src[3]];
  };
  out.d = d.data;
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(out.d[i])) out.d[i] = atlas.d0[i];  // never let a NaN into the maps
  refresh(out.d);
  // Exposure tint range: the 5th and 95th percentile of the erosion depth d - d0 over valid
  // texels (sampled), at least 0.2% of the diagonal apart, starting at no erosion.
  auto percentiles = [&](auto value, float& lo, float& hi) {
    std::vector<float> v;
    v.reserve(n / 16 + 1);
    for (size_t i = 0; i < n; i += 16)
      if (atlas.valid[i]) v.push_back(value(i));
    lo = hi = 0;
    if (v.empty()) return;
    const auto lo_it = v.begin() + long(v.size() / 20);
    const auto hi_it = v.begin() + long(v.size() - 1 - v.size() / 20);
    std::nth_element(v.begin(), lo_it, v.end());
    lo = *lo_it;
    std::nth_element(lo_it, hi_it, v.end());
    hi = *hi_it;
  };
  {
    float lo = 0, hi = 0;
    percentiles([&](size_t i) { return std::max(d.data[i] - atlas.d0[i], 0.0f); }, lo, hi);
    out.exposure_lo = lo;
    out.exposure_hi = std::max(hi, lo + float(0.002 * diagonal));
  }
  // Erosion / deposition maps for the heat map.
  auto copy = [&](const PlanarImage* map, std::vector<float>& to) {
    if (map) {
      to = map->data;
      refresh(to);
    } else {
      to.assign(n, 0.0f);
    }
  };
  copy(eroded, out.eroded);
  copy(deposited, out.deposited);
  out.hole.clear();
  if (holes) {
    std::vector<float> h;
    copy(holes, h);
    out.hole.resize(n);
    for (size_t i = 0; i < n; ++i) out.hole[i] = h[i] > 0.5f;
  }
  for (size_t i = 0; i < n; ++i)
    if (atlas.has_data[i]) {
      stats.max_eroded = std::max(stats.max_eroded, out.eroded[i]);
      stats.max_deposited = std::max(stats.max_deposited, out.deposited[i]);
    }
  {
    // Heat-map ramp: 5th and 95th percentile of the net erosion; neutral at the low end, or at
    // 0 when some texels gained material (they turn blue).
    float lo = 0, hi = 0;
    percentiles([&](size_t i) { return out.eroded[i] - out.deposited[i]; }, lo, hi);
    out.heat_neutral = std::max(lo, 0.0f);
    out.heat_cold = std::min(lo, 0.0f) - 1e-12f;
    out.heat_hot = std::max(hi, out.heat_neutral + 1e-9f);
  }
}

void computeSurface(const AtlasMaps& atlas, const std::vector<float>& d,
                    std::vector<glm::vec3>& surface) {
  const int W = atlas.width;
  surface.resize(atlas.texels());
  parallelRows(atlas.height, [&](int y0, int y1) {
    for (size_t i = size_t(y0) * W; i < size_t(y1) * W; ++i)
      surface[i] = atlas.has_data[i] ? atlas.base_position[i] - d[i] * atlas.base_normal[i]
                                     : glm::vec3(0.0f);
  });
}

void computeNormals(const AtlasMaps& atlas, const std::vector<glm::vec3>& surface,
                    std::vector<glm::vec4>& normals) {
  const int W = atlas.width;
  if (normals.size() != atlas.texels()) normals.assign(atlas.texels(), glm::vec4(0.0f));
  parallelRows(atlas.height, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(y) * W + x;
        if (!atlas.has_data[i]) continue;
        const uint8_t l = atlas.links[i];
        // Central differences along u and v (one-sided where a neighbour is not linked).
        glm::vec3 diff[2];
        const size_t steps[2] = {1, size_t(W)};
        for (int a = 0; a < 2; ++a) {
          const bool fwd = l & (1u << (2 * a)), bwd = l & (2u << (2 * a));
          const glm::vec3& hi = surface[fwd ? i + steps[a] : i];
          const glm::vec3& lo = surface[bwd ? i - steps[a] : i];
          diff[a] = (hi - lo) * (fwd && bwd ? 0.5f : 1.0f);
        }
        glm::vec3 nrm = glm::cross(diff[0], diff[1]);
        const glm::vec3& nb = atlas.base_normal[i];
        const float len2 = glm::dot(nrm, nrm);
        if (len2 > 1e-40f) {
          float inv = 1.0f / std::sqrt(len2);
          if (glm::dot(nrm, nb) < 0) inv = -inv;
          nrm *= inv;
        } else {
          nrm = nb;
        }
        normals[i] = glm::vec4(nrm, 1.0f);
      }
  });
}

void computeAlbedo(const AtlasMaps& atlas, const DisplacementMaps& maps, bool exposure_tint,
                   bool heatmap, std::vector<uint8_t>& albedo) {
  const int W = atlas.width;
  const size_t n = atlas.texels();
  // Albedo through a table per material over one signed parameter (heat map: the net-erosion
  // ramp position; tint: erosion exposure in (0, 1], dust in [-1, 0)), 1024 entries.
  constexpr int kLut = 1024;
  std::vector<uint8_t> lut(16 * kLut * 4);
  const bool tint = exposure_tint, heat = heatmap;
  for (int k = 0; k < 16; ++k) {
    const glm::vec3 base(srgbToLinear(kPaletteSrgb[k][0]), srgbToLinear(kPaletteSrgb[k][1]),
                         srgbToLinear(kPaletteSrgb[k][2]));
    for (int j = 0; j < kLut; ++j) {
      const float v = -1.0f + 2.0f * float(j) / float(kLut - 1);
      glm::vec3 a = base;
      if (heat) {
        // Diverging ramp: deposition blue, the least-eroded (or uneroded) neutral grey, the
        // most-eroded red.
        const glm::vec3 grey(0.45f * glm::dot(base, glm::vec3(0.30f, 0.59f, 0.11f)) + 0.12f);
        const glm::vec3 hot = v < 0.5f ? glm::mix(glm::vec3(0.85f, 0.65f, 0.05f),
                                                  glm::vec3(0.90f, 0.25f, 0.02f), 2.0f * v)
                                       : glm::mix(glm::vec3(0.90f, 0.25f, 0.02f),
                                                  glm::vec3(0.55f, 0.01f, 0.01f), 2.0f * v - 1.0f);
        a = v >= 0 ? glm::mix(grey, hot, smoothstep01(v / 0.35f))
                   : glm::mix(grey, glm::vec3(0.02f, 0.10f, 0.75f), std::sqrt(-v));
      } else if (tint) {
        // Fresh rock lighter and warmer; dust paler.
        const glm::vec3 fresh = glm::min(base * glm::vec3(1.32f, 1.22f, 1.08f), glm::vec3(1.0f));
        a = v >= 0 ? glm::mix(base, fresh, smoothstep01(v))
                   : glm::mix(base, glm::vec3(0.60f, 0.52f, 0.38f), 0.6f * smoothstep01(-v));
      }
      uint8_t* e = &lut[4 * (size_t(k) * kLut + size_t(j))];
      for (int c = 0; c < 3; ++c) e[c] = linearToSrgb8(a[c]);
      e[3] = 255;
    }
  }
  const float spread = std::max(maps.exposure_hi - maps.exposure_lo, 1e-12f);
  const float hot_span = std::max(maps.heat_hot - maps.heat_neutral, 1e-12f);
  const float cold_span = std::max(-maps.heat_cold, 1e-12f);
  if (albedo.size() != 4 * n) albedo.assign(4 * n, 0);
  parallelRows(atlas.height, [&](int y0, int y1) {
    for (size_t i = size_t(y0) * W; i < size_t(y1) * W; ++i) {
      if (!atlas.has_data[i]) continue;
      float v = 0.0f;
      if (heat) {
        const float net = maps.eroded[i] - maps.deposited[i];
        // Blue only where material was deposited (net < 0); below the neutral level otherwise
        // (less eroded than most) stays grey.
        v = net >= maps.heat_neutral ? (net - maps.heat_neutral) / hot_span
                                     : (net < 0.0f ? net / cold_span : 0.0f);
      } else if (tint) {
        const float erosion = maps.d[i] - atlas.d0[i];
        v = erosion >= 0 ? std::max(erosion - maps.exposure_lo, 0.0f) / spread : erosion / spread;
      }
      const int j = int((std::clamp(v, -1.0f, 1.0f) + 1.0f) * (0.5f * float(kLut - 1)) + 0.5f);
      std::memcpy(&albedo[4 * i], &lut[4 * (size_t(atlas.material[i] & 15) * kLut + size_t(j))], 4);
    }
  });
}

}  // namespace windworn::render_detail
