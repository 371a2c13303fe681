// Scalar references of the simulation kernels (see reference.h and docs/design.md §4).
#include "windworn/reference.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace windworn::reference {
namespace {

using glm::dvec3;

/// Texel i of a planar 3-channel map with n texels per plane.
dvec3 load(const float* map, size_t n, size_t i) {
  return {double(map[i]), double(map[n + i]), double(map[2 * n + i])};
}

bool isValid(const uint8_t* flags, size_t i) {
  return (flags[i] & WW_FLAG_VALID) != 0;
}

/// Displaced-surface derivatives at texel i: P = S - e * N_B, S's derivatives precomputed.
struct Derivatives {
  dvec3 pu, pv, puu, puv, pvv;
};

Derivatives derivatives(const WwSimParams& p, const float* offset, const float* base_normal,
                        const float* sd, size_t i) {
  const size_t n = size_t(p.texel_count);
  const size_t w = size_t(p.width);
  auto d = [&](size_t j) { return load(base_normal, n, j) * double(offset[j]); };
  const dvec3 c = d(i), e = d(i + 1), west = d(i - 1), north = d(i + w), south = d(i - w);
  const dvec3 ne = d(i + w + 1), nw = d(i + w - 1), se = d(i - w + 1), sw = d(i - w - 1);
  Derivatives r;
  r.pu = load(sd, n, i) - (e - west) * 0.5;
  r.pv = load(sd + 3 * n, n, i) - (north - south) * 0.5;
  r.puu = load(sd + 6 * n, n, i) - ((e - c * 2.0) + west);
  r.puv = load(sd + 9 * n, n, i) - ((ne - se) - (nw - sw)) * 0.25;
  r.pvv = load(sd + 12 * n, n, i) - ((north - c * 2.0) + south);
  return r;
}

}  // namespace

double erosionResistance(const WwMaterial& m, double kappa) {
  return double(m.r[0]) + kappa * (double(m.r[1]) + kappa * double(m.r[2]));
}

void erosionHeight(const WwSimParams& p, const float* normal, const float* curvature,
                   const uint8_t* material, const uint8_t* flags, float* height) {
  const size_t n = size_t(p.texel_count);
  const dvec3 wind = {p.wind[0], p.wind[1], p.wind[2]};
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) {
      height[i] = 0.0f;
      continue;
    }
    const double facing = glm::dot(wind, load(normal, n, i));
    // Backwind side: only the global wind acts.
    const double wt = facing > 0.0 ? facing + p.basic_wind : double(p.basic_wind);
    const WwMaterial& m = p.materials[std::min<int>(material[i], p.material_count - 1)];
    const double k = curvature[i];
    const double h = k >= 0.0 ? wt / erosionResistance(m, k)
                              : -double(p.deposition_rate) * -k * wt / erosionResistance(m, 0.0);
    height[i] = float(h);
  }
}

void writeErosion(const WwSimParams& p, const float* height, const uint8_t* flags, float* erosion) {
  for (size_t i = 0; i < size_t(p.texel_count); ++i)
    erosion[i] = isValid(flags, i) ? float(double(p.erosion_scale) * height[i]) : 0.0f;
}

void lowpass(const WwSimParams& p, const float* erosion, const uint8_t* flags, float* filtered) {
  const int w = p.width;
  for (int y = 0; y < p.height; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (!isValid(flags, i)) {
        filtered[i] = 0.0f;
        continue;
      }
      double sum = 0.0, weight = 0.0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t j = size_t(y + dy) * w + size_t(x + dx);
          if (!flags[j]) continue;  // empty texel: no data
          const double k = (2 - std::abs(dx)) * (2 - std::abs(dy));
          sum += k * erosion[j];
          weight += k;
        }
      const double e = erosion[i];
      filtered[i] = float(e + p.smoothing * (sum / weight - e));
    }
  }
}

void addErosion(const WwSimParams& p, const float* filtered, const float* d0, const uint8_t* flags,
                float* offset, float* eroded_total, float* deposited_total) {
  for (size_t i = 0; i < size_t(p.texel_count); ++i) {
    if (!isValid(flags, i)) continue;
    const float e = offset[i];
    const float e_new = std::clamp(e + filtered[i], -d0[i], p.max_displacement - d0[i]);
    const float delta = e_new - e;
    offset[i] = e_new;
    eroded_total[i] += std::max(delta, 0.0f);
    deposited_total[i] += std::max(-delta, 0.0f);
  }
}

void updateNormals(const WwSimParams& p, const float* offset, const float* base_normal,
                   const float* surface_derivatives, const uint8_t* flags, float* normal) {
  const size_t n = size_t(p.texel_count);
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) continue;
    const Derivatives d = derivatives(p, offset, base_normal, surface_derivatives, i);
    const dvec3 c = glm::cross(d.pu, d.pv);
    const double len = std::sqrt(glm::dot(c, c));
    for (int k = 0; k < 3; ++k) normal[k * n + i] = float(c[k] / len);
  }
}

void updateCurvature(const WwSimParams& p, const float* offset, const float* base_normal,
                     const float* surface_derivatives, const float* normal, const uint8_t* flags,
                     float* mean_curvature) {
  const size_t n = size_t(p.texel_count);
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) continue;
    const Derivatives d = derivatives(p, offset, base_normal, surface_derivatives, i);
    const dvec3 nrm = load(normal, n, i);
    const double e = glm::dot(d.pu, d.pu), f = glm::dot(d.pu, d.pv), g = glm::dot(d.pv, d.pv);
    const double l = glm::dot(d.puu, nrm), m = glm::dot(d.puv, nrm), nn = glm::dot(d.pvv, nrm);
    const double h = -(e * nn - 2.0 * f * m + g * l) / (2.0 * (e * g - f * f));
    mean_curvature[i] = float(h);
  }
}

void restrictToBase(const uint32_t* offsets, const uint32_t* texels, const float* weights,
                    const float* mean_curvature, uint32_t vertex_count, float* vertex_value) {
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double sum = 0, weight = 0;
    for (uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) {
      sum += double(weights[k]) * mean_curvature[texels[k]];
      weight += weights[k];
    }
    vertex_value[v] = weight > 0 ? float(sum / weight) : 0.0f;
  }
}

void smoothBase(const uint32_t* offsets, const uint32_t* neighbours, const float* weights,
                const float* in, uint32_t vertex_count, float lambda, float* out) {
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double sum = 0, weight = 0;
    for (uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) {
      sum += double(weights[k]) * in[neighbours[k]];
      weight += weights[k];
    }
    out[v] = weight > 0 ? float(in[v] + lambda * (sum / weight - in[v])) : in[v];
  }
}

void prolongFromBase(const WwSimParams& p, const uint32_t* texel_vertices,
                     const float* texel_weights, const float* vertex_value, const uint8_t* flags,
                     float* curvature) {
  for (size_t i = 0; i < size_t(p.texel_count); ++i) {
    if (!isValid(flags, i)) {
      curvature[i] = 0.0f;
      continue;
    }
    double h = 0;
    for (int k = 0; k < 3; ++k)
      h += double(texel_weights[3 * i + k]) * vertex_value[texel_vertices[3 * i + k]];
    curvature[i] = float(std::clamp(h * p.inv_curvature_scale, -1.0, 1.0));
  }
}

void refreshGutters(const SeamEntry* seams, size_t seam_count, size_t texel_count, int channels,
                    float* map) {
  for (int c = 0; c < channels; ++c) {
    float* plane = map + size_t(c) * texel_count;
    for (size_t s = 0; s < seam_count; ++s) {
      const SeamEntry& e = seams[s];
      double v = 0.0;
      for (int k = 0; k < 4; ++k) v += double(e.weight[k]) * plane[e.src[k]];
      plane[e.dst] = float(v);
    }
  }
}

void updateGeometry(State& s) {
  updateNormals(s.params, s.offset.data(), s.base_normal.data(), s.surface_derivatives.data(),
                s.flags.data(), s.normal.data());
  updateCurvature(s.params, s.offset.data(), s.base_normal.data(), s.surface_derivatives.data(),
                  s.normal.data(), s.flags.data(), s.mean_curvature.data());
  s.vertex_value.resize(s.vertex_count);
  std::vector<float> next(s.vertex_count);
  restrictToBase(s.restrict_offsets.data(), s.restrict_texels.data(), s.restrict_weights.data(),
                 s.mean_curvature.data(), s.vertex_count, s.vertex_value.data());
  for (int it = 0; it < s.smoothing_iterations; ++it) {
    smoothBase(s.adjacency_offsets.data(), s.adjacency.data(), s.adjacency_weights.data(),
               s.vertex_value.data(), s.vertex_count, s.smoothing_lambda, next.data());
    s.vertex_value.swap(next);
  }
  prolongFromBase(s.params, s.texel_vertices.data(), s.texel_weights.data(), s.vertex_value.data(),
                  s.flags.data(), s.curvature.data());
}

void step(State& s) {
  const size_t n = size_t(s.params.texel_count);
  erosionHeight(s.params, s.normal.data(), s.curvature.data(), s.material.data(), s.flags.data(),
                s.height.data());
  writeErosion(s.params, s.height.data(), s.flags.data(), s.erosion.data());
  refreshGutters(s.seams.data(), s.seams.size(), n, 1, s.erosion.data());
  lowpass(s.params, s.erosion.data(), s.flags.data(), s.filtered.data());
  addErosion(s.params, s.filtered.data(), s.d0.data(), s.flags.data(), s.offset.data(),
             s.eroded_total.data(), s.deposited_total.data());
  refreshGutters(s.seams.data(), s.seams.size(), n, 1, s.offset.data());
  updateGeometry(s);
}

}  // namespace windworn::reference
