// Thin parts (thin_parts.h): the opposite texels by a uniform grid over the rest points; the
// pieces, connected components of the standing texels, by union-find with roots at each
// component's smallest texel index, so that the labels do not depend on the order of the unions.
#include "windworn/thin_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>

#include <glm/glm.hpp>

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

}  // namespace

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
  const PlanarImage& sd = model.surface_derivatives;
  if (sd.data.size() >= 6 * n)
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec3 su(sd.plane(0)[i], sd.plane(1)[i], sd.plane(2)[i]);
      const glm::dvec3 sv(sd.plane(3)[i], sd.plane(4)[i], sd.plane(5)[i]);
      area_[i] = float(glm::length(glm::cross(su, sv)));
    }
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

size_t SurfacePieces::peelStrands(std::vector<float>& through,
                                  const std::vector<uint32_t>& changed) const {
  const size_t n = valid_.size(), w = size_t(width_), h = size_t(height_);
  if (through.size() != n) return 0;
  auto standing = [&](size_t j) { return valid_[j] && through[j] == 0.0f; };
  // The distinct texels holding i, its 3x3 neighbourhood with gutters read across, into `out`.
  std::vector<uint32_t> out;
  auto neighbours = [&](size_t i) {
    out.clear();
    const size_t x = i % w, y = i / w;
    for (size_t ny = y > 0 ? y - 1 : 0; ny <= std::min(y + 1, h - 1); ++ny)
      for (size_t nx = x > 0 ? x - 1 : 0; nx <= std::min(x + 1, w - 1); ++nx) {
        const size_t j = ny * w + nx;
        if (j == i) continue;
        if (valid_[j])
          out.push_back(uint32_t(j));
        else if (gutter_tap_[j] != kNoOpposite && gutter_tap_[j] != i)
          out.push_back(gutter_tap_[j]);
      }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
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
