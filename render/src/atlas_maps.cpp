// The atlas maps and links of a model (see atlas_maps.h).
#include "atlas_maps.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn::render_detail {

void validateModel(const ModelBundle& m) {
  const int W = m.width, H = m.height;
  const size_t n = size_t(W) * size_t(H);
  auto need = [&](const PlanarImage& img, int channels, const char* name) {
    if (img.width != W || img.height != H || img.channels != channels ||
        img.data.size() != n * size_t(channels))
      throw InputError("model", fmt::format("{} map is {}x{}x{}, expected {}x{}x{}", name,
                                            img.width, img.height, img.channels, W, H, channels));
  };
  if (W < 2 || H < 2) throw InputError("model", "atlas smaller than 2x2");
  need(m.base_position, 3, "base_position");
  need(m.base_normal, 3, "base_normal");
  need(m.displacement, 1, "displacement");
  if (m.material.size() != n || m.valid.size() != n)
    throw InputError("model", "material or valid mask does not match the atlas size");
  const BaseMesh& mesh = m.base_mesh;
  if (mesh.position_indices.empty() || mesh.uv_indices.size() != mesh.position_indices.size())
    throw InputError("model", "base mesh has no triangles or mismatched uv indices");
  for (size_t t = 0; t < mesh.position_indices.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (mesh.position_indices[t][size_t(k)] >= mesh.positions.size() ||
          mesh.uv_indices[t][size_t(k)] >= mesh.uvs.size())
        throw InputError("model",
                         fmt::format("base mesh triangle {} has an index out of range", t));
}

namespace {

void buildLinks(AtlasMaps& a) {
  const int W = a.width, H = a.height;
  const size_t n = a.texels();
  a.links.assign(n, 0);
  auto pos = [&](size_t i) { return glm::dvec3(a.base_position[i]); };
  auto dist = [&](size_t i, size_t j) { return glm::length(pos(i) - pos(j)); };
  // Global spacing (median over valid neighbour pairs), the fallback where a pair has no
  // neighbours of its own to compare with.
  std::vector<double> sample;
  for (size_t i = 0; i + 1 < n; i += 7)
    if (a.valid[i] && a.valid[i + 1] && (i + 1) % size_t(W) != 0) sample.push_back(dist(i, i + 1));
  double median = 0;
  if (!sample.empty()) {
    std::nth_element(sample.begin(), sample.begin() + long(sample.size() / 2), sample.end());
    median = sample[sample.size() / 2];
  }
  const std::vector<uint8_t>& has_data = a.has_data;
  // p and q = p + step are linked when both have data and their distance is not a jump against
  // the spacing on either side (p - step, q + step).
  auto linked = [&](int x, int y, int dx, int dy) {
    const int qx = x + dx, qy = y + dy;
    if (qx >= W || qy >= H) return false;
    const size_t p = size_t(y) * W + x, q = size_t(qy) * W + qx;
    if (!has_data[p] || !has_data[q]) return false;
    const double d = dist(p, q);
    double local = 0;
    int count = 0;
    if (x - dx >= 0 && y - dy >= 0 && has_data[p - (q - p)]) {
      local = std::max(local, dist(p, p - (q - p)));
      ++count;
    }
    if (qx + dx < W && qy + dy < H && has_data[q + (q - p)]) {
      local = std::max(local, dist(q, q + (q - p)));
      ++count;
    }
    const double reference = count ? local : median;
    return d <= 2.5 * reference + 1e-12;
  };
  a.tile_border.assign(n, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      const bool right = x + 1 < W && has_data[p] && has_data[p + 1];
      const bool down = y + 1 < H && has_data[p] && has_data[p + size_t(W)];
      if (right && !linked(x, y, 1, 0)) a.tile_border[p] = a.tile_border[p + 1] = 1;
      if (down && !linked(x, y, 0, 1)) a.tile_border[p] = a.tile_border[p + size_t(W)] = 1;
      if (linked(x, y, 1, 0)) {
        a.links[p] |= kLinkRight;
        a.links[p + 1] |= kLinkLeft;
      }
      if (linked(x, y, 0, 1)) {
        a.links[p] |= kLinkDown;
        a.links[p + size_t(W)] |= kLinkUp;
      }
    }
}

}  // namespace

AtlasMaps analyseAtlas(const ModelBundle& m) {
  AtlasMaps a;
  a.width = m.width;
  a.height = m.height;
  const size_t n = a.texels();
  a.has_data.assign(m.valid.begin(), m.valid.end());
  a.valid.assign(m.valid.begin(), m.valid.end());
  a.d0.assign(m.displacement.data.begin(), m.displacement.data.end());
  for (const SeamEntry& e : m.seams)
    if (e.dst < n) a.has_data[e.dst] = 1;
  a.base_position.resize(n);
  a.base_normal.resize(n);
  for (size_t i = 0; i < n; ++i) {
    a.base_position[i] = glm::vec3(m.base_position.plane(0)[i], m.base_position.plane(1)[i],
                                   m.base_position.plane(2)[i]);
    a.base_normal[i] = a.has_data[i]
                           ? glm::vec3(m.base_normal.plane(0)[i], m.base_normal.plane(1)[i],
                                       m.base_normal.plane(2)[i])
                           : glm::vec3(0.0f);
  }
  a.material = m.material;
  for (const SeamEntry& e : m.seams) {
    bool ok = e.dst < n;
    for (int k = 0; k < 4; ++k) ok = ok && e.src[k] < n;
    if (ok) a.seams.push_back(e);
  }
  buildLinks(a);
  return a;
}

ModelBox modelBounds(const ModelBundle& m) {
  const Bounds box = m.bbox.empty() ? parseBounds(m.manifest, "model") : m.bbox;
  ModelBox b;
  for (int k = 0; k < 3; ++k) {
    b.min[k] = box.min[size_t(k)];
    b.max[k] = box.max[size_t(k)];
  }
  b.diagonal = std::max(box.diagonal(), 1e-9);
  return b;
}

std::vector<uint32_t> texelMeshIndices(const AtlasMaps& atlas) {
  const int W = atlas.width, H = atlas.height;
  const std::vector<uint8_t>& l = atlas.links;
  std::vector<uint32_t> idx;
  for (int y = 0; y + 1 < H; ++y)
    for (int x = 0; x + 1 < W; ++x) {
      const uint32_t a = uint32_t(y * W + x), b = a + 1, c = a + uint32_t(W), d = c + 1;
      if (!(l[a] & kLinkRight) || !(l[a] & kLinkDown) || !(l[b] & kLinkDown) ||
          !(l[c] & kLinkRight))
        continue;
      idx.insert(idx.end(), {a, b, d, a, d, c});
    }
  return idx;
}

}  // namespace windworn::render_detail
