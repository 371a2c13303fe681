// The renderer's CPU side without a GL context: the atlas links, the triangle records, the
// height field and its per-triangle ranges, the entry grid, the appearance maps and the frame
// resolve, on a flat patch (where every answer is known) and a small torus (closed, curved,
// with uv seams).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <glm/gtc/packing.hpp>

#include "atlas_maps.h"
#include "atlas_shading.h"
#include "entry_grid.h"
#include "frame_resolve.h"
#include "height_field.h"
#include "relief_mesh.h"
#include "test_models.h"
#include "windworn/error.h"
#include "windworn/parametric.h"

namespace windworn::render_detail {
namespace {

ModelBundle smallTorus() {
  ParametricOptions o;
  o.shape = "torus";
  o.resolution = 64;
  o.base_vertices = 512;
  return makeParametricModel(o);
}

// Every texel with data is linked to its neighbours on the flat patch (uniform spacing), links
// are symmetric, and mesh mode gets two triangles per 2x2 block.
TEST(AtlasMaps, FlatPatchLinksEverything) {
  const ModelBundle model = testing::flatPatch(24);
  validateModel(model);
  const AtlasMaps atlas = analyseAtlas(model);
  const int W = atlas.width, H = atlas.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      ASSERT_TRUE(atlas.has_data[i]);  // valid, or a seam destination
      EXPECT_EQ(atlas.tile_border[i], 0);
      EXPECT_EQ(bool(atlas.links[i] & kLinkRight), x + 1 < W);
      EXPECT_EQ(bool(atlas.links[i] & kLinkDown), y + 1 < H);
      if (x + 1 < W) {
        EXPECT_TRUE(atlas.links[i + 1] & kLinkLeft);
      }
      if (y + 1 < H) {
        EXPECT_TRUE(atlas.links[i + size_t(W)] & kLinkUp);
      }
    }
  EXPECT_EQ(texelMeshIndices(atlas).size(), size_t(6 * (W - 1) * (H - 1)));
  const ModelBox b = modelBounds(model);
  EXPECT_DOUBLE_EQ(b.diagonal, std::hypot(24 * 0.01, 24 * 0.01));
}

// Flat: one plane, so the records' normals are +z, the bends 0, the heights -d and the ranges
// [d, d] (padded); every texel is owned.
TEST(ReliefGeometry, FlatPatchHeightsAndRanges) {
  const ModelBundle model = testing::flatPatch(24);
  const AtlasMaps atlas = analyseAtlas(model);
  const ModelBox bounds = modelBounds(model);
  const ReliefMesh relief = analyseBaseMesh(model.base_mesh, atlas, model.gutter, bounds.diagonal);
  ASSERT_EQ(relief.records.size(), model.base_mesh.position_indices.size());
  for (size_t t = 0; t < relief.records.size(); ++t) {
    const TriangleRecord& r = relief.records[t];
    const glm::vec3 n = glm::normalize(glm::cross(glm::vec3(r.bary1), glm::vec3(r.bary2)));
    EXPECT_NEAR(n.z, 1.0f, 1e-6f);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(relief.bends[4 * t + size_t(k)], 0.0f);
    EXPECT_GE(r.uv.w, 0.0f);  // overhang
  }
  const HeightField field = buildHeightField(model.base_mesh, atlas, relief);
  for (size_t i = 0; i < atlas.texels(); ++i) {
    ASSERT_GE(field.owner[i], 0) << i;
    EXPECT_NEAR(field.sag[i], 0.0f, 1e-6f);
    EXPECT_NEAR(field.cosb[i], 1.0f, 1e-6f);
  }
  const std::vector<float> d(atlas.texels(), 0.01f);
  Heights h;
  updateHeights(field, atlas, d, bounds.diagonal, h);
  for (const float v : h.height) EXPECT_NEAR(v, -0.01f, 1e-6f);
  EXPECT_NEAR(h.max_face_depth, 0.01f, 1e-6f);
  EXPECT_NEAR(h.march_depth, 0.01f, 1e-6f);
  ASSERT_EQ(h.ranges.size(), 4 * relief.records.size());
  for (size_t t = 0; t < relief.records.size(); ++t) {
    EXPECT_LT(h.ranges[4 * t], 0.01f);
    EXPECT_GT(h.ranges[4 * t + 1], 0.01f);
    EXPECT_NEAR(h.ranges[4 * t + 1] - h.ranges[4 * t], 0.0f, 1e-5f);
    EXPECT_GT(h.ranges[4 * t + 2], 0.0f);           // ring margin
    EXPECT_NEAR(h.ranges[4 * t + 3], 0.0f, 1e-3f);  // slope bound: flat
  }
}

// The surface point a texel's height comes from is the one that projects onto the texel, not
// the one below it along N_B: a flat patch with N_B tilted by 30 degrees and d growing along x
// has P(x) = B(x) - d(x) N_B, which projects onto the plane at x h - d(x) sin; texel y must
// hold the height -d(x) cos of the x that projects onto it (the uncorrected field is off by
// about 3 texels' worth of slope here). The same with the patch 1000 units from the origin,
// where float32 positions carry 6e-5 of rounding: the heights keep their precision.
class LateralHeights : public ::testing::TestWithParam<double> {};

TEST_P(LateralHeights, ComeFromThePointThatProjectsOntoTheTexel) {
  const double h = 0.01, d0 = 0.02, slope = 0.3, s = 0.5, c = std::sqrt(0.75);
  const double z = GetParam();  // the plane's distance from the origin
  ModelBundle model = testing::flatPatch(32, h, d0);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      model.base_normal.at(0, x, y) = float(s);
      model.base_normal.at(2, x, y) = float(c);
      model.base_position.at(2, x, y) = float(z + d0);
    }
  for (auto& p : model.base_mesh.positions) p[2] = float(z + d0);
  model.bbox.min[2] = model.bbox.max[2] = z;
  const AtlasMaps atlas = analyseAtlas(model);
  const ModelBox bounds = modelBounds(model);
  const ReliefMesh relief = analyseBaseMesh(model.base_mesh, atlas, model.gutter, bounds.diagonal);
  const HeightField field = buildHeightField(model.base_mesh, atlas, relief);
  std::vector<float> d(atlas.texels());
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) d[size_t(y) * 32 + size_t(x)] = float(d0 + slope * x * h);
  Heights heights;
  updateHeights(field, atlas, d, bounds.diagonal, heights);
  ASSERT_EQ(heights.source.size(), atlas.texels());
  int checked = 0;
  for (int y = 4; y < 28; ++y)
    for (int x = 2; x < 20; ++x) {
      // x' h - d(x') s = x h  ->  x' = (x + d0 s / h) / (1 - slope s)
      const double xs = (x + d0 * s / h) / (1.0 - slope * s);
      const size_t i = size_t(y) * 32 + size_t(x);
      EXPECT_NEAR(heights.height[i], -c * (d0 + slope * xs * h), 2e-6) << x << "," << y;
      EXPECT_NEAR(heights.source[i].x, xs, 1e-3) << x << "," << y;
      EXPECT_NEAR(heights.source[i].y, y, 1e-3) << x << "," << y;
      ++checked;
    }
  EXPECT_EQ(checked, 24 * 18);
  // The normals the shading reads follow the same points.
  std::vector<glm::vec4> map(atlas.texels());
  for (size_t i = 0; i < map.size(); ++i) map[i] = glm::vec4(float(i % 32), 0, 0, 1);
  resampleAtSource(atlas, heights, map);
  const size_t i = size_t(10) * 32 + 6;
  EXPECT_NEAR(map[i].x, heights.source[i].x, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(ReliefGeometry, LateralHeights, ::testing::Values(0.0, 1000.0));

// The torus: a closed mesh, so every edge has a neighbour that points back; seam edges are
// marked on both sides; the packed uv edges decode to the mesh's; every texel with data has an
// owner and every triangle is listed in the grid cell of its centroid.
TEST(ReliefGeometry, TorusRecordsGridAndOwners) {
  const ModelBundle model = smallTorus();
  validateModel(model);
  const AtlasMaps atlas = analyseAtlas(model);
  const ModelBox bounds = modelBounds(model);
  const BaseMesh& mesh = model.base_mesh;
  const ReliefMesh relief = analyseBaseMesh(mesh, atlas, model.gutter, bounds.diagonal);
  const size_t nt = relief.records.size();
  size_t seams = 0;
  for (size_t t = 0; t < nt; ++t) {
    const TriangleRecord& r = relief.records[t];
    for (int k = 0; k < 3; ++k) {
      const uint32_t o = recordNeighbour(r, k);
      ASSERT_NE(o, kNoNeighbour) << "triangle " << t << " edge " << k;
      int back = -1;
      for (int j = 0; j < 3; ++j)
        if (recordNeighbour(relief.records[o], j) == t) back = j;
      ASSERT_GE(back, 0);
      EXPECT_EQ(recordSeam(r, k), recordSeam(relief.records[o], back));
      seams += recordSeam(r, k);
    }
    const auto& uv = mesh.uvs;
    const auto& ti = mesh.uv_indices[t];
    const glm::vec2 e1 = glm::unpackHalf2x16(r.misc[0]), e2 = glm::unpackHalf2x16(r.misc[1]);
    EXPECT_NEAR(e1.x, uv[ti[1]][0] - uv[ti[0]][0], 1e-3f);
    EXPECT_NEAR(e2.y, uv[ti[2]][1] - uv[ti[0]][1], 1e-3f);
    EXPECT_EQ(r.uv.y, uv[ti[0]][0]);
  }
  EXPECT_GT(seams, 0u);  // the torus's two seams (around the tube, around the axis)

  const HeightField field = buildHeightField(mesh, atlas, relief);
  size_t with_data = 0;
  for (size_t i = 0; i < atlas.texels(); ++i)
    if (atlas.has_data[i]) {
      ++with_data;
      EXPECT_GE(field.owner[i], 0) << i;
    }
  EXPECT_GT(with_data, atlas.texels() / 2);
  Heights h;
  updateHeights(field, atlas, model.displacement.data, bounds.diagonal, h);
  EXPECT_GT(h.max_face_depth, 0.0f);
  EXPECT_LE(h.march_depth, h.max_face_depth);

  const EntryGrid grid = buildEntryGrid(mesh, bounds.diagonal);
  const glm::ivec3 dims(grid.dims);
  ASSERT_EQ(grid.cell_start.size(), size_t(dims.x) * size_t(dims.y) * size_t(dims.z) + 1);
  for (size_t t = 0; t < nt; ++t) {
    glm::vec3 c(0.0f);
    for (int k = 0; k < 3; ++k) {
      const auto& p = mesh.positions[mesh.position_indices[t][size_t(k)]];
      c += glm::vec3(p[0], p[1], p[2]) / 3.0f;
    }
    const glm::ivec3 cell =
        glm::clamp(glm::ivec3(glm::floor((c - grid.origin) / grid.cell)), glm::ivec3(0), dims - 1);
    const size_t id =
        (size_t(cell.z) * size_t(dims.y) + size_t(cell.y)) * size_t(dims.x) + size_t(cell.x);
    const auto begin = grid.triangles.begin() + grid.cell_start[id];
    const auto end = grid.triangles.begin() + grid.cell_start[id + 1];
    EXPECT_NE(std::find(begin, end, uint32_t(t)), end) << "triangle " << t;
  }
}

// Appearance on the flat patch: P = B - d N_B, normals +z, and the albedo of material 0 without
// erosion the same everywhere.
TEST(AtlasShading, FlatPatchSurfaceNormalsAlbedo) {
  const ModelBundle model = testing::flatPatch(24);
  const AtlasMaps atlas = analyseAtlas(model);
  const ModelBox bounds = modelBounds(model);
  PlanarImage d = model.displacement;
  d.data[5] = std::nanf("");  // replaced by d0
  DisplacementMaps maps;
  prepareDisplacement(atlas, d, nullptr, nullptr, nullptr, bounds.diagonal, maps);
  EXPECT_EQ(maps.d[5], model.displacement.data[5]);
  EXPECT_FLOAT_EQ(maps.stats.max_depth, 0.02f);
  EXPECT_THROW(
      prepareDisplacement(atlas, PlanarImage(4, 4, 1), nullptr, nullptr, nullptr, 1.0, maps),
      InputError);
  std::vector<glm::vec3> surface;
  computeSurface(atlas, maps.d, surface);
  std::vector<glm::vec4> normals;
  computeNormals(atlas, surface, normals);
  std::vector<uint8_t> albedo;
  computeAlbedo(atlas, maps, true, false, albedo);
  for (size_t i = 0; i < atlas.texels(); ++i) {
    EXPECT_NEAR(surface[i].z, 0.0f, 1e-7f);  // the patch lies at z = d0 = d
    EXPECT_NEAR(glm::distance(normals[i], glm::vec4(0, 0, 1, 1)), 0.0f, 1e-6f);
    EXPECT_EQ(std::vector<uint8_t>(albedo.begin() + long(4 * i), albedo.begin() + long(4 * i + 4)),
              std::vector<uint8_t>(albedo.begin(), albedo.begin() + 4));
  }
}

// The resolve: a 2x2 supersampled frame of one object sample per block over an opaque
// background averages a quarter of the object colour with the background; depth and normal come
// from the nearest sample; rows are flipped.
TEST(FrameResolve, BoxFilterCompositeAndNearestSample) {
  FramePixels px;
  px.width = 2;
  px.height = 4;  // two output rows
  px.color8.assign(4 * 8, 0);
  px.normal.assign(4 * 8, 0.0f);
  px.depth.assign(8, 1.0f);
  // Bottom-up sample row 0 (= output row 1): one white object sample, depth 0.5.
  for (int c = 0; c < 4; ++c) px.color8[size_t(c)] = 255;
  px.normal[2] = 1.0f;
  px.normal[3] = 1.0f;
  px.depth[0] = 0.5f;
  Background bg;
  bg.kind = Background::Kind::kSolid;
  bg.top = bg.bottom = {0.0f, 0.0f, 0.0f};
  const RenderResult r = resolveFrame(px, 2, bg, {true, true, false}, glm::dmat4(1.0));
  ASSERT_EQ(r.width, 1);
  ASSERT_EQ(r.height, 2);
  EXPECT_EQ(r.rgba[0], 0);   // output row 0: background
  EXPECT_EQ(r.rgba[4], 64);  // (255 * 255 + 127) / (4 * 255) rounds to 64
  EXPECT_EQ(r.coverage[1], 64);
  EXPECT_TRUE(std::isinf(r.depth[0]));
  EXPECT_FLOAT_EQ(r.depth[1], 0.0f);  // identity projection: eye depth -(2 * 0.5 - 1)
  EXPECT_EQ(r.normal[3 + 2], 1.0f);
}

}  // namespace
}  // namespace windworn::render_detail
