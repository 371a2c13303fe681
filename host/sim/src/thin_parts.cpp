// Thin parts (thin_parts.h): the opposite texels by a uniform grid over the rest points; the
// pieces, connected components of the standing texels, by union-find with roots at each
// component's smallest texel index, so that the labels do not depend on the order of the unions.
#include "windworn/thin_parts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <unordered_map>
#include <utility>

#include <glm/glm.hpp>

#include "windworn/uv_raster.h"

namespace windworn {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

uint32_t find(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

void unite(std::vector<uint32_t>& parent, uint32_t a, uint32_t b) {
  a = find(parent, a);
  b = find(parent, b);
  if (a < b)
    parent[b] = a;
  else if (b < a)
    parent[a] = b;
}

/// Replaces root labels (each texel's root, a root being its component's smallest index) by
/// dense ids 0, 1, ... in the order of the roots; kNone stays. Returns the number of ids.
size_t compact(std::vector<uint32_t>& label) {
  uint32_t next = 0;
  for (size_t i = 0; i < label.size(); ++i) {
    const uint32_t r = label[i];
    if (r == kNone) continue;
    label[i] = r == i ? next++ : label[r];  // the root (r <= i) was renamed already
  }
  return next;
}

glm::dvec3 load(const PlanarImage& m, size_t i) {
  return {m.plane(0)[i], m.plane(1)[i], m.plane(2)[i]};
}

/// How much shallower than its own triangle's crossing the interpolated shallowest crossings may
/// put a texel's (focalDepths): a triangle with a vertex on a sharp rim takes that rim's shallow
/// crossing over its face otherwise, and on a coarse base a flat face of a thick part is cut
/// open far from the rim (the corpus elk's body plate lost its windward face).
constexpr double kFocalCap = 2.0;

/// The smallest positive root of c0 - c1 d + c2 d^2 (c0 > 0), infinity where there is none:
/// the roots c0 / q and q / c2 with q = (c1 + sign(c1) sqrt(disc)) / 2, without cancellation.
double smallestPositiveRoot(double c0, double c1, double c2) {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  if (!(c0 > 0)) return kNever;
  const double disc = c1 * c1 - 4 * c0 * c2;
  if (disc < 0) return kNever;
  const double q = 0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
  double best = kNever;
  for (const double r : {q != 0 ? c0 / q : kNever, c2 != 0 ? q / c2 : kNever})
    if (r > 0 && std::isfinite(r)) best = std::min(best, r);
  return best;
}

/// focalDepths at texel i from the maps: the smallest positive root of
/// N_B . ((B_u - d N_u) x (B_v - d N_v)), a quadratic in d, with central differences over the
/// neighbours, gutters included (they hold the partner texels across seams, so the focal depth
/// next to a chart border is that of the surface across it); a neighbour with no direction
/// (outside every chart and gutter) is left out. Infinity where the rays never cross.
double focalDepth(const ModelBundle& model, size_t i) {
  const PlanarImage& b = model.base_position;
  const PlanarImage& nb = model.base_normal;
  const size_t w = size_t(model.width), n = w * size_t(model.height);
  auto has = [&](size_t j) { return j < n && glm::dot(load(nb, j), load(nb, j)) > 0.25; };
  auto diff = [&](const PlanarImage& m, size_t step, bool at_start, bool at_end) {
    const bool fwd = !at_end && has(i + step), bwd = !at_start && has(i - step);
    if (fwd && bwd) return 0.5 * (load(m, i + step) - load(m, i - step));
    if (fwd) return load(m, i + step) - load(m, i);
    if (bwd) return load(m, i) - load(m, i - step);
    return glm::dvec3(0.0);
  };
  const size_t x = i % w, y = i / w, rows = size_t(model.height);
  const glm::dvec3 bu = diff(b, 1, x == 0, x + 1 == w), bv = diff(b, w, y == 0, y + 1 == rows);
  const glm::dvec3 nu = diff(nb, 1, x == 0, x + 1 == w), nv = diff(nb, w, y == 0, y + 1 == rows);
  const glm::dvec3 nrm = load(nb, i);
  // c0 - c1 d + c2 d^2, c0 > 0 (the frame at the base is oriented along N_B).
  const double c0 = glm::dot(nrm, glm::cross(bu, bv));
  const double c1 = glm::dot(nrm, glm::cross(bu, nv) + glm::cross(nu, bv));
  const double c2 = glm::dot(nrm, glm::cross(nu, nv));
  return smallestPositiveRoot(c0, c1, c2);
}

/// The depth at which the base's rays cross within one triangle, at the point where the
/// interpolated vertex normal is `nb`: the roots of the quadratic of focalDepth with the
/// triangle's own derivatives (B affine, N_B the normalized interpolation of the vertex normals
/// nv). Any affine parameterization gives the same roots (the quadratic scales by its Jacobian's
/// determinant; a negative one flips every sign).
double triangleFocalDepth(const std::array<glm::dvec3, 3>& p, const std::array<glm::dvec3, 3>& nv,
                          const glm::dvec3& nb) {
  const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
  const glm::dvec3 dn1 = nv[1] - nv[0], dn2 = nv[2] - nv[0];
  const double len = glm::length(nb);
  if (!(len > 0)) return std::numeric_limits<double>::infinity();
  const glm::dvec3 nrm = nb / len;
  // d/db1 and d/db2 of N_B = nb / |nb|: the tangential part of the interpolated normal's
  // derivative, over its length.
  const glm::dvec3 nu = (dn1 - glm::dot(nrm, dn1) * nrm) / len;
  const glm::dvec3 nw = (dn2 - glm::dot(nrm, dn2) * nrm) / len;
  double c0 = glm::dot(nrm, glm::cross(e1, e2));
  double c1 = glm::dot(nrm, glm::cross(e1, nw) + glm::cross(nu, e2));
  double c2 = glm::dot(nrm, glm::cross(nu, nw));
  if (c0 < 0) c0 = -c0, c1 = -c1, c2 = -c2;
  return smallestPositiveRoot(c0, c1, c2);
}

}  // namespace

std::vector<double> focalDepths(const ModelBundle& model) {
  const int w = model.width, h = model.height;
  const size_t n = size_t(w) * size_t(h);
  std::vector<double> out(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<uint8_t> done(n, 0);
  const BaseMesh& mesh = model.base_mesh;
  auto vec = [](const std::array<float, 3>& a) { return glm::dvec3(a[0], a[1], a[2]); };
  if (mesh.normals.size() == mesh.positions.size()) {
    auto corners = [&](const std::array<uint32_t, 3>& f) {
      return std::make_pair(
          std::array<glm::dvec3, 3>{vec(mesh.positions[f[0]]), vec(mesh.positions[f[1]]),
                                    vec(mesh.positions[f[2]])},
          std::array<glm::dvec3, 3>{vec(mesh.normals[f[0]]), vec(mesh.normals[f[1]]),
                                    vec(mesh.normals[f[2]])});
    };
    std::vector<double> curvature(mesh.positions.size(), 0.0);
    for (const auto& f : mesh.position_indices) {
      const auto [p, nv] = corners(f);
      for (size_t k = 0; k < 3; ++k) {
        double& c = curvature[f[k]];
        c = std::max(c, 1.0 / triangleFocalDepth(p, nv, nv[k]));
      }
    }
    const double tolerance = 1e-5 * model.diagonal();
    for (size_t f = 0; f < mesh.position_indices.size(); ++f) {
      const auto& pi = mesh.position_indices[f];
      const auto& ti = mesh.uv_indices[f];
      const auto [p, nv] = corners(pi);
      double tx[3], ty[3];
      for (int k = 0; k < 3; ++k) {
        tx[k] = uvToTexel(mesh.uvs[ti[size_t(k)]][0], w);
        ty[k] = uvToTexel(mesh.uvs[ti[size_t(k)]][1], h);
      }
      rasterizeTriangle(tx, ty, w, h, [&](int x, int y, const std::array<double, 3>& b) {
        const size_t i = size_t(y) * size_t(w) + size_t(x);
        if (done[i] || !model.valid[i]) return;
        glm::dvec3 pb(0.0), nb(0.0);
        double c = 0;
        for (size_t k = 0; k < 3; ++k) {
          pb += b[k] * p[k];
          nb += b[k] * nv[k];
          c += b[k] * curvature[pi[k]];
        }
        // The maps must be this triangle's interpolation at the texel, else central differences.
        const double len = glm::length(nb);
        if (!(len > 0) || glm::length(pb - load(model.base_position, i)) > tolerance ||
            glm::dot(nb / len, load(model.base_normal, i)) < 1 - 1e-6)
          return;
        const double shallowest = c > 0 ? 1.0 / c : std::numeric_limits<double>::infinity();
        out[i] = std::max(shallowest, triangleFocalDepth(p, nv, nb) / kFocalCap);
        done[i] = 1;
      });
    }
  }
  for (size_t i = 0; i < n; ++i)
    if (model.valid[i] && !done[i]) out[i] = focalDepth(model, i);
  return out;
}

OppositeTexels findOppositeTexels(const ModelBundle& model) {
  const size_t n = size_t(model.width) * size_t(model.height);
  OppositeTexels out;
  out.texel.assign(n, kNoOpposite);
  out.facing.assign(n, 0.0f);
  if (model.thickness.data.size() != n || model.surface_derivatives.data.size() < 6 * n) return out;
  const PlanarImage& sd = model.surface_derivatives;
  std::vector<glm::dvec3> rest(n);
  std::vector<double> spacing(n, 0.0);
  std::vector<double> steps;
  for (size_t i = 0; i < n; ++i) {
    if (!model.valid[i]) continue;
    rest[i] = load(model.base_position, i) -
              double(model.displacement.data[i]) * load(model.base_normal, i);
    spacing[i] = 0.5 * (glm::length(glm::dvec3(sd.plane(0)[i], sd.plane(1)[i], sd.plane(2)[i])) +
                        glm::length(glm::dvec3(sd.plane(3)[i], sd.plane(4)[i], sd.plane(5)[i])));
    if (spacing[i] > 0 && std::isfinite(spacing[i])) steps.push_back(spacing[i]);
  }
  if (steps.empty()) return out;
  // Cells of 4 median spacings; a query looks at the 27 around its point, so a match within
  // the cell size is never missed.
  std::nth_element(steps.begin(), steps.begin() + ptrdiff_t(steps.size() / 2), steps.end());
  const double cell = 4.0 * steps[steps.size() / 2];
  auto coord = [&](double v) { return int64_t(std::floor(v / cell)); };
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x & 0x1fffff) << 42) | (uint64_t(y & 0x1fffff) << 21) | uint64_t(z & 0x1fffff);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  for (size_t i = 0; i < n; ++i)
    if (model.valid[i])
      grid[key(coord(rest[i].x), coord(rest[i].y), coord(rest[i].z))].push_back(uint32_t(i));
  for (size_t i = 0; i < n; ++i) {
    const float t = model.thickness.data[i];
    if (!model.valid[i] || !(t > 0) || t == kUnknownThickness) continue;
    const glm::dvec3 ni = load(model.base_normal, i);
    const glm::dvec3 exit = rest[i] - double(t) * ni;
    const int64_t cx = coord(exit.x), cy = coord(exit.y), cz = coord(exit.z);
    uint32_t best = kNoOpposite;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (uint32_t j : it->second) {
            const glm::dvec3 d = rest[j] - exit;
            const double d2 = glm::dot(d, d);
            if (d2 < best_d2 || (d2 == best_d2 && j < best)) best = j, best_d2 = d2;
          }
        }
    if (best == kNoOpposite) continue;
    const double reach = std::min(cell, 2.0 * (spacing[i] + spacing[best]));
    const double facing = -glm::dot(ni, load(model.base_normal, best));
    if (best_d2 > reach * reach || facing < 0.5) continue;
    out.texel[i] = best;
    out.facing[i] = float(facing);
    ++out.paired;
  }
  indexOpposites(out);
  return out;
}

void indexOpposites(OppositeTexels& o) {
  const size_t n = o.texel.size();
  o.from_offsets.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i)
    if (o.texel[i] != kNoOpposite) ++o.from_offsets[o.texel[i] + 1];
  for (size_t j = 0; j < n; ++j) o.from_offsets[j + 1] += o.from_offsets[j];
  o.from.resize(o.from_offsets[n]);
  std::vector<uint32_t> cursor(o.from_offsets.begin(), o.from_offsets.end() - 1);
  for (size_t i = 0; i < n; ++i)
    if (o.texel[i] != kNoOpposite) o.from[cursor[o.texel[i]]++] = uint32_t(i);
}

void thinPartClamp(const ThinPartLimits& limits, const OppositeTexels& opposite,
                   const std::vector<float>& offset, std::vector<float>& clamp) {
  const size_t n = limits.thickness.size();
  clamp.resize(n);
  const bool paired = opposite.texel.size() == n && offset.size() == n;
  for (size_t i = 0; i < n; ++i) {
    const float t = limits.thickness[i], cut = limits.cut[i];
    const uint32_t j = paired ? opposite.texel[i] : kNoOpposite;
    if (j == kNoOpposite || t == kUnknownThickness) {
      clamp[i] = std::min(t, cut);
      continue;
    }
    const double met = 2.0 * ((1.0 - kWallBreak) * double(t) -
                              double(opposite.facing[i]) * std::max(offset[j], 0.0f));
    clamp[i] = float(std::max(std::min(met, double(cut)), 0.0));
  }
}

size_t closeMetWalls(const ThinPartLimits& limits, const OppositeTexels& opposite,
                     const std::vector<float>& clamp, const std::vector<float>& before,
                     std::vector<float>& through) {
  const size_t n = through.size();
  if (opposite.texel.size() != n || before.size() != n || clamp.size() != n) return 0;
  std::vector<uint32_t> far;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t j = opposite.texel[i];
    if (j == kNoOpposite || through[i] != kThroughEroded || before[i] != 0.0f ||
        !(clamp[i] < limits.cut[i]))
      continue;
    far.push_back(j);
    if (opposite.from_offsets.size() == n + 1)
      for (uint32_t k = opposite.from_offsets[i]; k < opposite.from_offsets[i + 1]; ++k)
        far.push_back(opposite.from[k]);
  }
  size_t marked = 0;
  for (uint32_t j : far)
    if (through[j] == 0.0f) {
      through[j] = kThroughEroded;
      ++marked;
    }
  return marked;
}

SurfacePieces::SurfacePieces(const ModelBundle& model)
    : width_(model.width), height_(model.height), valid_(model.valid) {
  const size_t n = valid_.size(), w = size_t(width_), h = size_t(height_);
  std::vector<int32_t> seam_of(n, -1);  // per texel: its seam-table entry if it is a gutter
  for (size_t s = 0; s < model.seams.size(); ++s)
    if (model.seams[s].dst < n) seam_of[model.seams[s].dst] = int32_t(s);
  for (size_t y = 0; y < h; ++y)
    for (size_t x = 0; x < w; ++x) {
      const size_t i = y * w + x;
      if (!valid_[i]) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int64_t nx = int64_t(x) + dx, ny = int64_t(y) + dy;
          if (nx < 0 || ny < 0 || nx >= int64_t(w) || ny >= int64_t(h)) continue;
          const size_t j = size_t(ny) * w + size_t(nx);
          if (valid_[j] || seam_of[j] < 0) continue;
          const SeamEntry& e = model.seams[size_t(seam_of[j])];
          for (int k = 0; k < 4; ++k)
            if (e.weight[k] > 0.0f && e.src[k] < n && valid_[e.src[k]])
              seam_edges_.emplace_back(uint32_t(i), e.src[k]);
        }
    }
  gutter_tap_.assign(n, kNoOpposite);
  for (size_t j = 0; j < n; ++j) {
    if (seam_of[j] < 0) continue;
    const SeamEntry& e = model.seams[size_t(seam_of[j])];
    float best = 0.0f;
    for (int k = 0; k < 4; ++k)
      if (e.weight[k] > best && e.src[k] < n && valid_[e.src[k]]) {
        best = e.weight[k];
        gutter_tap_[j] = e.src[k];
      }
  }
  area_.assign(n, 0.0f);
  spacing_.assign(n, 0.0f);
  rest_.assign(n, glm::vec3(0.0f));
  const PlanarImage& sd = model.surface_derivatives;
  if (sd.data.size() >= 6 * n)
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec3 su(sd.plane(0)[i], sd.plane(1)[i], sd.plane(2)[i]);
      const glm::dvec3 sv(sd.plane(3)[i], sd.plane(4)[i], sd.plane(5)[i]);
      area_[i] = float(glm::length(glm::cross(su, sv)));
      spacing_[i] = float(0.5 * (glm::length(su) + glm::length(sv)));
    }
  has_rest_ = model.base_position.data.size() == 3 * n && model.base_normal.data.size() == 3 * n &&
              model.displacement.data.size() == n && sd.data.size() >= 6 * n;
  if (has_rest_)
    for (size_t i = 0; i < n; ++i)
      if (valid_[i])
        rest_[i] = glm::vec3(load(model.base_position, i) -
                             double(model.displacement.data[i]) * load(model.base_normal, i));
  model_label_ = label(nullptr);
  model_pieces_ = compact(model_label_);
}

std::vector<uint32_t> SurfacePieces::label(const float* through) const {
  const size_t n = valid_.size(), w = size_t(width_), h = size_t(height_);
  auto standing = [&](size_t i) { return valid_[i] && (!through || through[i] == 0.0f); };
  std::vector<uint32_t> parent(n, kNone);
  for (size_t i = 0; i < n; ++i)
    if (standing(i)) parent[i] = uint32_t(i);
  auto link = [&](size_t i, size_t j) {
    if (standing(j)) unite(parent, uint32_t(i), uint32_t(j));
  };
  // Each edge of the 3x3 neighbourhoods once, from its upper-left end: right, and the three
  // below.
  for (size_t y = 0; y < h; ++y)
    for (size_t x = 0; x < w; ++x) {
      const size_t i = y * w + x;
      if (!standing(i)) continue;
      if (x + 1 < w) link(i, i + 1);
      if (y + 1 < h) {
        if (x > 0) link(i, i + w - 1);
        link(i, i + w);
        if (x + 1 < w) link(i, i + w + 1);
      }
    }
  for (const auto& [i, j] : seam_edges_)
    if (standing(i)) link(i, j);
  for (size_t i = 0; i < n; ++i)
    if (parent[i] != kNone) parent[i] = find(parent, uint32_t(i));
  return parent;
}

void SurfacePieces::neighbours(size_t i, std::vector<uint32_t>& out) const {
  out.clear();
  anyNeighbour(i, [&](uint32_t j) {
    out.push_back(j);
    return false;
  });
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

size_t SurfacePieces::peelStrands(std::vector<float>& through,
                                  const std::vector<uint32_t>& changed) const {
  const size_t n = valid_.size();
  if (through.size() != n) return 0;
  auto standing = [&](size_t j) { return valid_[j] && through[j] == 0.0f; };
  // The distinct texels holding i, its 3x3 neighbourhood with gutters read across.
  std::vector<uint32_t> out;
  auto neighbours = [&](size_t i) { this->neighbours(i, out); };
  std::vector<uint32_t> queue;
  std::vector<uint8_t> queued(n, 0);
  auto enqueue = [&](uint32_t j) {
    if (standing(j) && !queued[j]) queued[j] = 1, queue.push_back(j);
  };
  for (uint32_t c : changed) {
    if (c >= n || !valid_[c]) continue;
    neighbours(c);
    for (uint32_t j : out) enqueue(j);
  }
  size_t peeled = 0;
  while (!queue.empty()) {
    const uint32_t i = queue.back();
    queue.pop_back();
    queued[i] = 0;
    if (!standing(i)) continue;
    neighbours(i);
    int hold = 0;
    for (uint32_t j : out) hold += standing(j);
    if (hold > kStrandHold) continue;
    through[i] = kThroughDetached;
    ++peeled;
    const std::vector<uint32_t> around = out;
    for (uint32_t j : around) enqueue(j);
  }
  return peeled;
}

size_t SurfacePieces::openStrips(std::vector<float>& through, double width) const {
  const size_t n = valid_.size();
  if (through.size() != n || !(width > 0) || !has_rest_) return 0;
  const double r = 0.5 * width;
  auto standing = [&](size_t j) { return valid_[j] && through[j] == 0.0f; };
  auto length = [&](uint32_t a, uint32_t b) { return double(glm::length(rest_[a] - rest_[b])); };
  using Entry = std::pair<double, uint32_t>;  // (distance, texel), nearest first
  std::vector<Entry> heap;
  auto push = [&](double d, uint32_t j) {
    heap.emplace_back(d, j);
    std::push_heap(heap.begin(), heap.end(), std::greater<>());
  };
  std::vector<uint32_t> out;
  // Shortest rest-surface paths over standing texels from the sources in `heap`, into `dist`,
  // as far as reach(j) for each texel j.
  auto spread = [&](std::vector<double>& dist, auto&& reach) {
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<>());
      const auto [d, i] = heap.back();
      heap.pop_back();
      if (d > dist[i]) continue;
      neighbours(i, out);
      for (const uint32_t j : out) {
        if (!standing(j)) continue;
        const double nd = d + length(i, j);
        if (nd < dist[j] && nd <= reach(j)) {
          dist[j] = nd;
          push(nd, j);
        }
      }
    }
  };
  constexpr double kFar = std::numeric_limits<double>::infinity();
  // The texels that `source` admits with a neighbour that `other` admits, at distance 0.
  auto seed = [&](std::vector<double>& dist, auto&& source, auto&& other) {
    for (size_t i = 0; i < n; ++i)
      if (source(i) && anyNeighbour(i, other)) {
        dist[i] = 0;
        push(0.0, uint32_t(i));
      }
  };
  // Distance from the marked texels (their centres) to the standing ones near them.
  std::vector<double> hole(n, kFar);
  seed(
      hole, [&](size_t i) { return valid_[i] && through[i] != 0.0f; }, standing);
  if (heap.empty()) return 0;
  auto centre = [&](size_t j) { return r + 0.5 * double(spacing_[j]); };
  spread(hole, centre);
  // The core: standing texels a disc of radius r fits around (their cells' edges at least r
  // from the marked cells'); the band: the standing texels nearer.
  auto band = [&](size_t j) { return standing(j) && hole[j] < centre(j); };
  std::vector<double> core(n, kFar);
  seed(
      core, [&](size_t i) { return standing(i) && !band(i); }, band);
  // The discs' centres sit on texel centres, up to a spacing off the continuous opening's: the
  // reach is r plus the spacing, so that a straight edge stays where it is.
  spread(core, [&](size_t j) { return band(j) ? r + double(spacing_[j]) : -1.0; });
  size_t marked = 0;
  for (size_t i = 0; i < n; ++i)
    if (band(i) && core[i] == kFar) {
      through[i] = kThroughDetached;
      ++marked;
    }
  return marked;
}

size_t SurfacePieces::dropDetached(std::vector<float>& through) const {
  const size_t n = valid_.size();
  if (through.size() != n) return 0;
  std::vector<uint32_t> piece = label(through.data());
  const size_t pieces = compact(piece);
  std::vector<double> area(pieces, 0.0);
  std::vector<uint32_t> owner(pieces, kNone);  // the model piece of each standing piece
  for (size_t i = 0; i < n; ++i) {
    if (piece[i] == kNone) continue;
    area[piece[i]] += double(area_[i]);
    owner[piece[i]] = model_label_[i];
  }
  // The largest standing piece of each model piece stays; ids ascend with first texels, so the
  // strict comparison keeps the first of equal pieces.
  std::vector<uint32_t> keep(model_pieces_, kNone);
  for (uint32_t p = 0; p < pieces; ++p) {
    uint32_t& k = keep[owner[p]];
    if (k == kNone || area[p] > area[k]) k = p;
  }
  size_t dropped = 0;
  for (size_t i = 0; i < n; ++i)
    if (piece[i] != kNone && keep[owner[piece[i]]] != piece[i]) {
      through[i] = kThroughDetached;
      ++dropped;
    }
  return dropped;
}

}  // namespace windworn
