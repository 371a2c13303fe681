// The per-triangle records of relief mode (see relief_mesh.h): barycentric planes, adjacency
// with uv seams, edge bends, and the overhang from the dihedral angles and the distance to the
// chart border.
#include "relief_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>

#include <glm/gtc/packing.hpp>

namespace windworn::render_detail {

namespace {

glm::dvec3 vertexOf(const BaseMesh& mesh, size_t t, int k) {
  const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
  return {q[0], q[1], q[2]};
}

/// Distance (texels) from every valid texel to the nearest texel without a valid flag: how far
/// a chart's interior is from its border (chamfer distance transform, 2 passes).
std::vector<float> borderDistance(const AtlasMaps& atlas) {
  const int W = atlas.width, H = atlas.height;
  std::vector<float> border_dist(atlas.texels(), 0.0f);
  constexpr float kFar = 1e9f, kDiag = 1.41421356f;
  for (size_t i = 0; i < border_dist.size(); ++i) border_dist[i] = atlas.valid[i] ? kFar : 0.0f;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float& d = border_dist[size_t(y) * W + x];
      if (d == 0.0f) continue;
      if (x > 0) d = std::min(d, border_dist[size_t(y) * W + x - 1] + 1.0f);
      if (y > 0) {
        d = std::min(d, border_dist[size_t(y - 1) * W + x] + 1.0f);
        if (x > 0) d = std::min(d, border_dist[size_t(y - 1) * W + x - 1] + kDiag);
        if (x + 1 < W) d = std::min(d, border_dist[size_t(y - 1) * W + x + 1] + kDiag);
      }
    }
  for (int y = H - 1; y >= 0; --y)
    for (int x = W - 1; x >= 0; --x) {
      float& d = border_dist[size_t(y) * W + x];
      if (d == 0.0f) continue;
      if (x + 1 < W) d = std::min(d, border_dist[size_t(y) * W + x + 1] + 1.0f);
      if (y + 1 < H) {
        d = std::min(d, border_dist[size_t(y + 1) * W + x] + 1.0f);
        if (x + 1 < W) d = std::min(d, border_dist[size_t(y + 1) * W + x + 1] + kDiag);
        if (x > 0) d = std::min(d, border_dist[size_t(y + 1) * W + x - 1] + kDiag);
      }
    }
  return border_dist;
}

}  // namespace

ReliefMesh analyseBaseMesh(const BaseMesh& mesh, const AtlasMaps& atlas, int gutter,
                           double diagonal) {
  const int W = atlas.width, H = atlas.height;
  ReliefMesh out;
  out.positions.reserve(mesh.positions.size() * 3);
  for (const auto& p : mesh.positions)
    out.positions.insert(out.positions.end(), {p[0], p[1], p[2]});
  out.indices.reserve(mesh.position_indices.size() * 3);
  for (const auto& t : mesh.position_indices)
    out.indices.insert(out.indices.end(), {t[0], t[1], t[2]});

  const size_t nt = mesh.position_indices.size();
  std::vector<TriangleRecord>& tris = out.records;
  tris.resize(nt);
  std::vector<std::array<uint32_t, 3>> nb(nt, {kNoNeighbour, kNoNeighbour, kNoNeighbour});
  std::vector<std::array<bool, 3>> seam(nt, {false, false, false});
  std::map<std::pair<uint32_t, uint32_t>, std::vector<std::pair<uint32_t, int>>> edges;
  std::vector<glm::dvec3>& tri_p0 = out.p0;
  std::vector<glm::dvec3>& tri_n = out.normal;
  tri_p0.resize(nt);
  tri_n.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& pi = mesh.position_indices[t];
    const auto& ti = mesh.uv_indices[t];
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = vertexOf(mesh, t, k);
    const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    glm::dvec3 nrm = glm::cross(e1, e2);
    const double area2 = glm::length(nrm);
    nrm = area2 > 0 ? nrm / area2 : glm::dvec3(0, 0, 1);
    const double g11 = glm::dot(e1, e1), g12 = glm::dot(e1, e2), g22 = glm::dot(e2, e2);
    const double det = g11 * g22 - g12 * g12;
    glm::dvec3 r1(0), r2(0);
    if (det > 1e-30 * std::max(g11 * g22, 1e-300)) {
      r1 = (g22 * e1 - g12 * e2) / det;
      r2 = (g11 * e2 - g12 * e1) / det;
    }
    TriangleRecord& r = tris[t];
    r.bary1 = glm::vec4(glm::vec3(r1), float(-glm::dot(r1, p[0])));
    r.bary2 = glm::vec4(glm::vec3(r2), float(-glm::dot(r2, p[0])));
    // The shader's normal is normalize(cross(r1, r2)) in float: use the same for the offset.
    glm::vec3 nf = glm::cross(glm::vec3(r1), glm::vec3(r2));
    nf = glm::length(nf) > 0 ? glm::normalize(nf) : glm::vec3(nrm);
    const glm::vec2 uv0(mesh.uvs[ti[0]][0], mesh.uvs[ti[0]][1]);
    const glm::vec2 uv1(mesh.uvs[ti[1]][0], mesh.uvs[ti[1]][1]);
    const glm::vec2 uv2(mesh.uvs[ti[2]][0], mesh.uvs[ti[2]][1]);
    r.uv = glm::vec4(float(-glm::dot(glm::dvec3(nf), p[0])), uv0, 0.0f);
    r.misc[0] = glm::packHalf2x16(uv1 - uv0);
    r.misc[1] = glm::packHalf2x16(uv2 - uv0);
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = pi[size_t((k + 1) % 3)], b = pi[size_t((k + 2) % 3)];
      edges[std::minmax(a, b)].push_back({uint32_t(t), k});
    }
    tri_p0[t] = p[0];
    tri_n[t] = nrm;
  }
  // Adjacency across shared positions; an edge is a seam when the two faces give its ends
  // different uvs (the march must move to the neighbour there: the atlas jumps).
  auto uv_of = [&](size_t t, uint32_t position) {
    for (int k = 0; k < 3; ++k)
      if (mesh.position_indices[t][size_t(k)] == position)
        return mesh.uvs[mesh.uv_indices[t][size_t(k)]];
    return std::array<float, 2>{0, 0};
  };
  for (const auto& [edge, uses] : edges) {
    if (uses.size() != 2) continue;  // boundary or non-manifold: the march stops there
    const auto [t0, k0] = uses[0];
    const auto [t1, k1] = uses[1];
    nb[t0][size_t(k0)] = t1;
    nb[t1][size_t(k1)] = t0;
    bool is_seam = false;
    for (const uint32_t v : {edge.first, edge.second}) {
      const auto a = uv_of(t0, v), b = uv_of(t1, v);
      if (std::abs(a[0] - b[0]) > 1e-7f || std::abs(a[1] - b[1]) > 1e-7f) is_seam = true;
    }
    seam[t0][size_t(k0)] = seam[t1][size_t(k1)] = is_seam;
  }
  for (size_t t = 0; t < nt; ++t) {
    const uint64_t bits = uint64_t(nb[t][0] & kNoNeighbour) |
                          (uint64_t(nb[t][1] & kNoNeighbour) << 20) |
                          (uint64_t(nb[t][2] & kNoNeighbour) << 40) | (uint64_t(seam[t][0]) << 60) |
                          (uint64_t(seam[t][1]) << 61) | (uint64_t(seam[t][2]) << 62);
    tris[t].misc[2] = uint32_t(bits & 0xffffffffu);
    tris[t].misc[3] = uint32_t(bits >> 32);
  }

  // Per-triangle edge bends (the shader's `bend`): where the march extrapolates face A across
  // its edge e (opposite vertex e) into neighbour B, the texels there hold heights above B's
  // plane. Both planes contain the edge, so on A's plane height_A - height_B is affine and zero
  // on the edge: k_e * b_e, with b_e A's barycentric of e and k_e = -height_B(V_e). Adding it
  // turns the first ring's height error (distance beyond the edge times the dihedral angle)
  // into a second-order one. Zero across seams and borders (no overhang there).
  out.bends.assign(4 * nt, 0.0f);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t o = nb[t][size_t(k)];
      if (o == kNoNeighbour || seam[t][size_t(k)]) continue;
      out.bends[4 * t + size_t(k)] = float(-glm::dot(tri_n[o], vertexOf(mesh, t, k) - tri_p0[o]));
    }

  // Per-triangle overhang (uv.w, barycentric units): from the largest dihedral angle in the
  // triangle's vertex ring and the distance (in triangles, across non-seam edges) to a seam.
  std::vector<double> bend(nt, 0.0);  // largest dihedral angle at the triangle's edges
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t o = nb[t][size_t(k)];
      if (o == kNoNeighbour) continue;
      const double c = std::clamp(glm::dot(tri_n[t], tri_n[o]), -1.0, 1.0);
      bend[t] = std::max(bend[t], std::acos(c));
    }
  const std::vector<float> border_dist = borderDistance(atlas);
  for (size_t t = 0; t < nt; ++t) {
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = vertexOf(mesh, t, k);
    const double area2 = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    const double longest =
        std::max({glm::length(p[1] - p[0]), glm::length(p[2] - p[1]), glm::length(p[0] - p[2])});
    const double altitude = longest > 0 ? area2 / longest : 0.0;
    double worst = bend[t];
    for (int k = 0; k < 3; ++k)
      if (nb[t][size_t(k)] != kNoNeighbour) worst = std::max(worst, bend[nb[t][size_t(k)]]);
    const double allowed = kOverhangError * diagonal / std::max(std::sin(worst), 1e-9);
    double overhang = altitude > 0 ? allowed / altitude : 0.0;
    // The extrapolated uvs must stay inside the chart's gutter: a margin b on all three
    // barycentrics scales the triangle by 1 + 3b about its centroid, so its reach beyond the
    // triangle is 2b times the longest median (texels); allow the triangle's distance to the
    // chart border plus 1.5 texels of gutter.
    glm::dvec2 q[3];
    double inside = 1e30;
    for (int k = 0; k < 3; ++k) {
      const auto& uv = mesh.uvs[mesh.uv_indices[t][size_t(k)]];
      q[k] = {double(uv[0]) * W, double(uv[1]) * H};
      const int x = std::clamp(int(std::floor(q[k].x)), 0, W - 1);
      const int y = std::clamp(int(std::floor(q[k].y)), 0, H - 1);
      inside = std::min(inside, double(border_dist[size_t(y) * W + x]) - 1.0);
    }
    const glm::dvec2 centroid = (q[0] + q[1] + q[2]) / 3.0;
    const double median =
        1.5 * std::max({glm::length(q[0] - centroid), glm::length(q[1] - centroid),
                        glm::length(q[2] - centroid)});
    const double gutter_room = std::max(0.0, std::min(1.5, double(gutter) - 2.0));
    overhang = std::min({overhang, kMaxOverhang,
                         (std::max(inside, 0.0) + gutter_room) / std::max(2.0 * median, 1e-6)});
    tris[t].uv[3] = float(overhang);
  }
  return out;
}

uint32_t recordNeighbour(const TriangleRecord& r, int k) {
  const uint64_t bits = uint64_t(r.misc[2]) | (uint64_t(r.misc[3]) << 32);
  return uint32_t(bits >> (20 * k)) & kNoNeighbour;
}

bool recordSeam(const TriangleRecord& r, int k) {
  return (r.misc[3] >> (28 + k)) & 1u;
}

}  // namespace windworn::render_detail
