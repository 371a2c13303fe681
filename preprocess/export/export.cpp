// Surface export (export.h): texel-density tessellation of the base mesh, displaced by the
// bundle's maps, welded across seams by construction; PLY and OBJ writers.
#include "windworn/export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <unordered_map>

#include <fmt/format.h>

#include "common/file_names.h"
#include "common/vec.h"
#include "windworn/error.h"
#include "windworn/uv_raster.h"

namespace windworn {
namespace {

/// Charts of the base mesh: faces connected through edges whose two ends have the same uv on
/// both sides (a seam edge has different uvs). Returns the chart id of every face.
std::vector<uint32_t> baseCharts(const BaseMesh& bm, const std::vector<uint32_t>& pos_id) {
  const size_t nf = bm.position_indices.size();
  std::vector<uint32_t> parent(nf);
  for (uint32_t f = 0; f < nf; ++f) parent[f] = f;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  struct Use {
    uint64_t key;
    uint32_t face;
    std::array<float, 2> uv_lo, uv_hi;  // uvs at the edge's lower and higher position id
  };
  std::vector<Use> uses;
  uses.reserve(3 * nf);
  for (uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = pos_id[bm.position_indices[f][size_t(k)]];
      const uint32_t b = pos_id[bm.position_indices[f][size_t((k + 1) % 3)]];
      const auto& ua = bm.uvs[bm.uv_indices[f][size_t(k)]];
      const auto& ub = bm.uvs[bm.uv_indices[f][size_t((k + 1) % 3)]];
      Use u{(uint64_t(std::min(a, b)) << 32) | std::max(a, b), f, a < b ? ua : ub, a < b ? ub : ua};
      uses.push_back(u);
    }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) { return x.key < y.key; });
  for (auto first = uses.begin(); first != uses.end();) {
    const auto last =
        std::find_if(first, uses.end(), [&](const Use& u) { return u.key != first->key; });
    for (auto it = first + 1; it < last; ++it)
      if (it->uv_lo == first->uv_lo && it->uv_hi == first->uv_hi)
        parent[find(it->face)] = find(first->face);
    first = last;
  }
  std::vector<uint32_t> chart(nf);
  for (uint32_t f = 0; f < nf; ++f) chart[f] = find(f);
  return chart;
}

/// The surface at texel centres, the chart owning each texel, and a bilinear lookup between
/// texel centres restricted to one chart's texels.
class SurfaceField {
 public:
  SurfaceField(const ModelBundle& m, const PlanarImage& d, const std::vector<uint32_t>& face_chart)
      : W_(m.width), H_(m.height) {
    const size_t n = size_t(W_) * H_;
    P_.assign(n, glm::dvec3{0, 0, 0});
    N_.assign(n, glm::dvec3{0, 0, 0});
    d_.assign(n, 0.0);
    avail_.assign(n, 0);
    material_ = &m.material;
    for (size_t i = 0; i < n; ++i) {
      if (!m.valid[i]) continue;
      const float dd = d.plane(0)[i];
      for (int k = 0; k < 3; ++k) {
        N_[i][size_t(k)] = double(m.base_normal.plane(k)[i]);
        P_[i][size_t(k)] =
            double(m.base_position.plane(k)[i]) - double(dd) * double(m.base_normal.plane(k)[i]);
      }
      d_[i] = double(dd);
      avail_[i] = 1;
    }
    // Gutter texels hold their own base point (unfolded across the seam) and the displacement
    // the gutter refresh copied from the partner: the surface the simulation sees there.
    for (const SeamEntry& s : m.seams) {
      if (s.dst >= n || m.valid[s.dst]) continue;
      const float dd = d.plane(0)[s.dst];
      for (int k = 0; k < 3; ++k) {
        N_[s.dst][size_t(k)] = double(m.base_normal.plane(k)[s.dst]);
        P_[s.dst][size_t(k)] = double(m.base_position.plane(k)[s.dst]) -
                               double(dd) * double(m.base_normal.plane(k)[s.dst]);
      }
      d_[s.dst] = double(dd);
      avail_[s.dst] = 2;
    }
    // Chart of each valid texel: the base triangle (in uv) its centre lies in.
    chart_.assign(n, kNone);
    const BaseMesh& bm = m.base_mesh;
    for (size_t f = 0; f < bm.uv_indices.size(); ++f) {
      double x[3], y[3];
      for (int k = 0; k < 3; ++k) {
        const auto& t = bm.uvs[bm.uv_indices[f][size_t(k)]];
        x[k] = uvToTexel(t[0], W_);
        y[k] = uvToTexel(t[1], H_);
      }
      rasterizeTriangle(x, y, W_, H_, [&](int xx, int yy, const std::array<double, 3>&) {
        const size_t i = size_t(yy) * W_ + xx;
        if (avail_[i] == 1 && chart_[i] == kNone) chart_[i] = face_chart[f];
      });
    }
    // Gutter texels (and valid texels no triangle claimed) take the chart of the nearest
    // labelled texel: breadth-first through available texels.
    std::vector<size_t> frontier, next;
    for (size_t i = 0; i < n; ++i)
      if (chart_[i] != kNone) frontier.push_back(i);
    for (int ring = 0; ring < 64 && !frontier.empty(); ++ring) {
      next.clear();
      for (const size_t i : frontier) {
        const int x = int(i % size_t(W_)), y = int(i / size_t(W_));
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W_ || ny[k] >= H_) continue;
          const size_t j = size_t(ny[k]) * W_ + nx[k];
          if (!avail_[j] || chart_[j] != kNone) continue;
          chart_[j] = chart_[i];
          next.push_back(j);
        }
      }
      frontier.swap(next);
    }
  }

  /// Bilinear interpolation of P at atlas uv over the available taps of `chart` (renormalized),
  /// else the nearest available texel of that chart; false when none. With holes (setHoles),
  /// where the taps mix standing and eroded-through texels, the interpolated point moves along
  /// the taps' interpolated base normal to the standing taps' depth: the same base point, so
  /// the rim keeps its place, on the texels that stand.
  bool sample(double u, double v, uint32_t chart, glm::dvec3& out) const {
    const double x = u * W_ - 0.5, y = v * H_ - 0.5;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    glm::dvec3 p{0, 0, 0}, nb{0, 0, 0};
    double w = 0, w_max = -1, depth = 0, standing_w = 0, standing_depth = 0;
    bool mixed = false;
    glm::dvec3 tap[4];
    int taps = 0;
    size_t heaviest = 0;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const int xx = x0 + dx, yy = y0 + dy;
        if (xx < 0 || yy < 0 || xx >= W_ || yy >= H_) continue;
        const size_t i = size_t(yy) * W_ + xx;
        const double wt = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
        if (!avail_[i] || chart_[i] != chart || wt <= 0) continue;
        p = p + (wt * P_[i]);
        w += wt;
        tap[taps++] = P_[i];
        if (wt > w_max) w_max = wt, heaviest = i;
        if (!holes_) continue;
        nb = nb + wt * N_[i];
        depth += wt * d_[i];
        if (avail_[i] == 1 && holes_[i] > 0.5f) {
          mixed = true;
        } else {
          standing_w += wt;
          standing_depth += wt * d_[i];
        }
      }
    if (w > 1e-9) {
      // Across a discontinuity of the height field (neighbouring rays hit different layers,
      // e.g. in a slit the shell bridges) interpolation would float in the air: take the
      // heaviest tap, a point of the surface.
      double spread = 0;
      for (int a = 0; a < taps; ++a)
        for (int b = a + 1; b < taps; ++b) spread = std::max(spread, glm::length(tap[a] - tap[b]));
      if (spread > jump_) {
        out = P_[heaviest];
        return true;
      }
      out = (1.0 / w) * p;
      if (mixed && standing_w > 1e-9) {
        const double delta = depth / w - standing_depth / standing_w;
        if (std::abs(delta) > 1e-12 * (1.0 + std::abs(depth / w)))  // else the depths agree
          out = out + delta * ((1.0 / w) * nb);
      }
      return true;
    }
    const size_t i = nearest(x, y, chart, false);
    if (i == SIZE_MAX) return false;
    out = P_[i];
    return true;
  }

  /// With holes: the eroded-through map (valid texels above 0.5), left out of the depth where
  /// standing taps remain.
  void setHoles(const float* holes) { holes_ = holes; }

  /// Taps farther apart than this (model units) are a discontinuity, not a surface to
  /// interpolate.
  void setJump(double jump) { jump_ = jump; }

  uint8_t material(double u, double v, uint32_t chart) const {
    const size_t i = nearestValid(u, v, chart);
    return i == SIZE_MAX || material_->empty() ? 0 : (*material_)[i];
  }

  /// The valid texel of `chart` nearest to atlas uv (SIZE_MAX when none is near).
  size_t nearestValid(double u, double v, uint32_t chart) const {
    return nearest(u * W_ - 0.5, v * H_ - 0.5, chart, true);
  }

 private:
  static constexpr uint32_t kNone = UINT32_MAX;

  size_t nearest(double x, double y, uint32_t chart, bool valid_only) const {
    const int cx = int(std::lround(x)), cy = int(std::lround(y));
    double best = 1e300;
    size_t best_i = SIZE_MAX;
    for (int r = 0; r <= 32; ++r) {
      for (int yy = cy - r; yy <= cy + r; ++yy)
        for (int xx = cx - r; xx <= cx + r; ++xx) {
          if (std::max(std::abs(xx - cx), std::abs(yy - cy)) != r) continue;
          if (xx < 0 || yy < 0 || xx >= W_ || yy >= H_) continue;
          const size_t i = size_t(yy) * W_ + xx;
          if (!avail_[i] || chart_[i] != chart || (valid_only && avail_[i] != 1)) continue;
          const double d = (xx - x) * (xx - x) + (yy - y) * (yy - y);
          if (d < best) {
            best = d;
            best_i = i;
          }
        }
      if (best_i != SIZE_MAX && r >= 2) break;
    }
    return best_i;
  }

  int W_, H_;
  std::vector<glm::dvec3> P_, N_;
  std::vector<double> d_;
  std::vector<uint8_t> avail_;   // 0 none, 1 valid, 2 gutter (from the seam table)
  std::vector<uint32_t> chart_;  // owning chart of available texels
  const std::vector<uint8_t>* material_;
  const float* holes_ = nullptr;  // setHoles
  double jump_ = 1e300;
};

void appendRaw(std::string& s, const void* p, size_t n) {
  s.append(static_cast<const char*>(p), n);
}

/// Vertex components of `faces` (those with keep[f], or all when `keep` is null) by union-find:
/// per face, its component's smallest vertex index.
std::vector<uint32_t> faceComponents(const std::vector<std::array<uint32_t, 3>>& faces,
                                     size_t vertices, const std::vector<uint8_t>* keep) {
  std::vector<uint32_t> parent(vertices);
  for (size_t v = 0; v < vertices; ++v) parent[v] = uint32_t(v);
  auto find = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t f = 0; f < faces.size(); ++f) {
    if (keep && !(*keep)[f]) continue;
    for (int k = 1; k < 3; ++k) {
      const uint32_t a = find(faces[f][0]), b = find(faces[f][size_t(k)]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<uint32_t> component(faces.size());
  for (size_t f = 0; f < faces.size(); ++f) component[f] = find(faces[f][0]);
  return component;
}

/// With holes: the kept faces no longer joined to the largest kept part (by face count) of their
/// piece of the whole surface are dropped too, as the simulation drops what holes cut off
/// (docs/simulation.md, "Thin parts"): faces over texels the atlas holds only diagonally or
/// across a seam, which would float as specks. A separate object of the model keeps its largest
/// part.
void dropCutOff(const std::vector<std::array<uint32_t, 3>>& faces, size_t vertices,
                std::vector<uint8_t>& drop) {
  std::vector<uint8_t> keep(faces.size());
  for (size_t f = 0; f < faces.size(); ++f) keep[f] = !drop[f];
  const std::vector<uint32_t> whole = faceComponents(faces, vertices, nullptr);
  const std::vector<uint32_t> part = faceComponents(faces, vertices, &keep);
  std::vector<uint32_t> size(vertices, 0), best(vertices, UINT32_MAX);
  for (size_t f = 0; f < faces.size(); ++f)
    if (keep[f]) ++size[part[f]];
  for (size_t f = 0; f < faces.size(); ++f) {
    if (!keep[f]) continue;
    uint32_t& b = best[whole[f]];
    if (b == UINT32_MAX || size[part[f]] > size[b] || (size[part[f]] == size[b] && part[f] < b))
      b = part[f];
  }
  for (size_t f = 0; f < faces.size(); ++f)
    if (keep[f] && part[f] != best[whole[f]]) drop[f] = 1;
}

/// Drops the faces marked in `drop`, keeping the order of the others, then the vertices no face
/// uses (the others keep their order).
void dropFaces(SurfaceMesh& out, const std::vector<uint8_t>& drop) {
  size_t kept = 0;
  for (size_t f = 0; f < out.faces.size(); ++f)
    if (!drop[f]) {
      out.faces[kept] = out.faces[f];
      out.face_material[kept] = out.face_material[f];
      ++kept;
    }
  out.faces.resize(kept);
  out.face_material.resize(kept);
  std::vector<uint32_t> renumber(out.positions.size(), UINT32_MAX);
  for (const auto& t : out.faces)
    for (uint32_t v : t) renumber[v] = 0;
  uint32_t used = 0;
  for (uint32_t v = 0; v < renumber.size(); ++v)
    if (renumber[v] == 0) {
      renumber[v] = used;
      out.positions[used++] = out.positions[v];
    }
  out.positions.resize(used);
  for (auto& t : out.faces)
    for (uint32_t& v : t) v = renumber[v];
}

}  // namespace

SurfaceMesh displacedSurface(const ModelBundle& model, const PlanarImage* displacement,
                             const ExportOptions& options, const PlanarImage* eroded_through) {
  const PlanarImage& d = displacement ? *displacement : model.displacement;
  const int W = model.width, H = model.height;
  if (W <= 0 || H <= 0 || d.width != W || d.height != H || d.channels < 1)
    throw InputError("", fmt::format("displacement map {}x{} does not match the atlas {}x{}",
                                     d.width, d.height, W, H));
  if (eroded_through &&
      (eroded_through->width != W || eroded_through->height != H || eroded_through->channels < 1))
    throw InputError("", fmt::format("eroded-through map {}x{} does not match the atlas {}x{}",
                                     eroded_through->width, eroded_through->height, W, H));
  // Holes only where a valid texel is marked: without one the surface is the unmasked one.
  const float* holes = nullptr;
  if (eroded_through)
    for (size_t i = 0; i < model.valid.size() && !holes; ++i)
      if (model.valid[i] && eroded_through->plane(0)[i] > 0.5f) holes = eroded_through->plane(0);
  if (!(options.density > 0 && options.density <= 4))
    throw InputError("", fmt::format("export density {} outside (0, 4]", options.density));
  const BaseMesh& bm = model.base_mesh;
  WINDWORN_CHECK(bm.position_indices.size() == bm.uv_indices.size());

  // Weld base positions that coincide exactly (producers may split them at seams).
  std::vector<uint32_t> pos_id(bm.positions.size());
  {
    std::map<std::array<float, 3>, uint32_t> index;
    for (size_t i = 0; i < bm.positions.size(); ++i)
      pos_id[i] = index.emplace(bm.positions[i], uint32_t(index.size())).first->second;
  }
  const size_t nfaces = bm.position_indices.size();
  const std::vector<uint32_t> face_chart = baseCharts(bm, pos_id);
  SurfaceField field(model, d, face_chart);
  field.setHoles(holes);
  auto corner = [&](size_t f, int k) { return pos_id[bm.position_indices[f][size_t(k)]]; };
  auto uvOf = [&](size_t f, int k) {
    const auto& t = bm.uvs[bm.uv_indices[f][size_t(k)]];
    return std::array<double, 2>{double(t[0]), double(t[1])};
  };

  // Texel density in 3D (texels per unit length): the atlas has uniform density by 3D area, so
  // edge subdivisions follow 3D lengths and are the same seen from both sides of a seam.
  auto pos3 = [&](size_t f, int k) {
    const auto& p = bm.positions[bm.position_indices[f][size_t(k)]];
    return glm::dvec3{double(p[0]), double(p[1]), double(p[2])};
  };
  double uv_area = 0, area3 = 0;
  for (size_t f = 0; f < nfaces; ++f) {
    const auto a = uvOf(f, 0), b = uvOf(f, 1), c = uvOf(f, 2);
    uv_area += 0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) *
               double(W) * double(H);
    area3 += 0.5 * glm::length(glm::cross(pos3(f, 1) - pos3(f, 0), pos3(f, 2) - pos3(f, 0)));
  }
  if (!(uv_area > 0 && area3 > 0)) throw InputError("", "base mesh without area (empty atlas)");
  const double texel_length = std::sqrt(area3 / uv_area);  // model units per texel
  const double texels_per_length = options.density / texel_length;
  // Neighbouring texels of a continuous surface lie about one texel apart (a few on steep
  // slopes); farther is a jump of the height field.
  const double jump = 4.0 * texel_length;
  field.setJump(jump);

  // Per undirected base edge: its subdivision count.
  struct Edge {
    int segments = 1;
    uint32_t first_vertex = 0;  // interior vertices first_vertex .. + segments - 2, from lo to hi
  };
  std::unordered_map<uint64_t, Edge> edges;
  auto edgeKey = [](uint32_t a, uint32_t b) {
    return (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
  };
  for (size_t f = 0; f < nfaces; ++f)
    for (int k = 0; k < 3; ++k) {
      const double len = glm::length(pos3(f, (k + 1) % 3) - pos3(f, k)) * texels_per_length;
      Edge& e = edges[edgeKey(corner(f, k), corner(f, (k + 1) % 3))];
      e.segments = std::max(e.segments, std::max(1, int(std::lround(len))));
    }

  // Vertex ids: welded base positions, then edge interiors, then face interiors.
  uint32_t next =
      uint32_t(bm.positions.empty() ? 0 : *std::max_element(pos_id.begin(), pos_id.end()) + 1);
  {
    std::vector<uint64_t> keys;
    keys.reserve(edges.size());
    for (const auto& kv : edges) keys.push_back(kv.first);
    std::sort(keys.begin(), keys.end());  // deterministic numbering
    for (uint64_t k : keys) {
      Edge& e = edges[k];
      e.first_vertex = next;
      next += uint32_t(e.segments - 1);
    }
  }
  std::vector<glm::dvec3> sum(next, glm::dvec3{0, 0, 0}), base_point(next, glm::dvec3{0, 0, 0});
  std::vector<uint32_t> count(next, 0);
  SurfaceMesh out;
  std::vector<uint8_t> drop;  // per output face, with `holes`: over an eroded-through texel

  std::vector<uint32_t> grid;
  std::vector<std::array<double, 2>> grid_uv;  // with `holes`: the uv of each grid point's vertex
  for (size_t f = 0; f < nfaces; ++f) {
    const uint32_t c[3] = {corner(f, 0), corner(f, 1), corner(f, 2)};
    const std::array<double, 2> uv[3] = {uvOf(f, 0), uvOf(f, 1), uvOf(f, 2)};
    const Edge* e[3];
    int m = 1;
    for (int k = 0; k < 3; ++k) {
      e[k] = &edges[edgeKey(c[k], c[(k + 1) % 3])];
      m = std::max(m, e[k]->segments);
    }
    // Grid point (i, j): weights (m - i - j, i, j) / m on corners (0, 1, 2).
    auto idx = [&](int i, int j) { return size_t(j) * size_t(m + 1) + size_t(i); };
    grid.assign(size_t(m + 1) * size_t(m + 1), UINT32_MAX);
    if (holes) grid_uv.assign(grid.size(), {0.0, 0.0});
    auto uvAt = [&](double w0, double w1, double w2) {
      return std::array<double, 2>{w0 * uv[0][0] + w1 * uv[1][0] + w2 * uv[2][0],
                                   w0 * uv[0][1] + w1 * uv[1][1] + w2 * uv[2][1]};
    };
    auto addSample = [&](uint32_t vid, double w0, double w1, double w2) {
      base_point[vid] = ((w0 * pos3(f, 0)) + (w1 * pos3(f, 1))) + (w2 * pos3(f, 2));
      const double u = w0 * uv[0][0] + w1 * uv[1][0] + w2 * uv[2][0];
      const double v = w0 * uv[0][1] + w1 * uv[1][1] + w2 * uv[2][1];
      glm::dvec3 p;
      // A vertex shared by faces of different charts averages their samples, unless they
      // disagree by a jump (a discontinuity at the seam): then the first one stands.
      if (field.sample(u, v, face_chart[f], p) &&
          (count[vid] == 0 || glm::length(p - ((1.0 / count[vid]) * sum[vid])) <= jump)) {
        sum[vid] = sum[vid] + p;
        ++count[vid];
      }
    };
    // Corners.
    for (int k = 0; k < 3; ++k) {
      const int i = k == 1 ? m : 0, j = k == 2 ? m : 0;
      grid[idx(i, j)] = c[k];
      if (holes) grid_uv[idx(i, j)] = uv[k];
      addSample(c[k], k == 0, k == 1, k == 2);
    }
    // Edges: corner k -> corner k+1; the grid's m steps snap onto the edge's own subdivision.
    for (int k = 0; k < 3; ++k) {
      const int segs = e[k]->segments;
      const uint32_t a = c[k], b = c[(k + 1) % 3];
      const bool forward = a < b;  // interior vertices are numbered from min to max corner id
      std::vector<uint32_t> ids(size_t(segs + 1));
      ids[0] = a;
      ids[size_t(segs)] = b;
      for (int s = 1; s < segs; ++s) {
        const uint32_t vid = e[k]->first_vertex + uint32_t(forward ? s - 1 : segs - 1 - s);
        ids[size_t(s)] = vid;
        const double t = double(s) / segs;
        double w[3] = {0, 0, 0};
        w[k] = 1 - t;
        w[(k + 1) % 3] = t;
        addSample(vid, w[0], w[1], w[2]);
      }
      for (int s = 1; s < m; ++s) {
        const int snapped = int(std::lround(double(s) * segs / m));
        int i = 0, j = 0;
        if (k == 0)
          i = s;  // corner 0 -> 1: (s, 0)
        else if (k == 1)
          i = m - s, j = s;  // corner 1 -> 2: (m - s, s)
        else
          j = m - s;  // corner 2 -> 0: (0, m - s)
        grid[idx(i, j)] = ids[size_t(snapped)];
        if (holes) {
          const double t = double(snapped) / segs;
          double w[3] = {0, 0, 0};
          w[k] = 1 - t;
          w[(k + 1) % 3] = t;
          grid_uv[idx(i, j)] = uvAt(w[0], w[1], w[2]);
        }
      }
    }
    // Interior.
    for (int j = 1; j < m; ++j)
      for (int i = 1; i + j < m; ++i) {
        const uint32_t vid = next++;
        sum.push_back(glm::dvec3{0, 0, 0});
        base_point.push_back(glm::dvec3{0, 0, 0});
        count.push_back(0);
        grid[idx(i, j)] = vid;
        if (holes) grid_uv[idx(i, j)] = uvAt(double(m - i - j) / m, double(i) / m, double(j) / m);
        addSample(vid, double(m - i - j) / m, double(i) / m, double(j) / m);
      }
    const uint8_t mat = field.material((uv[0][0] + uv[1][0] + uv[2][0]) / 3.0,
                                       (uv[0][1] + uv[1][1] + uv[2][1]) / 3.0, face_chart[f]);
    // A face between grid points ga, gb, gc; with `holes`, marked when the valid texel nearest
    // to its uv centroid is eroded through.
    auto emit = [&](size_t ga, size_t gb, size_t gc) {
      const uint32_t a = grid[ga], b = grid[gb], cc = grid[gc];
      if (a == b || b == cc || cc == a) return;
      out.faces.push_back({a, b, cc});
      out.face_material.push_back(mat);
      if (holes) {
        const size_t t = field.nearestValid(
            (grid_uv[ga][0] + grid_uv[gb][0] + grid_uv[gc][0]) / 3.0,
            (grid_uv[ga][1] + grid_uv[gb][1] + grid_uv[gc][1]) / 3.0, face_chart[f]);
        drop.push_back(t != SIZE_MAX && holes[t] > 0.5f);
      }
    };
    for (int j = 0; j < m; ++j)
      for (int i = 0; i + j < m; ++i) {
        emit(idx(i, j), idx(i + 1, j), idx(i, j + 1));
        if (i + j + 2 <= m) emit(idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
      }
  }

  // Positions (average of the faces' samples), then drop unused ids and compact.
  std::vector<uint32_t> remap(next, UINT32_MAX);
  std::vector<uint8_t> known;
  for (auto& t : out.faces)
    for (auto& v : t) {
      if (remap[v] == UINT32_MAX) {
        remap[v] = uint32_t(out.positions.size());
        known.push_back(count[v] > 0);
        out.positions.push_back(toArray(count[v] > 0 ? (1.0 / count[v]) * sum[v] : base_point[v]));
      }
      v = remap[v];
    }
  // Vertices without texel data (a chart the atlas gave no texels): filled from their
  // neighbours by repeated averaging (a membrane over the gap), the base point where none has
  // data.
  out.unsampled_vertices = size_t(std::count(known.begin(), known.end(), uint8_t(0)));
  if (out.unsampled_vertices > 0) {
    std::vector<std::vector<uint32_t>> nbr(out.positions.size());
    for (const auto& t : out.faces)
      for (int k = 0; k < 3; ++k) {
        if (!known[t[size_t(k)]]) nbr[t[size_t(k)]].push_back(t[size_t((k + 1) % 3)]);
        if (!known[t[size_t((k + 1) % 3)]]) nbr[t[size_t((k + 1) % 3)]].push_back(t[size_t(k)]);
      }
    std::vector<uint32_t> todo;
    for (uint32_t v = 0; v < known.size(); ++v)
      if (!known[v]) todo.push_back(v);
    std::vector<uint8_t> reached = known;
    for (int sweep = 0; sweep < 4000; ++sweep) {
      double change = 0;
      for (uint32_t v : todo) {
        glm::dvec3 acc{0, 0, 0};
        int n = 0;
        for (uint32_t w : nbr[v])
          if (reached[w]) acc = acc + toDvec3(out.positions[w]), ++n;
        if (n == 0) continue;
        const glm::dvec3 p = (1.0 / n) * acc;
        change = std::max(change, glm::length(p - toDvec3(out.positions[v])));
        out.positions[v] = toArray(p);
        reached[v] = 1;
      }
      if (change == 0) break;
    }
  }
  // The holes: drop the marked faces and what they cut off.
  if (holes) {
    dropCutOff(out.faces, out.positions.size(), drop);
    dropFaces(out, drop);
  }
  if (options.untangle) {
    std::vector<uint32_t> crossing;
    out.folds = untangleFolds(out.positions, out.faces, holes ? &crossing : nullptr);
    // With holes, where two sheets still pass through each other the part between them is
    // gone: their faces are cut out as eroded through (and what that cuts off with them).
    if (!crossing.empty()) {
      std::vector<uint8_t> cut(out.faces.size(), 0);
      for (uint32_t f : crossing) cut[f] = 1;
      dropCutOff(out.faces, out.positions.size(), cut);
      out.folds.faces_cut = size_t(std::count(cut.begin(), cut.end(), uint8_t(1)));
      out.folds.pairs_left = 0;
      dropFaces(out, cut);
    }
  }
  // Normals: area-weighted over the faces.
  std::vector<glm::dvec3> n(out.positions.size(), glm::dvec3{0, 0, 0});
  for (const auto& t : out.faces) {
    const glm::dvec3 a = toDvec3(out.positions[t[0]]);
    const glm::dvec3 c =
        glm::cross(toDvec3(out.positions[t[1]]) - a, toDvec3(out.positions[t[2]]) - a);
    for (uint32_t v : t) n[v] = n[v] + c;
  }
  out.normals.resize(n.size());
  for (size_t i = 0; i < n.size(); ++i) {
    const glm::dvec3 u = normalizeOrZero(n[i]);
    out.normals[i] = {float(u[0]), float(u[1]), float(u[2])};
  }
  return out;
}

void writeSurface(const SurfaceMesh& mesh, const std::filesystem::path& file) {
  const std::string ext = lowerExtension(file);
  std::string s;
  if (ext == ".ply") {
    s.reserve(64 + mesh.positions.size() * 24 + mesh.faces.size() * 14);
    s += fmt::format(
        "ply\nformat binary_little_endian 1.0\ncomment windworn export\n"
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "element face {}\nproperty list uchar int vertex_indices\nproperty uchar material\n"
        "end_header\n",
        mesh.positions.size(), mesh.faces.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const float v[6] = {float(mesh.positions[i][0]), float(mesh.positions[i][1]),
                          float(mesh.positions[i][2]), mesh.normals[i][0],
                          mesh.normals[i][1],          mesh.normals[i][2]};
      appendRaw(s, v, sizeof v);
    }
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const uint8_t three = 3;
      appendRaw(s, &three, 1);
      const int32_t idx[3] = {int32_t(mesh.faces[f][0]), int32_t(mesh.faces[f][1]),
                              int32_t(mesh.faces[f][2])};
      appendRaw(s, idx, sizeof idx);
      const uint8_t mat = f < mesh.face_material.size() ? mesh.face_material[f] : 0;
      appendRaw(s, &mat, 1);
    }
  } else if (ext == ".obj") {
    fmt::memory_buffer b;
    fmt::format_to(std::back_inserter(b), "# windworn export: {} vertices, {} faces\n",
                   mesh.positions.size(), mesh.faces.size());
    for (const auto& p : mesh.positions)
      fmt::format_to(std::back_inserter(b), "v {:.9g} {:.9g} {:.9g}\n", p[0], p[1], p[2]);
    for (const auto& n : mesh.normals)
      fmt::format_to(std::back_inserter(b), "vn {:.6g} {:.6g} {:.6g}\n", n[0], n[1], n[2]);
    bool several = false;
    for (uint8_t m : mesh.face_material) several = several || m != mesh.face_material[0];
    int current = -1;
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const int mat = f < mesh.face_material.size() ? mesh.face_material[f] : 0;
      if (several && mat != current) {
        fmt::format_to(std::back_inserter(b), "usemtl material_{}\n", mat);
        current = mat;
      }
      const auto& t = mesh.faces[f];
      fmt::format_to(std::back_inserter(b), "f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1,
                     t[2] + 1);
    }
    s.assign(b.data(), b.size());
  } else {
    throw InputError(file.string(), fmt::format("unknown output format '{}' (use .ply or .obj)",
                                                ext.empty() ? std::string("no extension") : ext));
  }
  writeFileAtomic(file, s);
}

FoldRepair exportSurface(const ModelBundle& model, const PlanarImage* displacement,
                         const std::filesystem::path& file, const ExportOptions& options,
                         const PlanarImage* eroded_through) {
  const std::string ext = lowerExtension(file);
  if (ext != ".ply" && ext != ".obj")
    throw InputError(file.string(), fmt::format("unknown output format '{}' (use .ply or .obj)",
                                                ext.empty() ? std::string("no extension") : ext));
  const SurfaceMesh mesh = displacedSurface(model, displacement, options, eroded_through);
  writeSurface(mesh, file);
  return mesh.folds;
}

FoldRepair exportSurface(const std::filesystem::path& bundle, const std::filesystem::path& file,
                         const ExportOptions& options) {
  const ModelBundle model = readModelBundle(bundle);
  if (isStateBundle(bundle)) {
    const StateData state = readState(bundle, model);
    return exportSurface(model, &state.displacement, file, options,
                         options.holes ? &state.eroded_through : nullptr);
  }
  return exportSurface(model, nullptr, file, options);
}

}  // namespace windworn
