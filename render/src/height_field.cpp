// Relief mode's height field: texel owners, sag and cosb per model; heights and per-triangle
// ranges per displacement (see height_field.h).
#include "height_field.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "parallel_rows.h"
#include "windworn/uv_raster.h"

namespace windworn::render_detail {

HeightField buildHeightField(const BaseMesh& mesh, const AtlasMaps& atlas,
                             const ReliefMesh& relief) {
  const int W = atlas.width, H = atlas.height;
  const size_t n = atlas.texels();
  const size_t nt = mesh.position_indices.size();
  HeightField f;
  std::vector<int32_t>& owner = f.owner;
  owner.assign(n, -1);
  // Rasterize every uv triangle at texel centres (texel (x, y) at uv ((x + .5)/W, (y + .5)/H)).
  for (size_t t = 0; t < nt; ++t) {
    double X[3], Y[3];
    for (int k = 0; k < 3; ++k) {
      const auto& uv = mesh.uvs[mesh.uv_indices[t][size_t(k)]];
      X[k] = uvToTexel(uv[0], W);
      Y[k] = uvToTexel(uv[1], H);
    }
    rasterizeTriangle(X, Y, W, H, [&](int x, int y, const std::array<double, 3>&) {
      const size_t i = size_t(y) * W + x;
      if (owner[i] < 0 && atlas.has_data[i]) owner[i] = int32_t(t);
    });
  }
  // Texels with data outside every uv triangle (gutters): the owner of a linked neighbour (same
  // surface, never across a tile border into another chart), grown ring by ring.
  std::vector<size_t> frontier;
  for (size_t i = 0; i < n; ++i)
    if (owner[i] >= 0) frontier.push_back(i);
  for (int ring = 0; ring < 64 && !frontier.empty(); ++ring) {
    std::vector<size_t> next;
    std::vector<std::pair<size_t, int32_t>> claims;
    for (const size_t i : frontier) {
      const uint8_t l = atlas.links[i];
      const size_t nbrs[4] = {i + 1, i - 1, i + size_t(W), i - size_t(W)};
      for (int k = 0; k < 4; ++k)
        if ((l >> k) & 1) {
          const size_t j = nbrs[k];
          if (owner[j] < 0) claims.push_back({j, owner[i]});
        }
    }
    for (const auto& [j, t] : claims)
      if (owner[j] < 0) {
        owner[j] = t;
        next.push_back(j);
      }
    frontier = std::move(next);
  }
  f.sag.assign(n, 0.0f);
  f.cosb.assign(n, 1.0f);
  for (size_t i = 0; i < n; ++i) {
    if (owner[i] < 0) continue;
    const glm::dvec3 b(atlas.base_position[i]);
    const glm::dvec3 nb(atlas.base_normal[i]);
    f.sag[i] = float(glm::dot(b - relief.p0[size_t(owner[i])], relief.normal[size_t(owner[i])]));
    f.cosb[i] = float(glm::dot(nb, relief.normal[size_t(owner[i])]));
  }
  // The uv map of each triangle, inverted: texel coordinates of a point of its plane.
  f.to_texel_x.assign(nt, glm::dvec3(0.0));
  f.to_texel_y.assign(nt, glm::dvec3(0.0));
  f.texel_p0.assign(nt, glm::dvec2(0.0));
  f.face_p0 = relief.p0;
  f.face_n = relief.normal;
  for (size_t t = 0; t < nt; ++t) {
    glm::dvec3 p[3];
    glm::dvec2 q[3];
    for (int k = 0; k < 3; ++k) {
      const auto& v = mesh.positions[mesh.position_indices[t][size_t(k)]];
      const auto& uv = mesh.uvs[mesh.uv_indices[t][size_t(k)]];
      p[k] = {v[0], v[1], v[2]};
      q[k] = {uvToTexel(uv[0], W), uvToTexel(uv[1], H)};
    }
    // J (3x2) maps texel steps to the plane: J = E T^-1 with E = [p1 - p0, p2 - p0] and
    // T = [q1 - q0, q2 - q0]; its pseudo-inverse is T (E^T E)^-1 E^T.
    const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    const double a = glm::dot(e1, e1), b = glm::dot(e1, e2), c = glm::dot(e2, e2);
    const double det = a * c - b * b;
    f.texel_p0[t] = q[0];
    if (!(det > 1e-30 * a * c) || !std::isfinite(det)) continue;  // degenerate: no correction
    // (E^T E)^-1 E^T rows: barycentric coordinates of a plane vector.
    const glm::dvec3 r1 = (c * e1 - b * e2) / det, r2 = (a * e2 - b * e1) / det;
    const glm::dvec2 t1 = q[1] - q[0], t2 = q[2] - q[0];
    f.to_texel_x[t] = t1.x * r1 + t2.x * r2;
    f.to_texel_y[t] = t1.y * r1 + t2.y * r2;
  }
  // Vertex rings and the lateral margin: a ray entering the face can travel at least the
  // smallest altitude of the ring's triangles before it leaves the ring.
  std::vector<std::vector<uint32_t>> by_vertex(mesh.positions.size());
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      by_vertex[mesh.position_indices[t][size_t(k)]].push_back(uint32_t(t));
  std::vector<float> altitude(nt, 0.0f);
  for (size_t t = 0; t < nt; ++t) {
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
      p[k] = {q[0], q[1], q[2]};
    }
    const double area2 = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    const double longest =
        std::max({glm::length(p[1] - p[0]), glm::length(p[2] - p[1]), glm::length(p[0] - p[2])});
    altitude[t] = longest > 0 ? float(area2 / longest) : 0.0f;
  }
  f.ring_offsets.assign(nt + 1, 0);
  f.ring_tris.clear();
  f.ring_margin.assign(nt, 0.0f);
  std::vector<uint32_t> list;
  for (size_t t = 0; t < nt; ++t) {
    list.clear();
    for (int k = 0; k < 3; ++k)
      for (const uint32_t u : by_vertex[mesh.position_indices[t][size_t(k)]]) list.push_back(u);
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    float margin = std::numeric_limits<float>::max();
    for (const uint32_t u : list) margin = std::min(margin, altitude[u]);
    f.ring_margin[t] = 0.9f * margin;
    f.ring_tris.insert(f.ring_tris.end(), list.begin(), list.end());
    f.ring_offsets[t + 1] = uint32_t(f.ring_tris.size());
  }
  return f;
}

namespace {

/// Iterations of the lateral correction, and the most texels it may move a lookup.
constexpr int kLateralIterations = 8;
constexpr double kMaxLateralShift = 16.0;

/// The lateral correction of the heights (height_field.h): texel y of triangle t takes the
/// height of the surface point P(x) whose projection onto t's plane lands on y, x found by the
/// fixed-point iteration x <- x - (T_t(P(x)) - y) with T_t the plane's texel coordinates and P
/// interpolated bilinearly over linked texels with surface. Where the iteration leaves the
/// surface or does not settle within half a texel, the texel keeps its own height. P(x) is taken
/// relative to B(y) in double (differences of nearby base positions and d N_B), so the heights
/// keep the precision of sag - d cosb on models far from the origin.
void correctLaterally(const HeightField& field, const AtlasMaps& atlas, const std::vector<float>& d,
                      const std::vector<uint8_t>* hole, std::vector<float>& height,
                      std::vector<glm::vec2>& source) {
  const int W = atlas.width, H = atlas.height;
  const size_t n = atlas.texels();
  source.assign(n, glm::vec2(-1.0f));
  const std::vector<float> raw = height;
  // P at texel coordinates (sx, sy) minus B(y), when the four texels around it hold surface and
  // are linked.
  auto sample = [&](double sx, double sy, const glm::dvec3& b_y, glm::dvec3& rel) {
    const double fx0 = std::floor(sx), fy0 = std::floor(sy);
    if (!(fx0 >= 0 && fy0 >= 0 && fx0 + 1 < W && fy0 + 1 < H)) return false;
    const size_t i00 = size_t(fy0) * size_t(W) + size_t(fx0);
    const size_t taps[4] = {i00, i00 + 1, i00 + size_t(W), i00 + size_t(W) + 1};
    for (const size_t k : taps)
      if (raw[k] == kNoSurface) return false;
    const uint8_t* l = atlas.links.data();
    if (!(l[taps[0]] & kLinkRight) || !(l[taps[0]] & kLinkDown) || !(l[taps[1]] & kLinkDown) ||
        !(l[taps[2]] & kLinkRight))
      return false;
    const double fx = sx - fx0, fy = sy - fy0;
    const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    rel = glm::dvec3(0.0);
    for (int k = 0; k < 4; ++k) {
      const size_t j = taps[k];
      rel += w[k] * (glm::dvec3(atlas.base_position[j]) - b_y -
                     double(d[j]) * glm::dvec3(atlas.base_normal[j]));
    }
    return true;
  };
  parallelRows(H, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(y) * size_t(W) + size_t(x);
        const int32_t t = field.owner[i];
        if (t < 0 || raw[i] == kNoSurface) continue;
        const glm::dvec3 tx = field.to_texel_x[size_t(t)], ty = field.to_texel_y[size_t(t)];
        if (tx == glm::dvec3(0.0) && ty == glm::dvec3(0.0)) continue;
        const glm::dvec3 b_y(atlas.base_position[i]);
        // T_t(B(y)) - y: zero inside the face, not in its overhang.
        const glm::dvec3 r0 = b_y - field.face_p0[size_t(t)];
        const glm::dvec2 q0 = field.texel_p0[size_t(t)];
        const double bx = q0.x + glm::dot(tx, r0) - x, by = q0.y + glm::dot(ty, r0) - y;
        double sx = x, sy = y;
        glm::dvec3 rel;
        bool settled = false;
        for (int it = 0; it < kLateralIterations; ++it) {
          if (!sample(sx, sy, b_y, rel)) break;
          const double ex = bx + glm::dot(tx, rel), ey = by + glm::dot(ty, rel);
          settled = ex * ex + ey * ey < 0.25;
          if (ex * ex + ey * ey < 1e-8) break;
          sx -= ex;
          sy -= ey;
          if (std::abs(sx - x) > kMaxLateralShift || std::abs(sy - y) > kMaxLateralShift) {
            settled = false;
            break;
          }
        }
        if (!settled || !sample(sx, sy, b_y, rel)) continue;
        if (hole && (*hole)[size_t(std::lround(sy)) * size_t(W) + size_t(std::lround(sx))])
          continue;
        height[i] = field.sag[i] + float(glm::dot(rel, field.face_n[size_t(t)]));
        source[i] = glm::vec2(float(sx), float(sy));
      }
  });
}

}  // namespace

void resampleAtSource(const AtlasMaps& atlas, const Heights& heights, std::vector<glm::vec4>& map) {
  const int W = atlas.width, H = atlas.height;
  if (heights.source.size() != map.size()) return;
  const std::vector<glm::vec4> in = map;
  parallelRows(H, [&](int y0, int y1) {
    for (size_t i = size_t(y0) * size_t(W); i < size_t(y1) * size_t(W); ++i) {
      const glm::vec2 s = heights.source[i];
      if (s.x < 0.0f) continue;
      const int x0 = int(std::floor(s.x)), yy0 = int(std::floor(s.y));
      const float fx = s.x - float(x0), fy = s.y - float(yy0);
      const size_t j = size_t(yy0) * size_t(W) + size_t(x0);
      // The source's four texels hold surface (correctLaterally checked them).
      const glm::vec4 top = glm::mix(in[j], in[j + 1], fx);
      const glm::vec4 bottom = glm::mix(in[j + size_t(W)], in[j + size_t(W) + 1], fx);
      map[i] = glm::mix(top, bottom, fy);
    }
  });
}

void updateHeights(const HeightField& field, const AtlasMaps& atlas, const std::vector<float>& d,
                   double diagonal, Heights& out, const std::vector<uint8_t>* hole) {
  const int W = atlas.width, H = atlas.height;
  const size_t n = atlas.texels();
  const size_t nt = field.ring_margin.size();
  const std::vector<int32_t>& owner = field.owner;
  std::vector<float>& height = out.height;
  height.resize(n);
  std::vector<float> lo(nt, std::numeric_limits<float>::max());
  std::vector<float> hi(nt, -std::numeric_limits<float>::max());
  for (size_t i = 0; i < n; ++i) {
    const int32_t t = owner[i];
    if (t < 0 || atlas.tile_border[i] || (hole && (*hole)[i])) {
      height[i] = kNoSurface;
      continue;
    }
    height[i] = field.sag[i] - d[i] * field.cosb[i];
  }
  correctLaterally(field, atlas, d, hole, height, out.source);
  for (size_t i = 0; i < n; ++i) {
    const int32_t t = owner[i];
    if (t < 0 || height[i] == kNoSurface) continue;
    lo[size_t(t)] = std::min(lo[size_t(t)], -height[i]);
    hi[size_t(t)] = std::max(hi[size_t(t)], -height[i]);
  }
  out.max_face_depth = 0;
  for (size_t t = 0; t < nt; ++t) out.max_face_depth = std::max(out.max_face_depth, hi[t]);
  // The march's depth scale (its shortest linear step, its span) must not follow a handful of
  // texels far below the shell (a bake that ran through a thin part leaves spikes of up to the
  // whole model's depth: 17 texels of the corpus armadillo reach 2-75% of its diagonal, against
  // 0.27% for the 99th percentile), or every ray takes steps as long as the spikes are deep and
  // jumps over the surface everywhere. So: the deepest face after dropping the deepest 0.5% of
  // the faces; the march takes its shortest step from the entry face's own ring (relief_common),
  // capped by this scale.
  {
    std::vector<float> deepest;
    deepest.reserve(nt);
    for (size_t t = 0; t < nt; ++t)
      if (hi[t] > -std::numeric_limits<float>::max()) deepest.push_back(std::max(hi[t], 0.0f));
    out.march_depth = out.max_face_depth;
    if (!deepest.empty()) {
      const size_t k =
          std::min(deepest.size() - 1, size_t(std::ceil(0.995 * double(deepest.size()))));
      std::nth_element(deepest.begin(), deepest.begin() + long(k), deepest.end());
      out.march_depth = std::min(out.max_face_depth, deepest[k]);
    }
  }
  // Steepest slope of the height field per triangle (|dH| over the world distance between
  // linked texels, along u and v; a texel pair counts for both owners), then its maximum over
  // the ring and over the ring's rings: the march's safe step (relief_common.glsl) uses it.
  std::vector<float> slope(nt, 0.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      if (height[i] == kNoSurface) continue;
      for (int a = 0; a < 2; ++a) {
        if (!(atlas.links[i] & (a == 0 ? kLinkRight : kLinkDown))) continue;
        const size_t j = i + (a == 0 ? size_t(1) : size_t(W));
        if (height[j] == kNoSurface) continue;
        const float g =
            std::abs(height[i] - height[j]) /
            std::max(glm::length(atlas.base_position[i] - atlas.base_position[j]), 1e-12f);
        slope[size_t(owner[i])] = std::max(slope[size_t(owner[i])], g);
        slope[size_t(owner[j])] = std::max(slope[size_t(owner[j])], g);
      }
    }
  auto ringMax = [&](const std::vector<float>& v) {
    std::vector<float> r(nt, 0.0f);
    for (size_t t = 0; t < nt; ++t)
      for (uint32_t k = field.ring_offsets[t]; k < field.ring_offsets[t + 1]; ++k)
        r[t] = std::max(r[t], v[field.ring_tris[k]]);
    return r;
  };
  const std::vector<float> slope2 = ringMax(ringMax(slope));
  std::vector<float>& ranges = out.ranges;
  ranges.resize(4 * nt);
  for (size_t t = 0; t < nt; ++t) {
    float a = std::numeric_limits<float>::max(), b = -std::numeric_limits<float>::max();
    for (uint32_t k = field.ring_offsets[t]; k < field.ring_offsets[t + 1]; ++k) {
      a = std::min(a, lo[field.ring_tris[k]]);
      b = std::max(b, hi[field.ring_tris[k]]);
    }
    if (a > b) a = b = 0.0f;  // no texels anywhere near: an empty interval at the shell
    const float pad = 0.02f * (b - a) + float(1e-6 * diagonal);
    ranges[4 * t] = a - pad;
    ranges[4 * t + 1] = b + pad;
    ranges[4 * t + 2] = field.ring_margin[t];
    ranges[4 * t + 3] = kSlopeMargin * slope2[t];
  }
}

}  // namespace windworn::render_detail
