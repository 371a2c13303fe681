// Tests of the surface export (preprocess/export/) on the built-in shapes, whose surfaces
// are known in closed form: the exported torus and sphere lie on the analytic surface (both
// directions of the Hausdorff distance tiny), are welded (no two vertices at one point, also
// across seams) and watertight with the right Euler characteristic, have outward unit normals;
// PLY and OBJ files round-trip through the loader (materials too); bundles on disk (model and
// state) export the state's displacement; a state's eroded-through texels become holes (exactly
// the faces over them dropped, with the vertices only they used) and a state without any exports
// unchanged; folds are untangled, and with holes sheets that pass through each other are cut.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "temp_dir.h"
#include "test_models.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/export.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/parametric.h"

namespace windworn {
namespace {

namespace fs = std::filesystem;
using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const V3& a) {
  return std::sqrt(dot(a, a));
}
/// Topology of a triangle mesh: every edge used by exactly two faces in opposite directions.
struct Topology {
  size_t edges = 0, bad_edges = 0;
  long euler = 0;
};
Topology topology(const std::vector<std::array<uint32_t, 3>>& faces, size_t vertices) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) ++directed[{f[size_t(k)], f[size_t((k + 1) % 3)]}];
  Topology t;
  for (const auto& [e, n] : directed) {
    if (e.first > e.second && directed.count({e.second, e.first})) continue;
    ++t.edges;
    const auto back = directed.find({e.second, e.first});
    if (n != 1 || back == directed.end() || back->second != 1) ++t.bad_edges;
  }
  t.euler = long(vertices) - long(t.edges) + long(faces.size());
  return t;
}

/// Pairs of distinct vertices closer than `tol` (uniform grid of cell `tol`).
size_t nearDuplicates(const std::vector<V3>& p, double tol) {
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  auto cell = [&](const V3& x, int k) { return int64_t(std::floor(x[size_t(k)] / tol)); };
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x & 0x1fffff) << 42) | (uint64_t(y & 0x1fffff) << 21) | uint64_t(z & 0x1fffff);
  };
  for (uint32_t i = 0; i < p.size(); ++i)
    grid[key(cell(p[i], 0), cell(p[i], 1), cell(p[i], 2))].push_back(i);
  size_t pairs = 0;
  for (uint32_t i = 0; i < p.size(); ++i) {
    const int64_t cx = cell(p[i], 0), cy = cell(p[i], 1), cz = cell(p[i], 2);
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (uint32_t j : it->second)
            if (j > i && norm(sub(p[i], p[j])) < tol) ++pairs;
        }
  }
  return pairs;
}

/// For each vertex of `full`, its index in `holed` (UINT32_MAX when left out), where `holed`'s
/// vertices are `full`'s in the same order with some left out; empty when they are not.
std::vector<uint32_t> keptVertices(const SurfaceMesh& full, const SurfaceMesh& holed) {
  std::vector<uint32_t> at(full.positions.size(), UINT32_MAX);
  size_t j = 0;
  for (size_t i = 0; i < full.positions.size() && j < holed.positions.size(); ++i)
    if (full.positions[i] == holed.positions[j]) at[i] = uint32_t(j++);
  if (j != holed.positions.size()) return {};
  return at;
}

/// Whether every vertex of `s` is used by a face.
bool allVerticesUsed(const SurfaceMesh& s) {
  std::vector<uint8_t> used(s.positions.size(), 0);
  for (const auto& f : s.faces)
    for (uint32_t v : f) used[v] = 1;
  return std::find(used.begin(), used.end(), uint8_t(0)) == used.end();
}

constexpr double kR = 1.0, kr = 0.4;  // ParametricOptions torus defaults

double torusDistance(const V3& p) {
  return std::hypot(std::hypot(p[0], p[1]) - kR, p[2]) - kr;
}
V3 torusPoint(double phi, double theta, double offset = 0) {
  const double rr = kr + offset;
  return {(kR + rr * std::cos(theta)) * std::cos(phi), (kR + rr * std::cos(theta)) * std::sin(phi),
          rr * std::sin(theta)};
}
V3 torusNormal(const V3& p) {
  const double rho = std::hypot(p[0], p[1]);
  const V3 c{p[0] / rho * kR, p[1] / rho * kR, 0};
  const V3 d = sub(p, c);
  const double l = norm(d);
  return {d[0] / l, d[1] / l, d[2] / l};
}

/// The built-in unit sphere on a 2000-vertex base at `resolution`².
ModelBundle sphereModel(int resolution) {
  ParametricOptions o;
  o.shape = "sphere";
  o.resolution = resolution;
  o.base_vertices = 2000;
  return makeParametricModel(o);
}

const double kTorusDiagonal = std::sqrt(2 * 2.8 * 2.8 + 0.8 * 0.8);

class ExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ParametricOptions o;
    o.shape = "torus";
    o.resolution = 256;
    torus_ = new ModelBundle(makeParametricModel(o));
  }
  static void TearDownTestSuite() {
    delete torus_;
    torus_ = nullptr;
  }

  static ModelBundle* torus_;
  test::TempDir dir_{"export"};
};
ModelBundle* ExportTest::torus_ = nullptr;

TEST_F(ExportTest, TorusLiesOnTheAnalyticSurface) {
  const ModelBundle& m = *torus_;
  const SurfaceMesh s = displacedSurface(m);
  ASSERT_GT(s.faces.size(), 100000u);
  ASSERT_EQ(s.normals.size(), s.positions.size());
  // Texel density: about one vertex per valid texel (not far more, not far fewer).
  size_t valid = 0;
  for (uint8_t v : m.valid) valid += v;
  EXPECT_GT(double(s.positions.size()), 0.5 * double(valid));
  EXPECT_LT(double(s.positions.size()), 3.0 * double(valid));

  double forward = 0, worst_normal = 1;
  for (size_t i = 0; i < s.positions.size(); ++i) {
    forward = std::max(forward, std::abs(torusDistance(s.positions[i])));
    const V3 n{s.normals[i][0], s.normals[i][1], s.normals[i][2]};
    EXPECT_NEAR(norm(n), 1.0, 1e-5);
    worst_normal = std::min(worst_normal, dot(n, torusNormal(s.positions[i])));
  }
  // Backward: a dense analytic grid against the mesh (exact point-triangle distances).
  std::vector<V3> grid;
  const int nu = 300, nv = 150;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i)
      grid.push_back(torusPoint(2 * std::numbers::pi * (i + 0.37) / nu,
                                2 * std::numbers::pi * (j + 0.61) / nv));
  TriMesh exported;
  exported.positions = s.positions;
  exported.faces = s.faces;
  const double backward = maxDistanceToMesh(grid, exported);
  std::printf(
      "torus 256^2: %zu vertices, %zu faces, Hausdorff forward %.2e backward %.2e of the "
      "diagonal, min normal dot %.5f\n",
      s.positions.size(), s.faces.size(), forward / kTorusDiagonal, backward / kTorusDiagonal,
      worst_normal);
  EXPECT_LT(forward / kTorusDiagonal, 2e-4);
  EXPECT_LT(backward / kTorusDiagonal, 2e-4);
  EXPECT_GT(worst_normal, 0.995);
}

TEST_F(ExportTest, TorusIsWeldedAndWatertight) {
  const SurfaceMesh s = displacedSurface(*torus_);
  const Topology t = topology(s.faces, s.positions.size());
  EXPECT_EQ(t.bad_edges, 0u);
  EXPECT_EQ(t.euler, 0);  // genus 1
  EXPECT_EQ(nearDuplicates(s.positions, 1e-6 * kTorusDiagonal), 0u);
  for (const auto& f : s.faces) {
    EXPECT_NE(f[0], f[1]);
    EXPECT_NE(f[1], f[2]);
    EXPECT_NE(f[2], f[0]);
  }
}

TEST_F(ExportTest, SphereChartsAreWeldedAcrossSeams) {
  const ModelBundle m = sphereModel(192);
  const SurfaceMesh s = displacedSurface(m);
  const Topology t = topology(s.faces, s.positions.size());
  EXPECT_EQ(t.bad_edges, 0u);
  EXPECT_EQ(t.euler, 2);  // genus 0
  EXPECT_EQ(nearDuplicates(s.positions, 1e-6), 0u);
  double worst = 0;
  for (const auto& p : s.positions)
    worst = std::max(worst, std::abs(norm(p) - ParametricOptions{}.radius));
  EXPECT_LT(worst / (2 * std::sqrt(3.0) * ParametricOptions{}.radius), 5e-4);
}

TEST_F(ExportTest, FilesRoundTripThroughTheLoader) {
  ParametricOptions o;
  o.shape = "cggm-cylinder";  // a material mask: face materials must survive PLY
  o.resolution = 256;
  o.base_vertices = 4000;
  const ModelBundle m = makeParametricModel(o);
  const SurfaceMesh s = displacedSurface(m);
  std::vector<size_t> per_material(256, 0);
  for (uint8_t id : s.face_material) ++per_material[id];
  EXPECT_GT(per_material[0], 0u);
  EXPECT_GT(per_material[1], 0u);  // the harder "CGGM" letters
  for (const char* name : {"surface.ply", "surface.obj"}) {
    SCOPED_TRACE(name);
    const fs::path file = dir_ / name;
    writeSurface(s, file);
    PreprocessReport r;
    const TriMesh back = loadMesh(file, &r);
    EXPECT_EQ(back.positions.size(), s.positions.size());
    EXPECT_EQ(back.faces.size(), s.faces.size());
    EXPECT_EQ(r.merged_vertices, 0u);  // welded: no two vertices at the same point
    EXPECT_EQ(r.degenerate_faces, 0u);
    EXPECT_EQ(r.duplicate_faces, 0u);
    EXPECT_EQ(r.boundary_edges, 0u);
    EXPECT_EQ(r.non_manifold_edges, 0u);
    EXPECT_EQ(r.flipped_faces, 0u);
    ASSERT_EQ(back.face_material.size(), s.faces.size());
    if (std::string(name) == "surface.ply") {
      EXPECT_EQ(back.face_material, s.face_material);
    }
    double worst = 0;
    for (size_t i = 0; i < s.positions.size(); ++i)
      worst = std::max(worst, norm(sub(back.positions[i], s.positions[i])));
    EXPECT_LT(worst, 1e-5);
  }
}

TEST_F(ExportTest, BundlesOnDiskExportTheirDisplacement) {
  const ModelBundle& m = *torus_;
  const fs::path model_dir = dir_ / "model";
  writeModelBundle(model_dir, m);
  const fs::path model_ply = dir_ / "model.ply";
  exportSurface(model_dir, model_ply);
  const TriMesh from_model = loadMesh(model_ply);
  EXPECT_EQ(from_model.faces.size(), displacedSurface(m).faces.size());
  double worst = 0;
  for (const auto& p : from_model.positions) worst = std::max(worst, std::abs(torusDistance(p)));
  EXPECT_LT(worst / kTorusDiagonal, 2e-4);

  // A state eroded uniformly by 0.05 (valid and gutter texels alike).
  StateData state;
  state.step = 3;
  state.info = {{"step", 3}};
  state.displacement = m.displacement;
  for (float& d : state.displacement.data) d += 0.05f;
  state.offset = PlanarImage(m.width, m.height, 1, 0.05f);
  state.eroded_total = PlanarImage(m.width, m.height, 1, 0.05f);
  state.deposited_total = PlanarImage(m.width, m.height, 1, 0.0f);
  const fs::path state_dir = dir_ / "state";
  writeStateBundle(state_dir, m, state, {});
  const fs::path state_obj = dir_ / "state.obj";
  exportSurface(state_dir, state_obj);
  const TriMesh eroded = loadMesh(state_obj);
  double lo = 1e300, hi = -1e300;
  for (const auto& p : eroded.positions) {
    lo = std::min(lo, torusDistance(p));
    hi = std::max(hi, torusDistance(p));
  }
  EXPECT_NEAR(lo, -0.05, 2e-3);
  EXPECT_NEAR(hi, -0.05, 2e-3);
}

/// The bytes of a file.
std::string fileBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST_F(ExportTest, ErodedThroughTexelsBecomeHoles) {
  // The flat patch: texel (x, y) sits at (x, y) * texel in 3D, so the texel a face lies over is
  // its 3D centroid divided by the texel size, rounded (valid texels are 2 .. size - 3).
  const int size = 32;
  const double texel = 0.01;
  const ModelBundle m = testing::flatPatch(size, texel);
  const SurfaceMesh full = displacedSurface(m);
  PlanarImage through(size, size, 1, 0.0f);
  // Nothing marked (and a mark on a gutter texel only): the surface without the mask.
  through.at(0, 0, 5) = 1.0f;
  const SurfaceMesh unmarked = displacedSurface(m, nullptr, {}, &through);
  EXPECT_EQ(unmarked.positions, full.positions);
  EXPECT_EQ(unmarked.normals, full.normals);
  EXPECT_EQ(unmarked.faces, full.faces);
  EXPECT_EQ(unmarked.face_material, full.face_material);

  auto marked = [](int x, int y) {
    return (x >= 10 && x <= 13 && y >= 9 && y <= 12) || (x == 20 && y == 20);
  };
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) through.at(0, x, y) = marked(x, y) ? 0.9f : 0.4f;
  const SurfaceMesh holed = displacedSurface(m, nullptr, {}, &through);
  // The vertices are the full surface's in the same order, less those only dropped faces used;
  // the kept faces are the full list minus the dropped ones, in order.
  const std::vector<uint32_t> at = keptVertices(full, holed);
  ASSERT_EQ(at.size(), full.positions.size());
  ASSERT_EQ(holed.face_material.size(), holed.faces.size());
  EXPECT_TRUE(allVerticesUsed(holed));
  size_t k = 0, dropped = 0, checked = 0, mismatched = 0;
  for (const auto& f : full.faces) {
    const std::array<uint32_t, 3> g{at[f[0]], at[f[1]], at[f[2]]};
    const bool kept = k < holed.faces.size() && holed.faces[k] == g;
    if (kept)
      ++k;
    else
      ++dropped;
    double tx = 0, ty = 0;
    for (uint32_t v : f) {
      tx += full.positions[v][0] / (3 * texel);
      ty += full.positions[v][1] / (3 * texel);
    }
    const bool tie =
        std::abs(tx - std::floor(tx) - 0.5) < 1e-3 || std::abs(ty - std::floor(ty) - 0.5) < 1e-3;
    if (tie) continue;
    ++checked;
    const int x = std::clamp(int(std::lround(tx)), 2, size - 3);
    const int y = std::clamp(int(std::lround(ty)), 2, size - 3);
    if (marked(x, y) == kept) ++mismatched;
  }
  EXPECT_EQ(k, holed.faces.size());  // nothing reordered or added
  EXPECT_EQ(mismatched, 0u) << "of " << checked << " faces";
  EXPECT_GT(checked, full.faces.size() * 3 / 4);  // ties at a texel border are skipped
  // 17 texels' worth of faces (the surface spans size² texels).
  const double faces_per_texel = double(full.faces.size()) / (size * size);
  EXPECT_GT(double(dropped), 0.6 * 17 * faces_per_texel);
  EXPECT_LT(double(dropped), 1.4 * 17 * faces_per_texel);
  EXPECT_EQ(full.faces.size() - holed.faces.size(), dropped);
  // The 4x4 block's inner vertices are gone; the others have the kept faces' normal (+z).
  EXPECT_LT(holed.positions.size(), full.positions.size());
  for (const auto& n : holed.normals) EXPECT_NEAR(n[2], 1.0f, 1e-5f);
  // The holes are open: their rims are boundary edges, and the outer border is one too.
  const Topology t_full = topology(full.faces, full.positions.size());
  const Topology t_holed = topology(holed.faces, holed.positions.size());
  EXPECT_GT(t_holed.bad_edges, t_full.bad_edges);
  // A mask of the wrong size is refused.
  const PlanarImage small(8, 8, 1, 1.0f);
  EXPECT_THROW(displacedSurface(m, nullptr, {}, &small), InputError);
}

TEST_F(ExportTest, TheRimOfAHoleStandsOnTheTexelsThatStand) {
  // The flat patch at depth 0.02, a 4 x 4 block of it eroded through at depth 0.05. Without the
  // mask the vertices beside the block interpolate its depth; with it, the faces left keep the
  // standing surface's depth (z = 0) and their place in the plane.
  const int size = 32;
  const double texel = 0.01;
  const ModelBundle m = testing::flatPatch(size, texel);
  PlanarImage d = m.displacement, through(size, size, 1, 0.0f);
  for (int y = 10; y <= 13; ++y)
    for (int x = 10; x <= 13; ++x) {
      d.at(0, x, y) = 0.05f;
      through.at(0, x, y) = 1.0f;
    }
  const SurfaceMesh whole = displacedSurface(m, &d);
  const SurfaceMesh holed = displacedSurface(m, &d, {}, &through);
  // The vertices kept are the whole surface's, in order (the same base points).
  ASSERT_LT(holed.positions.size(), whole.positions.size());
  EXPECT_TRUE(allVerticesUsed(holed));
  std::vector<uint32_t> at(holed.positions.size());
  {
    size_t j = 0;
    for (size_t i = 0; i < whole.positions.size() && j < at.size(); ++i)
      if (std::abs(whole.positions[i][0] - holed.positions[j][0]) < 1e-9 &&
          std::abs(whole.positions[i][1] - holed.positions[j][1]) < 1e-9)
        at[j++] = uint32_t(i);
    ASSERT_EQ(j, at.size());
  }
  size_t rim = 0;
  for (size_t v = 0; v < holed.positions.size(); ++v) {
    EXPECT_NEAR(holed.positions[v][2], 0.0f, 1e-6f) << "vertex " << v;
    rim += whole.positions[at[v]][2] < -1e-4f;  // pulled into the block without the mask
  }
  EXPECT_GT(rim, 10u);
}

TEST_F(ExportTest, WhatHolesCutOffIsLeftOut) {
  // A ring of eroded-through texels two wide (x, y in 8..15) around an island (10..13) on the
  // flat patch: the island's faces no longer touch the rest and are left out with the ring's,
  // as the simulation lets the piece fall away. With a gap in the ring they stay.
  const int size = 32;
  const double texel = 0.01;
  const ModelBundle m = testing::flatPatch(size, texel);
  const SurfaceMesh full = displacedSurface(m);
  auto islandFaces = [&](const SurfaceMesh& s) {
    size_t inside = 0;
    for (const auto& f : s.faces) {
      double tx = 0, ty = 0;
      for (uint32_t v : f) {
        tx += s.positions[v][0] / (3 * texel);
        ty += s.positions[v][1] / (3 * texel);
      }
      inside += tx > 10 && tx < 13 && ty > 10 && ty < 13;
    }
    return inside;
  };
  ASSERT_GT(islandFaces(full), 10u);
  for (const bool gap : {false, true}) {
    PlanarImage through(size, size, 1, 0.0f);
    for (int y = 8; y <= 15; ++y)
      for (int x = 8; x <= 15; ++x)
        if (x < 10 || x > 13 || y < 10 || y > 13) through.at(0, x, y) = 1.0f;
    if (gap)
      for (int x = 8; x <= 9; ++x)
        for (int y = 11; y <= 12; ++y) through.at(0, x, y) = 0.0f;
    const SurfaceMesh holed = displacedSurface(m, nullptr, {}, &through);
    EXPECT_EQ(islandFaces(holed), gap ? islandFaces(full) : 0u) << "gap " << gap;
    EXPECT_GT(holed.faces.size(), full.faces.size() / 2) << "gap " << gap;
  }
}

TEST_F(ExportTest, StatesExportTheirHolesAndOnlyThem) {
  const ModelBundle& m = *torus_;
  const fs::path model_dir = dir_ / "holes-model";
  writeModelBundle(model_dir, m);
  StateData state;
  state.step = 1;
  state.info = {{"step", 1}};
  state.displacement = m.displacement;
  for (float& d : state.displacement.data) d += 0.01f;
  state.offset = PlanarImage(m.width, m.height, 1, 0.01f);
  state.eroded_total = PlanarImage(m.width, m.height, 1, 0.01f);
  state.deposited_total = PlanarImage(m.width, m.height, 1, 0.0f);
  state.eroded_through = PlanarImage(m.width, m.height, 1, 0.0f);
  const fs::path plain_dir = dir_ / "plain-state";
  writeStateBundle(plain_dir, m, state, {});

  // No texel eroded through: byte for byte the export without a mask (PLY and OBJ).
  for (const char* ext : {".ply", ".obj"}) {
    SCOPED_TRACE(ext);
    const fs::path from_bundle = dir_ / (std::string("plain") + ext);
    const fs::path unmasked = dir_ / (std::string("unmasked") + ext);
    exportSurface(plain_dir, from_bundle);
    writeSurface(displacedSurface(m, &state.displacement), unmasked);
    EXPECT_EQ(fileBytes(from_bundle), fileBytes(unmasked));
  }

  // A patch of valid texels eroded through: the state's export drops faces, the model's not.
  size_t marks = 0;
  for (int y = 100; y < 140 && marks < 60; ++y)
    for (int x = 100; x < 140 && marks < 60; ++x)
      if (m.valid[size_t(y) * m.width + x]) {
        state.eroded_through.at(0, x, y) = 1.0f;
        ++marks;
      }
  ASSERT_EQ(marks, 60u);
  const fs::path holed_dir = dir_ / "holed-state";
  writeStateBundle(holed_dir, m, state, {});
  const fs::path holed_ply = dir_ / "holed.ply";
  exportSurface(holed_dir, holed_ply);
  const SurfaceMesh full = displacedSurface(m, &state.displacement);
  const SurfaceMesh holed = displacedSurface(m, &state.displacement, {}, &state.eroded_through);
  EXPECT_EQ(keptVertices(full, holed).size(), full.positions.size());
  EXPECT_TRUE(allVerticesUsed(holed));
  EXPECT_GT(full.faces.size() - holed.faces.size(), marks);
  EXPECT_LT(full.faces.size() - holed.faces.size(), 4 * marks);
  const fs::path expected_ply = dir_ / "expected-holed.ply";
  writeSurface(holed, expected_ply);
  EXPECT_EQ(fileBytes(holed_ply), fileBytes(expected_ply));
  // The hole's rim is open; away from it the torus stays closed.
  EXPECT_GT(topology(holed.faces, holed.positions.size()).bad_edges, 0u);
  EXPECT_EQ(topology(full.faces, full.positions.size()).bad_edges, 0u);

  const fs::path model_ply = dir_ / "holes-model.ply";
  const fs::path direct_ply = dir_ / "holes-direct.ply";
  exportSurface(model_dir, model_ply);
  writeSurface(displacedSurface(m), direct_ply);
  EXPECT_EQ(fileBytes(model_ply), fileBytes(direct_ply));
}

TEST_F(ExportTest, FoldsAreUntangledAndNothingElseMoves) {
  // A well 0.6 deep on the torus's outer equator, where the base's rays across the tube meet at
  // its centre 0.4 in: the well's floor passes the centre and the surface folds through itself
  // there. The export relaxes the fold until no faces cross, moves no vertex far from the well
  // and keeps the faces.
  const ModelBundle& m = *torus_;
  PlanarImage d = m.displacement;
  for (size_t i = 0; i < d.pixels(); ++i) {
    const double nx = m.original_normal.plane(0)[i];
    if (nx > 0.98 && m.base_position.plane(0)[i] > 1.0f)
      d.data[i] += float(0.6 * std::pow((nx - 0.98) / 0.02, 2.0));
  }
  ExportOptions as_is;
  as_is.untangle = false;
  const SurfaceMesh folded = displacedSurface(m, &d, as_is);
  const size_t crossing = selfIntersections(folded);
  ASSERT_GT(crossing, 20u);
  const SurfaceMesh untangled = displacedSurface(m, &d);
  EXPECT_EQ(untangled.folds.pairs_found, crossing);
  EXPECT_EQ(untangled.folds.pairs_left, 0u);
  EXPECT_EQ(untangled.folds.faces_cut, 0u);  // no holes asked for: nothing is cut
  EXPECT_EQ(selfIntersections(untangled), 0u);
  EXPECT_EQ(untangled.faces, folded.faces);
  ASSERT_EQ(untangled.positions.size(), folded.positions.size());
  size_t moved = 0;
  double longest = 0;
  for (size_t v = 0; v < folded.positions.size(); ++v) {
    const V3 a = folded.positions[v], b = untangled.positions[v];
    const double move = norm(sub(a, b));
    if (move == 0) continue;
    ++moved;
    longest = std::max(longest, move);
    // Only around the well (|y| < 0.3 near x = 1.4, z = 0).
    EXPECT_LT(std::abs(a[1]), 0.3) << "vertex " << v;
    EXPECT_GT(a[0], 0.8) << "vertex " << v;
  }
  EXPECT_EQ(untangled.folds.vertices_moved, moved);
  EXPECT_NEAR(untangled.folds.max_move, longest, 1e-12);
  EXPECT_GT(moved, 10u);
  EXPECT_LT(moved, folded.positions.size() / 50);
  // Without folds nothing changes.
  const SurfaceMesh plain = displacedSurface(m);
  EXPECT_EQ(plain.folds.pairs_found, 0u);
  EXPECT_EQ(plain.positions, displacedSurface(m, nullptr, as_is).positions);
}

TEST_F(ExportTest, WhereSheetsPassThroughEachOtherTheHolesCutThem) {
  // A cap of the sphere (x > 0.2, radius 1) pushed 1.6 inward lands inside-out past the centre,
  // through the band that joins it to the rest: two sheets crossing, which relaxing each sheet
  // cannot undo. Without holes the export says what is left; with a state's holes the crossing
  // faces are cut out as eroded through, and nothing crosses.
  const ModelBundle m = sphereModel(128);
  PlanarImage d = m.displacement, through(m.width, m.height, 1, 0.0f);
  for (size_t i = 0; i < d.pixels(); ++i)
    if (m.original_normal.plane(0)[i] > 0.2f) d.data[i] += 1.6f;
  ExportOptions whole;
  whole.holes = false;
  const SurfaceMesh kept = displacedSurface(m, &d, whole, &through);
  EXPECT_GT(kept.folds.pairs_found, 10u);
  EXPECT_GT(kept.folds.pairs_left, 0u);
  EXPECT_EQ(kept.folds.faces_cut, 0u);
  EXPECT_EQ(selfIntersections(kept), kept.folds.pairs_left);
  // One texel eroded through, on the far side from the cap.
  size_t far = SIZE_MAX;
  for (size_t i = 0; i < m.valid.size() && far == SIZE_MAX; ++i)
    if (m.valid[i] && m.original_normal.plane(0)[i] < -0.9f) far = i;
  ASSERT_NE(far, SIZE_MAX);
  through.data[far] = 1.0f;
  const SurfaceMesh cut = displacedSurface(m, &d, {}, &through);
  EXPECT_EQ(cut.folds.pairs_found, kept.folds.pairs_found);
  EXPECT_EQ(cut.folds.pairs_left, 0u);
  EXPECT_GT(cut.folds.faces_cut, 0u);
  EXPECT_EQ(selfIntersections(cut), 0u);
  // As a file reads back (float positions): still nothing crosses.
  const fs::path file = dir_ / "cut.ply";
  writeSurface(cut, file);
  const TriMesh back = loadMesh(file);
  SurfaceMesh read;
  read.positions = back.positions;
  read.faces = back.faces;
  EXPECT_EQ(read.faces.size(), cut.faces.size());
  EXPECT_EQ(selfIntersections(read), 0u);
  EXPECT_TRUE(allVerticesUsed(cut));
  EXPECT_GT(cut.faces.size(), kept.faces.size() / 2);
}

TEST_F(ExportTest, BadOutputNames) {
  EXPECT_THROW(exportSurface(*torus_, nullptr, dir_ / "surface.stl"), InputError);
  EXPECT_THROW(exportSurface(*torus_, nullptr, dir_ / "no_such_dir" / "surface.ply"), InputError);
  EXPECT_THROW(exportSurface(dir_ / "not_a_bundle", dir_ / "x.ply"), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "surface.stl"));
}

}  // namespace
}  // namespace windworn
