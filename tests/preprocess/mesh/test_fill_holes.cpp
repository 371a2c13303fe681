// fillHoles on a unit UV sphere with two holes cut out (a polar cap of extent 1.2 and a small
// patch on the equator): which loops it fills for a given size limit, that the filled mesh is
// closed, that the patches are faired onto the sphere (not flat), that fill faces are flagged
// and take the material around their loop, and that the input faces stay as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <utility>

#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

/// Unit UV sphere (rings x segments); faces whose centroid satisfies `cut` are left out.
/// Faces with centroid y > 0.5 get material 2, the rest 1.
template <class Cut>
TriMesh holedSphere(int rings, int segments, Cut cut) {
  TriMesh m;
  m.positions.push_back({0, 0, 1});
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * std::numbers::pi * j / segments;
      m.positions.push_back(
          {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  }
  m.positions.push_back({0, 0, -1});
  const uint32_t south = uint32_t(m.positions.size() - 1);
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * segments + (j % segments)); };
  auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    std::array<double, 3> centroid{};
    for (int k = 0; k < 3; ++k)
      centroid[size_t(k)] =
          (m.positions[a][size_t(k)] + m.positions[b][size_t(k)] + m.positions[c][size_t(k)]) / 3;
    if (cut(centroid)) return;
    m.faces.push_back({a, b, c});
    m.face_material.push_back(centroid[1] > 0.5 ? 2 : 1);
  };
  for (int j = 0; j < segments; ++j) add(0, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      add(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      add(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < segments; ++j) add(ring(rings - 1, j), south, ring(rings - 1, j + 1));
  return m;
}

size_t boundaryEdges(const TriMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> count;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  size_t n = 0;
  for (const auto& [e, c] : count) n += c == 1;
  return n;
}

// Holes: the north cap (centroid z > 0.8, loop radius 0.6) and a patch around (0, 1, 0).
bool twoHoles(const std::array<double, 3>& c) {
  const double dy = c[1] - 1, small = c[0] * c[0] + dy * dy + c[2] * c[2];
  return c[2] > 0.8 || small < 0.04;
}

TEST(FillHoles, FillsLoopsUpToTheLimitOntoTheSurface) {
  const TriMesh input = holedSphere(40, 64, twoHoles);
  ASSERT_GT(boundaryEdges(input), 0u);
  TriMesh m = input;
  const HoleFillStats st = fillHoles(m, 1.5);
  EXPECT_EQ(st.holes, 2u);
  EXPECT_EQ(st.filled, 2u);
  EXPECT_EQ(st.open, 0u);
  EXPECT_EQ(st.failed, 0u);
  EXPECT_FALSE(st.non_manifold);
  EXPECT_EQ(boundaryEdges(m), 0u);
  EXPECT_NEAR(st.largest_extent, 1.2, 0.05);
  ASSERT_EQ(m.faces.size(), input.faces.size() + st.faces_added);
  ASSERT_EQ(m.positions.size(), input.positions.size() + st.vertices_added);
  EXPECT_GT(st.vertices_added, 10u);  // refined, not a fan of long triangles

  // Input faces and vertices unchanged and first; fill faces flagged after them.
  for (size_t f = 0; f < input.faces.size(); ++f) {
    ASSERT_EQ(m.faces[f], input.faces[f]);
    EXPECT_EQ(m.face_fill[f], 0);
    EXPECT_EQ(m.face_material[f], input.face_material[f]);
  }
  for (size_t v = 0; v < input.positions.size(); ++v) ASSERT_EQ(m.positions[v], input.positions[v]);
  size_t flagged = 0;
  for (size_t f = input.faces.size(); f < m.faces.size(); ++f) {
    flagged += m.face_fill[f];
    // The loop's majority material: 1 around the cap (z > 0.7), 2 around (0, 1, 0).
    double z = 0;
    for (uint32_t v : m.faces[f]) z += m.positions[v][2] / 3;
    EXPECT_EQ(m.face_material[f], z > 0.7 ? 1 : 2);
  }
  EXPECT_EQ(flagged, st.faces_added);

  // Faired onto the sphere: new vertices close to radius 1, and the cap bulges (a flat patch
  // over the cap's loop at z = 0.8 would stay below z = 0.81).
  double worst = 0, top = 0;
  for (size_t v = input.positions.size(); v < m.positions.size(); ++v) {
    const auto& p = m.positions[v];
    worst = std::max(worst, std::abs(std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - 1));
    top = std::max(top, p[2]);
  }
  EXPECT_LT(worst, 0.06);
  EXPECT_GT(top, 0.95);
  // Area: the cap (2 pi h, h ~ 0.2) and the patch (~ pi 0.2^2) against the sphere's rest.
  const double expected =
      (2 * std::numbers::pi * 0.2 + std::numbers::pi * 0.04) /
      (4 * std::numbers::pi - 2 * std::numbers::pi * 0.2 - std::numbers::pi * 0.04);
  std::printf(
      "fill: %zu faces, %zu vertices, worst radius error %.4f, top %.4f, area %.4f (%.4f)\n",
      st.faces_added, st.vertices_added, worst, top, st.area_fraction, expected);
  EXPECT_NEAR(st.area_fraction, expected, 0.25 * expected);
}

TEST(FillHoles, LargerLoopsStayOpen) {
  TriMesh m = holedSphere(40, 64, twoHoles);
  const HoleFillStats st = fillHoles(m, 0.8);  // the cap's loop spans 1.2
  EXPECT_EQ(st.holes, 2u);
  EXPECT_EQ(st.filled, 1u);
  EXPECT_EQ(st.open, 1u);
  EXPECT_GT(boundaryEdges(m), 0u);
  for (size_t f = 0; f < m.faces.size(); ++f)
    if (m.face_fill[f]) {
      EXPECT_EQ(m.face_material[f], 2);
    }
}

TEST(FillHoles, ClosedAndNonManifoldMeshesAreLeftAlone) {
  TriMesh closed = holedSphere(12, 16, [](const std::array<double, 3>&) { return false; });
  const TriMesh before = closed;
  HoleFillStats st = fillHoles(closed, 10);
  EXPECT_EQ(st.holes, 0u);
  EXPECT_EQ(closed.faces, before.faces);
  EXPECT_TRUE(closed.face_fill.empty());

  // Three triangles on one edge: no halfedge structure, nothing filled.
  TriMesh fin;
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fin.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  st = fillHoles(fin, 10);
  EXPECT_TRUE(st.non_manifold);
  EXPECT_EQ(st.filled, 0u);
  EXPECT_EQ(fin.faces.size(), 3u);
}

}  // namespace
}  // namespace windworn
