// Thin parts on the host (windworn/thin_parts.h): the surface's pieces across seams, the texels
// across a thin part, the clamp that follows the far side, and the walls whose sides met.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "test_models.h"
#include "windworn/bundle.h"
#include "windworn/thin_parts.h"
#include "windworn/uv_raster.h"

namespace windworn {
namespace {

constexpr double kTexel = 0.01;

/// Two charts side by side in a 24 x 12 atlas, each 8 x 8 texels (A: x 2..9, B: x 14..21, rows
/// 2..9), their points one texel apart on a regular grid. `slab`: B lies `depth` under A facing
/// down, texel (14 + k, y) under (2 + k, y), like the two faces of a plate; else B continues A in
/// the plane, texel (14 + k, y) at the grid position 8 + k. With `seam`, the gutter columns
/// between them (x 10 and 13) sample the chart across: x 10 (right of A's x 9) takes B's x 14,
/// x 13 (left of B's x 14) takes A's x 9, as the atlas's seam table does for an edge the two
/// charts share in the plane.
ModelBundle twoCharts(bool seam, bool slab, double depth = 0.05) {
  ModelBundle m = allocateModel(24, 12, 2);
  m.bbox = {{0.0, 0.0, -depth}, {0.2, 0.1, 0.0}};
  auto set = [&](int x, int y, double px, double py, double pz, double nz) {
    m.base_position.at(0, x, y) = float(px);
    m.base_position.at(1, x, y) = float(py);
    m.base_position.at(2, x, y) = float(pz);
    m.base_normal.at(2, x, y) = float(nz);
    m.surface_derivatives.at(0, x, y) = float(kTexel);
    m.surface_derivatives.at(4, x, y) = float(kTexel);
    m.thickness.at(0, x, y) = slab ? float(depth) : kUnknownThickness;
  };
  for (int y = 2; y < 10; ++y)
    for (int k = 0; k < 8; ++k) {
      set(2 + k, y, k * kTexel, y * kTexel, 0.0, 1.0);
      if (slab)
        set(14 + k, y, k * kTexel, y * kTexel, -depth, -1.0);
      else
        set(14 + k, y, (8 + k) * kTexel, y * kTexel, 0.0, 1.0);
      m.valid[size_t(y) * 24 + size_t(2 + k)] = 1;
      m.valid[size_t(y) * 24 + size_t(14 + k)] = 1;
    }
  if (seam)
    for (int y = 2; y < 10; ++y) {
      SeamEntry a, b;
      a.dst = uint32_t(y * 24 + 10);
      a.src[0] = a.src[1] = a.src[2] = a.src[3] = uint32_t(y * 24 + 14);
      a.weight[0] = 1.0f;
      b.dst = uint32_t(y * 24 + 13);
      b.src[0] = b.src[1] = b.src[2] = b.src[3] = uint32_t(y * 24 + 9);
      b.weight[0] = 1.0f;
      m.seams.push_back(a);
      m.seams.push_back(b);
    }
  return m;
}

size_t at(int x, int y) {
  return size_t(y) * 24 + size_t(x);
}

size_t countValue(const std::vector<float>& v, float value) {
  size_t c = 0;
  for (float x : v) c += x == value;
  return c;
}

TEST(SurfacePieces, AnIslandInsideARingFallsAway) {
  const ModelBundle m = twoCharts(true, false);
  const SurfacePieces pieces(m);
  EXPECT_EQ(pieces.modelPieces(), 1u);  // the seam joins the charts
  std::vector<float> through(m.valid.size(), 0.0f);
  // A ring of eroded-through texels around A's 2 x 2 centre (x 5..6, y 5..6).
  for (int y = 4; y <= 7; ++y)
    for (int x = 4; x <= 7; ++x)
      if (x == 4 || x == 7 || y == 4 || y == 7) through[at(x, y)] = kThroughEroded;
  const std::vector<float> ring = through;
  EXPECT_EQ(pieces.dropDetached(through), 4u);
  for (int y = 5; y <= 6; ++y)
    for (int x = 5; x <= 6; ++x) EXPECT_EQ(through[at(x, y)], kThroughDetached);
  EXPECT_EQ(countValue(through, kThroughEroded), countValue(ring, kThroughEroded));
  EXPECT_EQ(countValue(through, kThroughDetached), 4u);

  // One texel of the ring left standing: the centre hangs on by it (diagonal neighbours count).
  std::vector<float> open = ring;
  open[at(7, 7)] = 0.0f;
  EXPECT_EQ(pieces.dropDetached(open), 0u);
  EXPECT_EQ(open, [&] {
    std::vector<float> r = ring;
    r[at(7, 7)] = 0.0f;
    return r;
  }());
}

TEST(SurfacePieces, SeamsCarryTheConnectionToTheChartAcross) {
  // A cut through chart A at x 7 leaves 5 columns left of it and 2 right of it. Across the seam
  // the 2 columns hold on to chart B (8 columns): the 5 fall away. Without the seam the charts
  // are two separate objects, each keeping its larger piece: then the 2 columns fall away.
  for (const bool seam : {true, false}) {
    const ModelBundle m = twoCharts(seam, false);
    const SurfacePieces pieces(m);
    EXPECT_EQ(pieces.modelPieces(), seam ? 1u : 2u);
    std::vector<float> through(m.valid.size(), 0.0f);
    for (int y = 2; y < 10; ++y) through[at(7, y)] = kThroughEroded;
    const size_t dropped = pieces.dropDetached(through);
    EXPECT_EQ(dropped, seam ? 5u * 8u : 2u * 8u) << "seam " << seam;
    const int fallen_x = seam ? 2 : 8, standing_x = seam ? 8 : 2;
    EXPECT_EQ(through[at(fallen_x, 5)], kThroughDetached) << "seam " << seam;
    EXPECT_EQ(through[at(standing_x, 5)], 0.0f) << "seam " << seam;
    EXPECT_EQ(through[at(16, 5)], 0.0f) << "seam " << seam;  // chart B stands either way
  }
}

TEST(SurfacePieces, SeparateObjectsOfOneModelAllStand) {
  const ModelBundle m = twoCharts(false, false);
  const SurfacePieces pieces(m);
  std::vector<float> through(m.valid.size(), 0.0f);
  EXPECT_EQ(pieces.dropDetached(through), 0u);
  // Chart A almost gone: its last texel is still the largest piece of its object.
  for (int y = 2; y < 10; ++y)
    for (int x = 2; x < 10; ++x) through[at(x, y)] = kThroughEroded;
  through[at(9, 9)] = 0.0f;
  EXPECT_EQ(pieces.dropDetached(through), 0u);
  EXPECT_EQ(through[at(9, 9)], 0.0f);
}

std::vector<uint32_t> marked(const std::vector<float>& through) {
  std::vector<uint32_t> m;
  for (size_t i = 0; i < through.size(); ++i)
    if (through[i] != 0.0f) m.push_back(uint32_t(i));
  return m;
}

TEST(SurfacePieces, StrandsBreakOffAndCornersRoundByOneTexel) {
  // A 20 x 20 patch (texels 2..21, clamped gutters) with holes away from its border.
  const ModelBundle m = testing::flatPatch(24);
  const SurfacePieces pieces(m);
  auto hole = [&](int x0, int x1, int y0, int y1, std::vector<float>& through) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) through[at(x, y)] = kThroughEroded;
  };
  // A square hole with a strand one texel wide across it (row 10): the strand breaks off texel
  // by texel, its ends last (each held by the rim and what is left of the strand); a straight
  // rim holds (five neighbours each), and so do the rim's corners around the hole (seven).
  std::vector<float> strand(m.valid.size(), 0.0f);
  hole(6, 15, 6, 15, strand);
  for (int x = 6; x <= 15; ++x) strand[at(x, 10)] = 0.0f;
  EXPECT_EQ(pieces.peelStrands(strand, marked(strand)), 10u);
  for (int x = 6; x <= 15; ++x) EXPECT_EQ(strand[at(x, 10)], kThroughDetached) << x;
  EXPECT_EQ(strand[at(5, 10)], 0.0f);
  EXPECT_EQ(strand[at(5, 5)], 0.0f);

  // An L-shaped hole: the material's corner inside the L, held by three, breaks off; the texels
  // beside it, held by four, do not.
  std::vector<float> corner(m.valid.size(), 0.0f);
  hole(12, 17, 6, 17, corner);
  hole(6, 17, 12, 17, corner);
  EXPECT_EQ(pieces.peelStrands(corner, marked(corner)), 1u);
  EXPECT_EQ(corner[at(11, 11)], kThroughDetached);
  EXPECT_EQ(corner[at(10, 11)], 0.0f);
  // Only the texels around those listed as changed are looked at.
  std::vector<float> unlisted(m.valid.size(), 0.0f);
  hole(12, 17, 6, 17, unlisted);
  hole(6, 17, 12, 17, unlisted);
  EXPECT_EQ(pieces.peelStrands(unlisted, {uint32_t(at(17, 17))}), 0u);
}

/// A flat patch of side 0.4 at `size` valid texels per side, with a square hole
/// [0.1, 0.3)^2 crossed by two horizontal strips of standing surface: one 0.03 wide
/// (y in [0.13, 0.16)) and one 0.08 wide (y in [0.19, 0.27)). Positions are texel centres.
struct StripPatch {
  ModelBundle model;
  std::vector<float> through;
  double texel = 0;
  int size = 0;
  size_t at(double x, double y) const {
    const int tx = 2 + int(std::lround(x / texel)), ty = 2 + int(std::lround(y / texel));
    return size_t(ty) * size_t(size + 4) + size_t(tx);
  }
};

StripPatch stripPatch(int size) {
  StripPatch p;
  p.size = size;
  p.texel = 0.4 / size;
  p.model = testing::flatPatch(size + 4, p.texel);
  p.through.assign(p.model.valid.size(), 0.0f);
  auto inside = [](double v, double lo, double hi) { return v > lo - 1e-9 && v < hi - 1e-9; };
  for (int ty = 0; ty < size; ++ty)
    for (int tx = 0; tx < size; ++tx) {
      const double x = tx * p.texel, y = ty * p.texel;
      const bool hole = inside(x, 0.1, 0.3) && inside(y, 0.1, 0.3) && !inside(y, 0.13, 0.16) &&
                        !inside(y, 0.19, 0.27);
      if (hole) p.through[p.at(x, y)] = kThroughEroded;
    }
  return p;
}

TEST(SurfacePieces, StripsNarrowerThanTheWidthBreakOffAtEveryResolution) {
  // Opening by a disc 0.046 across: the strip 0.03 wide goes, the one 0.08 wide and the rim
  // around the hole stay, the same at 40 and 80 texels across the patch.
  size_t marked[2] = {0, 0};
  for (int r = 0; r < 2; ++r) {
    StripPatch p = stripPatch(40 << r);
    const SurfacePieces pieces(p.model);
    std::vector<float> through = p.through;
    marked[r] = pieces.openStrips(through, 0.046);
    for (double x : {0.12, 0.2, 0.27}) {
      EXPECT_EQ(through[p.at(x, 0.145)], kThroughDetached) << r << " " << x;
      EXPECT_EQ(through[p.at(x, 0.23)], 0.0f) << r << " " << x;
    }
    // The rim: straight edges stay where they are, on every side of the hole.
    for (double v : {0.12, 0.2, 0.28}) {
      EXPECT_EQ(through[p.at(0.1 - p.texel, v)], 0.0f) << r << " " << v;
      EXPECT_EQ(through[p.at(0.3, v)], 0.0f) << r << " " << v;
      EXPECT_EQ(through[p.at(v, 0.1 - p.texel)], 0.0f) << r << " " << v;
      EXPECT_EQ(through[p.at(v, 0.3)], 0.0f) << r << " " << v;
    }
    // Nothing but the thin strip is marked, and what was marked before stays so.
    for (size_t i = 0; i < through.size(); ++i) {
      if (p.through[i] != 0.0f) {
        EXPECT_EQ(through[i], p.through[i]);
      } else if (through[i] != 0.0f) {
        const double y = double(i / size_t(p.size + 4) - 2) * p.texel;
        EXPECT_TRUE(y > 0.13 - 1e-9 && y < 0.16 - 1e-9) << r << " " << i;
      }
    }
    // Idempotent: the opening of an opening is itself.
    std::vector<float> again = through;
    EXPECT_EQ(pieces.openStrips(again, 0.046), 0u) << r;
    EXPECT_EQ(again, through);
    // A disc narrower than the thin strip keeps it.
    std::vector<float> narrow = p.through;
    pieces.openStrips(narrow, 0.02);
    EXPECT_EQ(narrow[p.at(0.2, 0.145)], 0.0f) << r;
  }
  // The same area breaks off (the thin strip, rounded ends aside): four times the texels at
  // twice the resolution.
  const double ratio = double(marked[1]) / (4.0 * double(marked[0]));
  EXPECT_NEAR(ratio, 1.0, 0.2) << marked[0] << " " << marked[1];
  // At 40 texels: the thin strip's 20 x 3 texels but for its ends by the rims, nothing else.
  EXPECT_GE(marked[0], 15u * 3u);
  EXPECT_LE(marked[0], 20u * 3u);
}

/// A quarter cylinder of radius 1 (axis z, angles 0..pi/2, z in [0, 1]) as an 8 x 2-quad base
/// mesh with radial vertex normals, one chart over uv [0.125, 0.875]^2 of a size x size atlas,
/// its maps baked the way the preprocess bakes them: B the triangle's interpolation, N_B the
/// normalized interpolation of the vertex normals. Valid: the texels the triangles cover.
ModelBundle quarterCylinder(int size) {
  ModelBundle m = allocateModel(size, size, 2);
  m.bbox = {{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
  const int na = 8, nz = 2;
  BaseMesh& mesh = m.base_mesh;
  for (int j = 0; j <= nz; ++j)
    for (int i = 0; i <= na; ++i) {
      const double a = 0.5 * 3.14159265358979 * i / na;
      mesh.positions.push_back({float(std::cos(a)), float(std::sin(a)), float(double(j) / nz)});
      mesh.normals.push_back({float(std::cos(a)), float(std::sin(a)), 0.0f});
      mesh.uvs.push_back({float(0.125 + 0.75 * i / na), float(0.125 + 0.75 * j / nz)});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (na + 1) + i); };
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < na; ++i) {
      const std::array<uint32_t, 3> t0 = {id(i, j), id(i + 1, j), id(i + 1, j + 1)};
      const std::array<uint32_t, 3> t1 = {id(i, j), id(i + 1, j + 1), id(i, j + 1)};
      for (const auto& t : {t0, t1}) {
        mesh.position_indices.push_back(t);
        mesh.uv_indices.push_back(t);
      }
    }
  for (size_t f = 0; f < mesh.position_indices.size(); ++f) {
    const auto& t = mesh.position_indices[f];
    double tx[3], ty[3];
    for (int k = 0; k < 3; ++k) {
      tx[k] = uvToTexel(mesh.uvs[t[size_t(k)]][0], size);
      ty[k] = uvToTexel(mesh.uvs[t[size_t(k)]][1], size);
    }
    rasterizeTriangle(tx, ty, size, size, [&](int x, int y, const std::array<double, 3>& b) {
      double p[3] = {0, 0, 0}, nb[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) {
          p[c] += b[size_t(k)] * mesh.positions[t[size_t(k)]][size_t(c)];
          nb[c] += b[size_t(k)] * mesh.normals[t[size_t(k)]][size_t(c)];
        }
      const double len = std::sqrt(nb[0] * nb[0] + nb[1] * nb[1] + nb[2] * nb[2]);
      for (int c = 0; c < 3; ++c) {
        m.base_position.at(c, x, y) = float(p[c]);
        m.base_normal.at(c, x, y) = float(nb[c] / len);
      }
      m.valid[size_t(y) * size_t(size) + size_t(x)] = 1;
    });
  }
  return m;
}

TEST(FocalDepths, TheBaseMeshsRaysCrossAtTheSameDepthAtEveryResolution) {
  // The radial normals' rays meet on the axis: at each base vertex, at depth 1. Central
  // differences over a texel straddle the chords' kinks, where the depth along the normal to
  // the axis (|B| <= 1) turns; the base triangles' own derivatives do not.
  for (int size : {64, 128, 256}) {
    const ModelBundle m = quarterCylinder(size);
    const std::vector<double> focal = focalDepths(m);
    size_t checked = 0;
    for (size_t i = 0; i < focal.size(); ++i) {
      if (!m.valid[i]) {
        EXPECT_TRUE(std::isnan(focal[i]));
        continue;
      }
      EXPECT_NEAR(focal[i], 1.0, 1e-4) << size << " " << i;
      ++checked;
    }
    EXPECT_GT(checked, size_t(size * size / 3));
  }
  // Where the maps are not the base mesh's interpolation (here: a block of texels on a cylinder
  // of radius 2, as analytic maps would have it), the texels keep the central differences of
  // the maps, and the rays cross at twice the depth there.
  ModelBundle m = quarterCylinder(64);
  for (int y = 28; y <= 36; ++y)
    for (int x = 28; x <= 36; ++x)
      for (int c = 0; c < 2; ++c) m.base_position.at(c, x, y) *= 2.0f;
  const std::vector<double> focal = focalDepths(m);
  EXPECT_NEAR(focal[size_t(32) * 64 + 32], 2.0, 0.02);
  EXPECT_NEAR(focal[size_t(32) * 64 + 40], 1.0, 1e-4);
}

TEST(OppositeTexels, PairTheTwoFacesOfAPlate) {
  const ModelBundle m = twoCharts(false, true);
  const OppositeTexels opposite = findOppositeTexels(m);
  EXPECT_EQ(opposite.paired, 2u * 64u);
  for (int y = 2; y < 10; ++y)
    for (int k = 0; k < 8; ++k) {
      EXPECT_EQ(opposite.texel[at(2 + k, y)], at(14 + k, y));
      EXPECT_EQ(opposite.texel[at(14 + k, y)], at(2 + k, y));
      EXPECT_FLOAT_EQ(opposite.facing[at(2 + k, y)], 1.0f);
    }

  // Thicker than the plate: the exit lies in the air, nothing is paired.
  ModelBundle thick = twoCharts(false, true);
  for (float& t : thick.thickness.data) t = 0.5f;
  EXPECT_EQ(findOppositeTexels(thick).paired, 0u);
  // The far face turned the same way: A's exits land on B's texels, which do not face back
  // (and B's exits, below B, find nothing).
  ModelBundle same = twoCharts(false, true);
  for (int y = 2; y < 10; ++y)
    for (int k = 0; k < 8; ++k) same.base_normal.at(2, 14 + k, y) = 1.0f;
  EXPECT_EQ(findOppositeTexels(same).paired, 0u);
}

TEST(ThinPartClamp, FollowsTheFarSideAndClosesTheWallWhereTheSidesMet) {
  const double t = 0.05;
  const ModelBundle m = twoCharts(false, true, t);
  const OppositeTexels opposite = findOppositeTexels(m);
  const size_t n = m.valid.size();
  ThinPartLimits limits;
  limits.thickness = m.thickness.data;
  limits.cut.assign(n, kUnknownThickness);
  limits.cut[at(3, 3)] = 0.02f;  // the rays cross shallow under this one texel
  std::vector<float> offset(n, 0.0f), clamp;

  // Nothing eroded yet: each side may go on until a quarter of the plate is left.
  thinPartClamp(limits, opposite, offset, clamp);
  EXPECT_NEAR(clamp[at(5, 5)], 2 * (1 - kWallBreak) * t, 1e-7);
  EXPECT_FLOAT_EQ(clamp[at(3, 3)], 0.02f);
  // The far side eroded by 0.01 (and one far texel gained soil, which does not count).
  offset[at(17, 5)] = 0.01f;
  offset[at(18, 5)] = -0.01f;
  thinPartClamp(limits, opposite, offset, clamp);
  EXPECT_NEAR(clamp[at(5, 5)], 2 * ((1 - kWallBreak) * t - 0.01), 1e-7);
  EXPECT_NEAR(clamp[at(6, 5)], 2 * (1 - kWallBreak) * t, 1e-7);
  // A texel with no far side stops in the middle, as before.
  thinPartClamp(limits, OppositeTexels{}, offset, clamp);
  EXPECT_FLOAT_EQ(clamp[at(5, 5)], float(t));

  // Texel (5, 5) reached the far side, (3, 3) the crossing of its rays, (6, 6) was through
  // before: only the far side of (5, 5) opens with it.
  thinPartClamp(limits, opposite, offset, clamp);
  std::vector<float> before(n, 0.0f), through(n, 0.0f);
  before[at(6, 6)] = through[at(6, 6)] = kThroughEroded;
  through[at(5, 5)] = kThroughEroded;
  through[at(3, 3)] = kThroughEroded;
  EXPECT_EQ(closeMetWalls(limits, opposite, clamp, before, through), 1u);
  EXPECT_EQ(through[at(17, 5)], kThroughEroded);
  EXPECT_EQ(through[at(15, 3)], 0.0f);
  EXPECT_EQ(through[at(18, 6)], 0.0f);
  EXPECT_EQ(countValue(through, kThroughEroded), 4u);

  // The faces' grids differ, so the pairing need not be one to one: a far texel whose own
  // opposite is elsewhere, but which is the opposite of (5, 5), opens with it too.
  OppositeTexels skew = opposite;
  skew.texel[at(16, 4)] = uint32_t(at(5, 5));
  skew.facing[at(16, 4)] = 1.0f;
  indexOpposites(skew);
  std::vector<float> skewed(n, 0.0f);
  skewed[at(5, 5)] = kThroughEroded;
  EXPECT_EQ(closeMetWalls(limits, skew, clamp, std::vector<float>(n, 0.0f), skewed), 2u);
  EXPECT_EQ(skewed[at(17, 5)], kThroughEroded);
  EXPECT_EQ(skewed[at(16, 4)], kThroughEroded);
}

}  // namespace
}  // namespace windworn
