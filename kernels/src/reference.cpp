// Scalar references of the simulation kernels (see reference.h and docs/design.md §4).
#include "windworn/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  dvec3 pu, pv, puv;
  dvec3 c, e, w, n, s;  // D = e N_B at the texel and its four neighbours
};

Derivatives derivatives(const WwSimParams& p, const float* offset, const float* base_normal,
                        const float* sd, size_t i) {
  const size_t n = size_t(p.texel_count);
  const size_t w = size_t(p.width);
  auto d = [&](size_t j) { return load(base_normal, n, j) * double(offset[j]); };
  const dvec3 c = d(i), e = d(i + 1), west = d(i - 1), north = d(i + w), south = d(i - w);
  const dvec3 ne = d(i + w + 1), nw = d(i + w - 1), se = d(i - w + 1), sw = d(i - w - 1);
  Derivatives r;
  r.c = c, r.e = e, r.w = west, r.n = north, r.s = south;
  r.pu = load(sd, n, i) - (e - west) * 0.5;
  r.pv = load(sd + 3 * n, n, i) - (north - south) * 0.5;
  r.puv = load(sd + 9 * n, n, i) - ((ne - se) - (nw - sw)) * 0.25;
  return r;
}

}  // namespace

double erosionResistance(const WwMaterial& m, double kappa) {
  return double(m.r[0]) + kappa * (double(m.r[1]) + kappa * double(m.r[2]));
}

double curvatureResponse(const WwSimParams& p, const WwMaterial& m, double k) {
  const double t = p.transition, rate = p.deposition_rate, r3 = m.r[3];
  if (k >= 0.0) return 1.0 / erosionResistance(m, k);
  if (k > -t) return r3 * (1.0 - (-k) * (1.0 + rate * t) / t);  // the erosion/deposition blend
  return -rate * -k * r3;
}

void erosionHeight(const WwSimParams& p, const float* curvature, const float* exposure,
                   const uint8_t* material, const uint8_t* flags, float* height) {
  const size_t n = size_t(p.texel_count);
  const bool aeolian = p.model == WW_MODEL_AEOLIAN;
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) {
      height[i] = height[n + i] = 0.0f;
      continue;
    }
    const WwMaterial& m = p.materials[std::min<int>(material[i], p.material_count - 1)];
    const double c = curvatureResponse(p, m, curvature[i]);
    const double iso = aeolian ? double(p.wind_gain) * p.weathering : double(p.basic_wind);
    const double dir =
        double(p.wind_strength) * (aeolian ? double(p.wind_gain) * exposure[i] : 1.0);
    height[i] = float(iso * c);
    height[n + i] = float(dir * c);
  }
}

namespace {

/// Godunov's one-sided slope of an eroding front (see write_erosion.cl), mirrored for deposition.
double godunov(double a, double b, bool eroding) {
  if (!eroding) return -godunov(-a, -b, true);  // the mirror image e -> -e
  if (a <= b) return std::abs(a) > std::abs(b) ? a : b;
  if (b <= 0.0 && a >= 0.0) return 0.0;
  return std::abs(a) < std::abs(b) ? a : b;
}

}  // namespace

void writeErosion(const WwSimParams& p, const float* height, const float* offset,
                  const float* base_normal, const float* sd, const uint8_t* flags, float* erosion) {
  const size_t n = size_t(p.texel_count);
  const size_t w = size_t(p.width);
  const dvec3 wind = {p.wind[0], p.wind[1], p.wind[2]};
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) {
      erosion[i] = 0.0f;
      continue;
    }
    const dvec3 nb = load(base_normal, n, i), su = load(sd, n, i), sv = load(sd + 3 * n, n, i);
    const double tilt_u = -glm::dot(su, nb), tilt_v = -glm::dot(sv, nb);
    const double e = offset[i];
    // The current surface's frame: the rest frame less e dN_B (tangential), the change capped
    // at WW_FRAME_SHRINK_MAX of the rest tangent's length.
    auto frame = [&](const dvec3& derivative, size_t ahead, size_t behind) {
      const dvec3 t = derivative - nb * glm::dot(derivative, nb);
      dvec3 dn = 0.5 * (load(base_normal, n, ahead) - load(base_normal, n, behind));
      dn -= nb * glm::dot(dn, nb);
      dvec3 change = -e * dn;
      const double len = glm::length(change), limit = double(WW_FRAME_SHRINK_MAX) * glm::length(t);
      if (len > limit) change *= limit / len;
      return t + change;
    };
    const dvec3 tu = frame(su, i + 1, i - 1), tv = frame(sv, i + w, i - w);
    const double guu = glm::dot(tu, tu), gvv = glm::dot(tv, tv);
    // Axes at least asin(sqrt(WW_MIN_AXIS_SIN2)) apart.
    const double guv_max = std::sqrt((1.0 - double(WW_MIN_AXIS_SIN2)) * guu * gvv);
    const double guv = std::clamp(glm::dot(tu, tv), -guv_max, guv_max);
    const double det = guu * gvv - guv * guv;
    // Backward (a) and forward (b) slopes of d = d0 + e along u and v, depth per texel step.
    const double au = tilt_u + (e - offset[i - 1]), bu = tilt_u + (offset[i + 1] - e);
    const double av = tilt_v + (e - offset[i - w]), bv = tilt_v + (offset[i + w] - e);
    const double h0 = height[i], h1 = height[n + i];
    const double pu = godunov(au, bu, h0 >= 0), pv = godunov(av, bv, h0 >= 0);
    const double g = std::sqrt(1.0 + (gvv * pu * pu - 2.0 * guv * pu * pv + guu * pv * pv) / det);
    const double tw_u = glm::dot(tu, wind), tw_v = glm::dot(tv, wind);
    const double wu = (gvv * tw_u - guv * tw_v) / det, wv = (guu * tw_v - guv * tw_u) / det;
    const double facing = std::max(
        glm::dot(wind, nb) + wu * (h1 * wu > 0 ? bu : au) + wv * (h1 * wv > 0 ? bv : av), 0.0);
    erosion[i] = float(double(p.erosion_scale) * (h0 * g + h1 * facing));
  }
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

void addErosion(const WwSimParams& p, const float* filtered, const float* d0,
                const float* thickness, const uint8_t* flags, float* offset, float* eroded_total,
                float* deposited_total, float* through) {
  for (size_t i = 0; i < size_t(p.texel_count); ++i) {
    if (!isValid(flags, i) || through[i] != 0.0f) continue;
    const float e = offset[i];
    const float limit = 0.5f * thickness[i];
    const float e_max = std::min(p.max_displacement - d0[i], limit);
    const float e_new = std::clamp(e + filtered[i], -d0[i], std::max(e_max, e));
    const float delta = e_new - e;
    offset[i] = e_new;
    eroded_total[i] += std::max(delta, 0.0f);
    deposited_total[i] += std::max(-delta, 0.0f);
    if (e_new >= limit) through[i] = 1.0f;
  }
}

void shelter(const WwSimParams& p, const float* base_position, const float* base_normal,
             const float* d0, const float* offset, const float* normal, const uint8_t* flags,
             float* exposure) {
  const size_t n = size_t(p.texel_count);
  const int size = p.shelter_size;
  const dvec3 wind = {p.wind[0], p.wind[1], p.wind[2]};
  const dvec3 u = {p.shelter_u[0], p.shelter_u[1], p.shelter_u[2]};
  const dvec3 v = {p.shelter_v[0], p.shelter_v[1], p.shelter_v[2]};
  struct View {
    double px, py, depth;  // continuous pixel coordinates, depth along the wind
    int x0, y0;            // the lower corner of the 2 x 2 splat footprint
  };
  auto view = [&](size_t i) {
    const dvec3 pos =
        load(base_position, n, i) - load(base_normal, n, i) * double(d0[i] + offset[i]);
    const double px = (glm::dot(pos, u) + p.shelter_u[3]) * p.shelter_inv_pixel;
    const double py = (glm::dot(pos, v) + p.shelter_v[3]) * p.shelter_inv_pixel;
    const double z = std::max(double(p.shelter_depth_offset) - glm::dot(pos, wind), 0.0);
    return View{px, py, double(float(z)), int(std::floor(px - 0.5)), int(std::floor(py - 0.5))};
  };
  std::vector<float> depth(size_t(size) * size_t(size), std::numeric_limits<float>::infinity());
  auto footprint = [&](const View& t, auto&& f) {
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const int x = t.x0 + dx, y = t.y0 + dy;
        if (x >= 0 && y >= 0 && x < size && y < size)
          f(depth[size_t(y) * size_t(size) + size_t(x)]);
      }
  };
  for (size_t i = 0; i < n; ++i)
    if (isValid(flags, i)) {
      const View t = view(i);
      footprint(t, [&](float& d) { d = std::min(d, float(t.depth)); });
    }
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) {
      exposure[i] = 0.0f;
      continue;
    }
    const View t = view(i);
    const double px = t.px, py = t.py, z = t.depth;
    const double facing = glm::dot(wind, load(normal, n, i));
    if (facing < -0.1) {  // facing away: only the weathering reaches it
      exposure[i] = 0.0f;
      continue;
    }
    const double c = std::max(facing, 0.05);
    const double slope = std::sqrt(std::max(1.0 - c * c, 0.0)) / c / p.shelter_inv_pixel;
    const double bx = std::floor(px - 0.5), by = std::floor(py - 0.5);
    double sum = 0, weight = 0;
    for (int dy = 0; dy < 4; ++dy)
      for (int dx = 0; dx < 4; ++dx) {
        const int x = int(bx) - 1 + dx, y = int(by) - 1 + dy;
        const double ox = (dx - 1) - (px - 0.5 - bx), oy = (dy - 1) - (py - 0.5 - by);
        const double w = std::max(2.0 - std::abs(ox), 0.0) * std::max(2.0 - std::abs(oy), 0.0);
        double nearest = z;
        if (x >= 0 && y >= 0 && x < size && y < size)
          nearest = std::min(z, double(depth[size_t(y) * size_t(size) + size_t(x)]));
        const double bias = (1.0 + std::sqrt(ox * ox + oy * oy)) * slope;
        sum += w * std::exp(-std::max(z - nearest - bias, 0.0) / p.shelter_distance);
        weight += w;
      }
    exposure[i] = float(sum / weight);
  }
}

void updateNormals(const WwSimParams& p, const float* offset, const float* base_normal,
                   const float* surface_derivatives, const uint8_t* flags, float* normal) {
  const size_t n = size_t(p.texel_count);
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) continue;
    const Derivatives d = derivatives(p, offset, base_normal, surface_derivatives, i);
    const dvec3 c = glm::cross(d.pu, d.pv);
    // Outward: n . N_B >= 0 (update_normals).
    const double side = glm::dot(c, load(base_normal, n, i)) < 0 ? -1.0 : 1.0;
    const double len = std::sqrt(glm::dot(c, c));
    for (int k = 0; k < 3; ++k) normal[k * n + i] = float(side * c[k] / len);
  }
}

namespace {

/// The conormal flux through a cell face (update_curvature.cl's ww_face_flux).
dvec3 faceFlux(const dvec3& across, const dvec3& along) {
  const double aa = glm::dot(along, along), ac = glm::dot(along, across),
               cc = glm::dot(across, across);
  const double area = std::sqrt(std::max(aa * cc - ac * ac, 1e-30));
  return (across * aa - along * ac) / area;
}

}  // namespace

void updateCurvature(const WwSimParams& p, const float* offset, const float* base_normal,
                     const float* surface_derivatives, const float* normal, const uint8_t* flags,
                     float* mean_curvature, float* area_ratio) {
  const size_t n = size_t(p.texel_count);
  const float* sd = surface_derivatives;
  for (size_t i = 0; i < n; ++i) {
    if (!isValid(flags, i)) continue;
    const Derivatives d = derivatives(p, offset, base_normal, sd, i);
    const dvec3 nrm = load(normal, n, i);
    const double e = glm::dot(d.pu, d.pu), f = glm::dot(d.pu, d.pv), g = glm::dot(d.pv, d.pv);
    const double det = e * g - f * f;
    // Finite volumes: the conormal's net flux through the cell's faces over its area is
    // Delta_S P = -2 H N; across each face the one-sided difference of D, the rest surface's
    // part from S_u +- S_uu / 2, along it the central derivative moved half a texel by P_uv.
    const dvec3 su = load(sd, n, i), sv = load(sd + 3 * n, n, i);
    const dvec3 suu = load(sd + 6 * n, n, i) * 0.5, svv = load(sd + 12 * n, n, i) * 0.5;
    const dvec3 half_uv = d.puv * 0.5;
    const dvec3 laplace = (faceFlux(su + suu - (d.e - d.c), d.pv + half_uv) -
                           faceFlux(su - suu - (d.c - d.w), d.pv - half_uv)) +
                          (faceFlux(sv + svv - (d.n - d.c), d.pu + half_uv) -
                           faceFlux(sv - svv - (d.c - d.s), d.pu - half_uv));
    const double h = -0.5 * glm::dot(laplace, nrm) / std::sqrt(std::max(det, 1e-30));
    const double limit = 8.0 / std::sqrt(std::sqrt(std::max(det, 1e-30)));  // 8 / spacing
    mean_curvature[i] = float(std::clamp(h, -limit, limit));
    const dvec3 rest = glm::cross(su, sv);
    area_ratio[i] =
        float(std::sqrt(std::max(det, 0.0)) / std::sqrt(std::max(glm::dot(rest, rest), 1e-30)));
  }
}

void restrictToBase(const uint32_t* offsets, const uint32_t* texels, const float* weights,
                    const float* mean_curvature, const float* area_ratio, uint32_t vertex_count,
                    float* vertex_value) {
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double sum = 0, weight = 0;
    for (uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) {
      sum += double(weights[k]) * double(area_ratio[texels[k]]) * mean_curvature[texels[k]];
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
                  s.normal.data(), s.flags.data(), s.mean_curvature.data(), s.area_ratio.data());
  s.vertex_value.resize(s.vertex_count);
  std::vector<float> next(s.vertex_count);
  restrictToBase(s.restrict_offsets.data(), s.restrict_texels.data(), s.restrict_weights.data(),
                 s.mean_curvature.data(), s.area_ratio.data(), s.vertex_count,
                 s.vertex_value.data());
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
  ++s.step;
  const bool aeolian = s.params.model == WW_MODEL_AEOLIAN;
  for (int sub = 0; sub < s.substeps; ++sub) {
    erosionHeight(s.params, s.curvature.data(), s.exposure.data(), s.material.data(),
                  s.flags.data(), s.height.data());
    writeErosion(s.params, s.height.data(), s.offset.data(), s.base_normal.data(),
                 s.surface_derivatives.data(), s.flags.data(), s.erosion.data());
    refreshGutters(s.seams.data(), s.seams.size(), n, 1, s.erosion.data());
    lowpass(s.params, s.erosion.data(), s.flags.data(), s.filtered.data());
    addErosion(s.params, s.filtered.data(), s.d0.data(), s.thickness.data(), s.flags.data(),
               s.offset.data(), s.eroded_total.data(), s.deposited_total.data(), s.through.data());
    refreshGutters(s.seams.data(), s.seams.size(), n, 1, s.offset.data());
    if ((sub + 1) % s.geometry_interval == 0 || sub + 1 == s.substeps) {
      updateGeometry(s);
      if (aeolian &&
          shelterDue(s.step, sub, s.substeps, s.geometry_interval, s.dt, s.shelter_interval))
        shelter(s.params, s.base_position.data(), s.base_normal.data(), s.d0.data(),
                s.offset.data(), s.normal.data(), s.flags.data(), s.exposure.data());
    }
  }
}

bool shelterDue(int step, int sub, int substeps, int geometry_interval, double dt, int interval) {
  // Sub-steps of this step completed at the previous curvature update (0: the step's start) and
  // at this one; the clock times in units of the interval; a multiple reached in between (to
  // within rounding of the sum of steps) is due.
  const int before = (sub / geometry_interval) * geometry_interval;
  const double scale = dt / (double(substeps) * interval);
  const double start = double(step - 1) * substeps;
  return std::floor((start + sub + 1) * scale + 1e-9) > std::floor((start + before) * scale + 1e-9);
}

}  // namespace windworn::reference
