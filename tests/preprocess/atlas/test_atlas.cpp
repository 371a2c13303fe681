// Tests of the atlas and bake stages (preprocess/atlas/, windworn/atlas.h) on inputs
// built here: a fine icosphere, a bumpy sphere and a torus as originals, coarse outward-offset
// versions as bases (checked to enclose the original). Checks: one-to-one charts (no flipped
// uv triangle, no overlap anywhere in the atlas), uniform texel density across charts, seam
// table invariants (valid taps, unit weights, partner reproduces the gutter's surface point),
// stencil closure, S = B - d0 N_B on the original, outward S_u x S_v, the base mesh's uvs and
// welding, quality at 1024^2 (hit fraction, Hausdorff, height-field violations), seams
// invisible to the curvature of a sphere, materials, holes, determinism and bad input. Thickness:
// the sphere's chords, the tube diameter of the torus, the box exits of a cube read from an OFF
// file (the edge length at face centres), unknown where rays escape through a hole.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "temp_dir.h"
#include "test_meshes.h"
#include "test_vec.h"
#include "windworn/atlas.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/mesh_types.h"
#include "windworn/uv_raster.h"

namespace windworn {
namespace {

using testing::icosphere;
using testing::len;
using testing::pixel;
using testing::surfaceAt;
using testing::unit;
using testing::V3;

constexpr double kPi = std::numbers::pi;

V3 vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// ---------------------------------------------------------------------------------------------
// Test meshes.

/// Orients every face so that its normal points away from `inside(centroid)`.
template <class Inside>
void orientOutward(TriMesh& m, const Inside& inside) {
  for (auto& f : m.faces) {
    const V3 a = vec(m.positions[f[0]]), b = vec(m.positions[f[1]]), c = vec(m.positions[f[2]]);
    const V3 centroid = (1.0 / 3.0) * (a + b + c);
    if (dot(cross(b - a, c - a), centroid - inside(centroid)) < 0) std::swap(f[1], f[2]);
  }
}

/// A star-shaped bumpy sphere: radius r(n) along each icosphere direction n.
double bumpyRadius(V3 n) {
  return 1.0 + 0.06 * std::sin(3.0 * n.x + 1.0) * std::sin(2.0 * n.y + 0.5) * std::cos(2.5 * n.z);
}
TriMesh bumpySphere(int levels) {
  TriMesh m = icosphere(levels, 1.0);
  for (auto& p : m.positions) {
    const V3 n = unit(vec(p));
    const double r = bumpyRadius(n);
    p = {r * n.x, r * n.y, r * n.z};
  }
  orientOutward(m, [](V3) { return V3{}; });
  return m;
}

/// A base for a star-shaped original: the icosphere of `levels` with every vertex pushed out
/// along its direction until all faces (sampled) lie outside `radius(direction)` by `margin`.
template <class Radius>
TriMesh starBase(int levels, const Radius& radius, double margin) {
  TriMesh base = icosphere(levels, 1.0);
  std::vector<double> scale(base.positions.size());
  for (size_t v = 0; v < base.positions.size(); ++v)
    scale[v] = radius(unit(vec(base.positions[v]))) + margin;
  for (int iter = 0; iter < 100; ++iter) {
    bool ok = true;
    for (const auto& f : base.faces) {
      V3 q[3];
      for (int k = 0; k < 3; ++k)
        q[k] = scale[f[size_t(k)]] * unit(vec(base.positions[f[size_t(k)]]));
      double worst = 1e9;
      for (int a = 0; a <= 8; ++a)
        for (int b = 0; a + b <= 8; ++b) {
          const V3 x = (a / 8.0) * q[0] + (b / 8.0) * q[1] + ((8 - a - b) / 8.0) * q[2];
          worst = std::min(worst, len(x) - radius(unit(x)) - margin);
        }
      if (worst < 0) {
        ok = false;
        for (const uint32_t v : f) scale[v] *= 1.0 + std::max(-worst, 1e-4);
      }
    }
    if (ok) break;
  }
  for (size_t v = 0; v < base.positions.size(); ++v) {
    const V3 n = unit(vec(base.positions[v]));
    base.positions[v] = {scale[v] * n.x, scale[v] * n.y, scale[v] * n.z};
  }
  return base;
}

constexpr double kTorusR = 1.0, kTorusr = 0.4;
V3 tubeCentre(V3 p) {
  const double r = std::hypot(p.x, p.y);
  return {kTorusR * p.x / r, kTorusR * p.y / r, 0.0};
}
TriMesh torusMesh(int nu, int nv, double R, double r) {
  TriMesh m;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double phi = 2 * kPi * i / nu, theta = 2 * kPi * j / nv;
      m.positions.push_back({(R + r * std::cos(theta)) * std::cos(phi),
                             (R + r * std::cos(theta)) * std::sin(phi), r * std::sin(theta)});
    }
  auto id = [&](int i, int j) { return uint32_t(((j + nv) % nv) * nu + ((i + nu) % nu)); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  orientOutward(m, tubeCentre);
  return m;
}
/// A coarse torus enclosing the analytic torus (R, r): its tube radius grown until every face
/// sample lies outside by `margin`.
TriMesh torusBase(int nu, int nv, double margin) {
  double rb = kTorusr + margin;
  for (int iter = 0; iter < 100; ++iter) {
    const TriMesh b = torusMesh(nu, nv, kTorusR, rb);
    double worst = 1e9;
    for (const auto& f : b.faces)
      for (int a = 0; a <= 6; ++a)
        for (int c = 0; a + c <= 6; ++c) {
          const V3 x = (a / 6.0) * vec(b.positions[f[0]]) + (c / 6.0) * vec(b.positions[f[1]]) +
                       ((6 - a - c) / 6.0) * vec(b.positions[f[2]]);
          worst = std::min(worst, len(x - tubeCentre(x)) - kTorusr - margin);
        }
    if (worst >= 0) return b;
    rb += -worst + 1e-5;
  }
  return torusMesh(nu, nv, kTorusR, rb);
}

double sphereDistance(V3 p) {
  return len(p) - 1.0;
}

// ---------------------------------------------------------------------------------------------
// Invariants every atlas satisfies.

/// Per texel-centre sample points (2 x 2 per texel, off the lattice) covered by more than one
/// base-mesh uv triangle (strictly inside), and uv triangles with non-positive area.
void countOverlapsAndFlips(const ModelBundle& m, size_t& overlaps, size_t& flips) {
  const int W = m.width, H = m.height, S = 2;
  std::vector<uint8_t> count(size_t(W * S) * (H * S), 0);
  overlaps = flips = 0;
  const BaseMesh& bm = m.base_mesh;
  for (const auto& t : bm.uv_indices) {
    double x[3], y[3];
    for (int k = 0; k < 3; ++k) {
      x[k] = double(bm.uvs[t[size_t(k)]][0]) * W * S;
      y[k] = double(bm.uvs[t[size_t(k)]][1]) * H * S;
    }
    const double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (!(area > 0)) {
      ++flips;
      continue;
    }
    const int x0 = std::max(0, int(std::floor(std::min({x[0], x[1], x[2]}))));
    const int x1 = std::min(W * S - 1, int(std::ceil(std::max({x[0], x[1], x[2]}))));
    const int y0 = std::max(0, int(std::floor(std::min({y[0], y[1], y[2]}))));
    const int y1 = std::min(H * S - 1, int(std::ceil(std::max({y[0], y[1], y[2]}))));
    for (int j = y0; j <= y1; ++j)
      for (int i = x0; i <= x1; ++i) {
        const double px = i + 0.37, py = j + 0.61;  // generic offsets: never on an edge
        const double b1 = ((px - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (py - y[0])) / area;
        const double b2 = ((x[1] - x[0]) * (py - y[0]) - (px - x[0]) * (y[1] - y[0])) / area;
        if (b1 > 1e-9 && b2 > 1e-9 && 1 - b1 - b2 > 1e-9) {
          uint8_t& c = count[size_t(j) * (W * S) + i];
          if (c == 1) ++overlaps;
          c = uint8_t(std::min(c + 1, 2));
        }
      }
  }
}

struct SeamStats {
  size_t entries = 0;
  double worst_texels = 0, mean_texels = 0;  // partner mismatch in the partner's texel size
};

/// Seam table and stencil closure: one entry per gutter texel, taps valid with weights summing
/// to 1, the partner reproduces the gutter's S (within `tolerance` texels of the partner's
/// grid, max(|S_u|, |S_v|) at its heaviest tap: dropping the non-valid bilinear taps moves the
/// interpolated point by up to a texel diagonal, sqrt(2) |S_u + S_v| <= 2 max(|S_u|, |S_v|);
/// the mean within a quarter texel), every valid texel's 8 neighbours are valid or seam-fed,
/// empty texels hold no data.
SeamStats expectSeamInvariants(const ModelBundle& m, double tolerance = 2.0) {
  SeamStats st;
  const int W = m.width;
  const size_t n = size_t(W) * m.height;
  std::vector<int> seam_of(n, -1);
  double sum = 0;
  for (size_t k = 0; k < m.seams.size(); ++k) {
    const SeamEntry& e = m.seams[k];
    EXPECT_LT(e.dst, n);
    if (e.dst >= n) continue;
    EXPECT_EQ(seam_of[e.dst], -1) << "two entries for texel " << e.dst;
    seam_of[e.dst] = int(k);
    EXPECT_FALSE(m.valid[e.dst]) << "seam entry for a valid texel";
    double wsum = 0;
    V3 rebuilt{};
    int heaviest = 0;
    for (int t = 0; t < 4; ++t) {
      EXPECT_LT(e.src[t], n);
      EXPECT_GE(e.weight[t], 0.0f);
      if (e.weight[t] > e.weight[heaviest]) heaviest = t;
      if (e.weight[t] == 0) continue;
      EXPECT_TRUE(m.valid[e.src[t]]) << "tap reads a non-valid texel";
      wsum += e.weight[t];
      rebuilt = rebuilt + double(e.weight[t]) * surfaceAt(m, e.src[t]);
    }
    EXPECT_NEAR(wsum, 1.0, 1e-6);
    const size_t h = e.src[heaviest];
    const double texel =
        std::max(len(pixel(m.surface_derivatives, h, 0)), len(pixel(m.surface_derivatives, h, 3)));
    const double err = len(rebuilt - surfaceAt(m, e.dst)) / texel;
    st.worst_texels = std::max(st.worst_texels, err);
    sum += err;
  }
  st.entries = m.seams.size();
  st.mean_texels = st.entries ? sum / double(st.entries) : 0.0;
  EXPECT_LT(st.worst_texels, tolerance);
  EXPECT_LT(st.mean_texels, 0.25);
  size_t unclosed = 0, stray = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) {
        if (seam_of[idx] < 0 &&
            (m.displacement.plane(0)[idx] != 0.0f || m.base_position.plane(0)[idx] != 0.0f))
          ++stray;
        continue;
      }
      if (x == 0 || y == 0 || x + 1 == W || y + 1 == m.height) {
        ++unclosed;
        continue;
      }
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t nb = size_t(y + dy) * W + (x + dx);
          if (!m.valid[nb] && seam_of[nb] < 0) ++unclosed;
        }
    }
  EXPECT_EQ(unclosed, 0u) << "valid texels with a neighbour that has no data";
  EXPECT_EQ(stray, 0u) << "empty texels holding data";
  return st;
}

/// S = B - d0 N_B lies on the original (distance function `dist`), d0 in [0, max], unit
/// normals, S_u x S_v outward (along N_B and the original normal), and the stored derivatives
/// agree with differences of the float maps.
template <class Dist>
void expectSurface(const ModelBundle& m, const Dist& dist, double tolerance) {
  const int W = m.width;
  size_t off = 0, bad_d = 0, bad_normal = 0, inverted = 0, bad_derivative = 0, valid = 0;
  double worst = 0;
  for (int y = 1; y + 1 < m.height; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) continue;
      ++valid;
      const V3 s = surfaceAt(m, idx);
      const double e = std::abs(dist(s));
      worst = std::max(worst, e);
      off += e > tolerance;
      const float d0 = m.displacement.plane(0)[idx];
      bad_d += !(d0 >= 0.0f && d0 <= m.max_displacement);
      const V3 nb = pixel(m.base_normal, idx), no = pixel(m.original_normal, idx);
      bad_normal += std::abs(len(nb) - 1) > 1e-5 || std::abs(len(no) - 1) > 1e-5;
      const V3 su = pixel(m.surface_derivatives, idx, 0), sv = pixel(m.surface_derivatives, idx, 3);
      const V3 c = cross(su, sv);
      inverted += dot(c, nb) <= 0 || dot(c, no) <= 0;
      const V3 fu = 0.5 * (surfaceAt(m, idx + 1) - surfaceAt(m, idx - 1));
      const V3 fv = 0.5 * (surfaceAt(m, idx + W) - surfaceAt(m, idx - W));
      bad_derivative +=
          len(fu - su) > 1e-4 * len(su) + 1e-6 || len(fv - sv) > 1e-4 * len(sv) + 1e-6;
    }
  std::printf("surface: %zu valid texels, worst |dist(S)| %.2e\n", valid, worst);
  EXPECT_EQ(off, 0u) << "texels whose S is off the original (worst " << worst << ")";
  EXPECT_EQ(bad_d, 0u);
  EXPECT_EQ(bad_normal, 0u);
  EXPECT_EQ(inverted, 0u) << "S_u x S_v not outward";
  EXPECT_EQ(bad_derivative, 0u);
}

/// Base mesh: every base vertex once (welded), normals unit, uvs in [0, 1], every valid texel
/// centre inside a uv triangle.
void expectBaseMesh(const ModelBundle& m, const TriMesh& base) {
  const BaseMesh& bm = m.base_mesh;
  ASSERT_EQ(bm.positions.size(), base.positions.size());
  ASSERT_EQ(bm.position_indices.size(), base.faces.size());
  ASSERT_EQ(bm.uv_indices.size(), base.faces.size());
  std::set<std::tuple<float, float, float>> unique;
  for (const auto& p : bm.positions) unique.insert({p[0], p[1], p[2]});
  EXPECT_EQ(unique.size(), bm.positions.size());
  for (const auto& n : bm.normals)
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-5);
  for (const auto& uv : bm.uvs) {
    EXPECT_GE(uv[0], 0.0f);
    EXPECT_LE(uv[0], 1.0f);
    EXPECT_GE(uv[1], 0.0f);
    EXPECT_LE(uv[1], 1.0f);
  }
  const int W = m.width, H = m.height;
  std::vector<uint8_t> covered(size_t(W) * H, 0);
  for (const auto& t : bm.uv_indices) {
    double x[3], y[3];
    for (int k = 0; k < 3; ++k) {
      x[k] = uvToTexel(bm.uvs[t[size_t(k)]][0], W);
      y[k] = uvToTexel(bm.uvs[t[size_t(k)]][1], H);
    }
    rasterizeTriangle(x, y, W, H, [&](int i, int j, const std::array<double, 3>&) {
      covered[size_t(j) * W + i] = 1;
    });
  }
  size_t uncovered = 0;
  for (size_t i = 0; i < covered.size(); ++i) uncovered += m.valid[i] && !covered[i];
  EXPECT_EQ(uncovered, 0u) << "valid texels no base uv triangle covers";
}

/// Charts = connected components of the uv triangles (shared uv indices). Returns the
/// density ratio (texel area per 3D area, relative to the mean) of each chart, and the 5th
/// and 95th percentile of the per-triangle ratio (area-weighted).
struct Density {
  std::vector<double> chart_ratio;
  double p05 = 0, p95 = 0;
};
Density texelDensity(const ModelBundle& m) {
  const BaseMesh& bm = m.base_mesh;
  std::vector<uint32_t> parent(bm.uvs.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (const auto& t : bm.uv_indices) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::map<uint32_t, std::pair<double, double>> chart;  // root -> (uv area, 3D area)
  std::vector<std::pair<double, double>> tri;           // (ratio, 3D area)
  double uv_total = 0, area_total = 0;
  for (size_t f = 0; f < bm.uv_indices.size(); ++f) {
    const auto& t = bm.uv_indices[f];
    const auto& p = bm.position_indices[f];
    const double u[3] = {bm.uvs[t[0]][0] * double(m.width), bm.uvs[t[1]][0] * double(m.width),
                         bm.uvs[t[2]][0] * double(m.width)};
    const double v[3] = {bm.uvs[t[0]][1] * double(m.height), bm.uvs[t[1]][1] * double(m.height),
                         bm.uvs[t[2]][1] * double(m.height)};
    const double uv_area = 0.5 * ((u[1] - u[0]) * (v[2] - v[0]) - (u[2] - u[0]) * (v[1] - v[0]));
    auto P = [&](int k) {
      const auto& q = bm.positions[p[size_t(k)]];
      return V3{q[0], q[1], q[2]};
    };
    const double area = 0.5 * len(cross(P(1) - P(0), P(2) - P(0)));
    auto& c = chart[find(t[0])];
    c.first += uv_area;
    c.second += area;
    uv_total += uv_area;
    area_total += area;
    tri.push_back({uv_area / area, area});
  }
  Density d;
  const double mean = uv_total / area_total;
  for (const auto& [root, c] : chart) d.chart_ratio.push_back(c.first / c.second / mean);
  std::sort(tri.begin(), tri.end());
  double acc = 0;
  for (const auto& [ratio, area] : tri) {
    acc += area;
    if (d.p05 == 0 && acc >= 0.05 * area_total) d.p05 = ratio / mean;
    if (d.p95 == 0 && acc >= 0.95 * area_total) d.p95 = ratio / mean;
  }
  return d;
}

/// Mean curvature from the stored derivatives via the fundamental forms (convex > 0).
double meanCurvature(const ModelBundle& m, size_t idx) {
  const auto& d = m.surface_derivatives;
  const V3 su = pixel(d, idx, 0), sv = pixel(d, idx, 3), suu = pixel(d, idx, 6),
           suv = pixel(d, idx, 9), svv = pixel(d, idx, 12);
  const V3 n = unit(cross(su, sv));
  const double E = dot(su, su), F = dot(su, sv), G = dot(sv, sv);
  const double L = dot(suu, n), M = dot(suv, n), N = dot(svv, n);
  return -(E * N - 2 * F * M + G * L) / (2 * (E * G - F * F));
}

struct Built {
  ModelBundle model;
  PreprocessReport report;
  double seconds = 0;
};

Built build(const TriMesh& original, const TriMesh& base, int resolution, int gutter = 4) {
  AtlasOptions o;
  o.source = "test";
  o.resolution = resolution;
  o.gutter = gutter;
  Built b;
  const auto t0 = std::chrono::steady_clock::now();
  b.model = buildDisplacedModel(original, base, o, &b.report);
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return b;
}

void printReport(const char* name, const Built& b) {
  const auto& q = b.model.manifest["quality"];
  std::printf(
      "%s: %d^2, %zu charts on %zu base faces, coverage %.3f, density %.1f texels/unit\n"
      "  stretch L2 %.4f (mean-value %.4f) max %.3f; hit fraction %.5f; violations %zu\n"
      "  Hausdorff %.2e of the diagonal (displaced->original %.2e, original->displaced %.2e)\n"
      "  seconds:",
      name, b.model.width, b.report.charts, b.report.base_faces, b.report.atlas_coverage,
      q["texel_density"].get<double>(), q["stretch_l2"].get<double>(),
      q["stretch_l2_mean_value"].get<double>(), q["stretch_max"].get<double>(),
      b.report.ray_hit_fraction, b.report.heightfield_violations, b.report.hausdorff_rel,
      q["hausdorff_displaced_to_original_rel"].get<double>(),
      q["hausdorff_original_to_displaced_rel"].get<double>());
  for (const auto& [stage, s] : b.report.seconds) std::printf(" %s %.2f", stage.c_str(), s);
  std::printf(" (total %.2f)\n", b.seconds);
}

// Thickness (docs/bundles.md): the ray from S along -N_B to where it leaves the original.

/// Texels with surface data (valid or seam-fed).
std::vector<uint8_t> dataTexels(const ModelBundle& m) {
  std::vector<uint8_t> data(m.valid.begin(), m.valid.end());
  for (const SeamEntry& e : m.seams) data[e.dst] = 1;
  return data;
}

/// Every thickness finite and >= 0; at data texels either unknown or at least the ray's start
/// offset (1e-5 of the diagonal), elsewhere unknown. Returns the unknown valid texels.
size_t expectThicknessSane(const ModelBundle& m) {
  const double diagonal = m.diagonal();
  const std::vector<uint8_t> data = dataTexels(m);
  size_t bad = 0, stray = 0, unknown = 0, valid = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    const float t = m.thickness.plane(0)[i];
    bad += !std::isfinite(t) || !(t >= 0.0f);
    if (!data[i]) {
      stray += t != kUnknownThickness;
      continue;
    }
    if (m.valid[i]) {
      ++valid;
      unknown += t == kUnknownThickness;
    }
    if (t != kUnknownThickness) bad += !(t >= 0.99e-5 * diagonal);
  }
  EXPECT_EQ(bad, 0u) << "thickness not finite, negative or below the start offset";
  EXPECT_EQ(stray, 0u) << "texels without surface data with a thickness";
  const auto& q = m.manifest["quality"]["thickness"];
  EXPECT_NEAR(q["unknown_fraction"].get<double>(), double(unknown) / double(valid), 1e-12);
  return unknown;
}

/// Where the ray p + t d (|d| = 1) leaves the sphere of radius 1 about the origin.
double sphereExit(V3 p, V3 d) {
  const double b = dot(p, d), c = dot(p, p) - 1.0;
  return -b + std::sqrt(std::max(0.0, b * b - c));
}

/// A unit cube [-0.5, 0.5]^3 as an OFF file: each face a 4 x 4 grid of quads (so the bake has
/// more than 12 triangles to choose from), counter-clockwise seen from outside.
std::string cubeOff() {
  constexpr int n = 4;
  std::vector<V3> points;
  std::vector<std::array<int, 4>> quads;
  for (int axis = 0; axis < 3; ++axis)
    for (const double side : {-0.5, 0.5}) {
      const int a = (axis + 1) % 3, c = (axis + 2) % 3;
      const int first = int(points.size());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          V3 p{};
          p[axis] = side;
          p[a] = -0.5 + double(i) / n;
          p[c] = -0.5 + double(j) / n;
          points.push_back(p);
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const int v = first + j * (n + 1) + i;
          // (a, c, axis) is right-handed: a x c = +axis, so a -> c is counter-clockwise from +axis.
          if (side > 0)
            quads.push_back({v, v + 1, v + n + 2, v + n + 1});
          else
            quads.push_back({v, v + n + 1, v + n + 2, v + 1});
        }
    }
  std::string s =
      "OFF\n" + std::to_string(points.size()) + " " + std::to_string(quads.size()) + " 0\n";
  char buf[128];
  for (const V3& p : points) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p.x, p.y, p.z);
    s += buf;
  }
  for (const auto& q : quads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
         " " + std::to_string(q[3]) + "\n";
  return s;
}

/// Where the ray p + t d (p inside) leaves the box [-0.5, 0.5]^3 (slabs).
double boxExit(V3 p, V3 d) {
  double t = 1e300;
  for (int k = 0; k < 3; ++k)
    if (std::abs(d[k]) > 1e-12) t = std::min(t, ((d[k] > 0 ? 0.5 : -0.5) - p[k]) / d[k]);
  return t;
}
double cubeRadius(V3 n) {
  return 0.5 / std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)});
}

const Built& sphere1024() {
  static const Built b = build(icosphere(6, 1.0),
                               starBase(
                                   3, [](V3) { return 1.0; }, 0.01),
                               1024);
  return b;
}

// -----------------------------------------------------------------------------------------------

TEST(Atlas, SphereAt1024MeetsTheQualityTargets) {
  const Built& b = sphere1024();
  printReport("sphere", b);
  EXPECT_GE(b.report.ray_hit_fraction, 0.995);
  EXPECT_LE(b.report.hausdorff_rel, 0.005);
  EXPECT_EQ(b.report.heightfield_violations, 0u);
  EXPECT_GT(b.report.atlas_coverage, 0.45);
  EXPECT_GT(b.report.charts, 4u);
  EXPECT_EQ(b.report.base_faces, 1280u);
  // Seconds are printed by printReport, not asserted: a timed test fails on a loaded machine or a
  // sanitized build (`windworn bench` shows the preprocess figures).
}

TEST(Atlas, ChartsAreOneToOneAndDoNotOverlap) {
  const Built& b = sphere1024();
  size_t overlaps = 0, flips = 0;
  countOverlapsAndFlips(b.model, overlaps, flips);
  EXPECT_EQ(flips, 0u) << "flipped uv triangles";
  EXPECT_EQ(overlaps, 0u) << "uv samples covered twice";
  const auto& q = b.model.manifest["quality"];
  EXPECT_LE(q["stretch_l2"].get<double>(), q["stretch_l2_mean_value"].get<double>());
  EXPECT_LT(q["stretch_l2"].get<double>(), 1.25);
}

TEST(Atlas, TexelDensityIsUniformAcrossCharts) {
  const Density d = texelDensity(sphere1024().model);
  const auto [lo, hi] = std::minmax_element(d.chart_ratio.begin(), d.chart_ratio.end());
  std::printf("density per chart / mean: %.4f .. %.4f; per triangle 5%%..95%%: %.3f .. %.3f\n", *lo,
              *hi, d.p05, d.p95);
  EXPECT_GT(*lo, 0.99);  // one density for every chart, up to the float uvs
  EXPECT_LT(*hi, 1.01);
  EXPECT_GT(d.p05, 0.5);  // and area-preserving inside the charts within a factor 2
  EXPECT_LT(d.p95, 2.0);
}

TEST(Atlas, SeamTableAndStencilClosure) {
  const SeamStats s = expectSeamInvariants(sphere1024().model);
  std::printf("%zu seam entries, partner mismatch mean %.3f worst %.3f texels\n", s.entries,
              s.mean_texels, s.worst_texels);
  EXPECT_GT(s.entries, 0u);
}

TEST(Atlas, SurfaceIsOnTheOriginalWithOutwardDerivatives) {
  // The icosphere's faces lie inside the unit sphere by at most their sagitta.
  expectSurface(sphere1024().model, sphereDistance, 1e-3);
}

TEST(Atlas, BaseMeshIsWeldedAndItsUvsCoverTheValidTexels) {
  expectBaseMesh(sphere1024().model, starBase(
                                         3, [](V3) { return 1.0; }, 0.01));
}

TEST(Atlas, ManifestAndReport) {
  const Built& b = sphere1024();
  const auto& j = b.model.manifest;
  EXPECT_EQ(j["format"], "windworn-model");
  EXPECT_EQ(j["source"], "test");
  EXPECT_EQ(j["units"], "model");
  EXPECT_EQ(j["atlas"]["width"], 1024);
  EXPECT_EQ(j["atlas"]["gutter"], 4);
  EXPECT_EQ(b.model.gutter, 4);
  EXPECT_EQ(j["charts"].get<size_t>(), b.report.charts);
  EXPECT_EQ(j["base_faces"].get<size_t>(), 1280u);
  EXPECT_EQ(j["base_vertices"].get<size_t>(), 642u);
  EXPECT_FLOAT_EQ(j["max_displacement"].get<float>(), b.model.max_displacement);
  EXPECT_DOUBLE_EQ(j["quality"]["hausdorff_rel"].get<double>(), b.report.hausdorff_rel);
  EXPECT_DOUBLE_EQ(j["quality"]["ray_hit_fraction"].get<double>(), b.report.ray_hit_fraction);
  EXPECT_EQ(j["quality"]["heightfield_violations"].get<size_t>(), 0u);
  size_t valid = 0;
  for (const auto v : b.model.valid) valid += v;
  EXPECT_NEAR(j["quality"]["atlas_coverage"].get<double>(), double(valid) / (1024.0 * 1024.0),
              1e-12);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(j["bbox"]["min"][k].get<double>(), -1.0, 0.01);
    EXPECT_NEAR(j["bbox"]["max"][k].get<double>(), 1.0, 0.01);
  }
  for (const char* stage :
       {"charts", "parameterize", "pack", "bake", "thickness", "metrics", "total"})
    EXPECT_TRUE(j["seconds"][stage].is_number()) << stage;
  EXPECT_EQ(b.report.seconds.size(), 6u);
  EXPECT_EQ(j["preprocess"]["resolution"], 1024);
  EXPECT_TRUE(j["preprocess"]["atlas"]["stretch_iterations"].is_number());
  // The shell depth leaves room to erode below the rest surface.
  float max_d0 = 0;
  for (size_t i = 0; i < b.model.valid.size(); ++i)
    if (b.model.valid[i]) max_d0 = std::max(max_d0, b.model.displacement.plane(0)[i]);
  EXPECT_GT(b.model.max_displacement, max_d0);
}

TEST(Atlas, SeamsAreInvisibleToTheCurvatureOfASphere) {
  // Finer original so that its facets do not dominate the texel-scale curvature.
  const Built b = build(icosphere(7, 1.0),
                        starBase(
                            3, [](V3) { return 1.0; }, 0.01),
                        512);
  const ModelBundle& m = b.model;
  const int W = m.width;
  double interior = 0, seam = 0;
  size_t n_interior = 0, n_seam = 0;
  for (int y = 1; y + 1 < m.height; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) continue;
      bool next_to_seam = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          next_to_seam = next_to_seam || !m.valid[size_t(y + dy) * W + (x + dx)];
      const double err = meanCurvature(m, idx) - 1.0;  // rho = 1
      (next_to_seam ? seam : interior) += err * err;
      ++(next_to_seam ? n_seam : n_interior);
    }
  const double rms_interior = std::sqrt(interior / double(n_interior));
  const double rms_seam = std::sqrt(seam / double(n_seam));
  std::printf("sphere H*rho-1 RMS: interior %.3e (%zu), next to seams %.3e (%zu), ratio %.3f\n",
              rms_interior, n_interior, rms_seam, n_seam, rms_seam / rms_interior);
  EXPECT_GT(n_seam, 1000u);
  EXPECT_LE(rms_seam, 2.0 * rms_interior);
  EXPECT_LT(rms_interior, 0.5);
}

TEST(Atlas, BumpySphere) {
  const TriMesh original = bumpySphere(6);
  const TriMesh base = starBase(3, bumpyRadius, 0.01);
  const Built b = build(original, base, 768);
  printReport("bumpy sphere", b);
  EXPECT_GE(b.report.ray_hit_fraction, 0.995);
  EXPECT_LE(b.report.hausdorff_rel, 0.005);
  EXPECT_EQ(b.report.heightfield_violations, 0u);
  expectSeamInvariants(b.model);
  expectSurface(
      b.model, [](V3 p) { return len(p) - bumpyRadius(unit(p)); }, 2e-3);
  size_t overlaps = 0, flips = 0;
  countOverlapsAndFlips(b.model, overlaps, flips);
  EXPECT_EQ(flips, 0u);
  EXPECT_EQ(overlaps, 0u);
}

TEST(Atlas, Torus) {
  const TriMesh original = torusMesh(256, 128, kTorusR, kTorusr);
  const TriMesh base = torusBase(32, 16, 0.01);
  const Built b = build(original, base, 1024);
  printReport("torus", b);
  EXPECT_GE(b.report.ray_hit_fraction, 0.995);
  EXPECT_LE(b.report.hausdorff_rel, 0.005);
  EXPECT_EQ(b.report.heightfield_violations, 0u);
  expectSeamInvariants(b.model);
  expectSurface(
      b.model, [](V3 p) { return len(p - tubeCentre(p)) - kTorusr; }, 1e-3);
  expectBaseMesh(b.model, base);
  size_t overlaps = 0, flips = 0;
  countOverlapsAndFlips(b.model, overlaps, flips);
  EXPECT_EQ(flips, 0u);
  EXPECT_EQ(overlaps, 0u);
  const Density d = texelDensity(b.model);
  const auto [lo, hi] = std::minmax_element(d.chart_ratio.begin(), d.chart_ratio.end());
  EXPECT_GT(*lo, 0.99);
  EXPECT_LT(*hi, 1.01);
  // Thickness: at the outer equator -N_B runs through the tube's centre, so the ray crosses the
  // tube along a diameter, 2r (the mesh's facets are within 1.2e-4 of the tube).
  EXPECT_EQ(expectThicknessSane(b.model), 0u) << "valid texels of a closed torus without an exit";
  size_t equator = 0;
  double worst = 0;
  for (size_t i = 0; i < b.model.valid.size(); ++i) {
    if (!b.model.valid[i]) continue;
    const V3 s = surfaceAt(b.model, i);
    if (std::abs(s.z) > 0.01 || std::hypot(s.x, s.y) < kTorusR + 0.99 * kTorusr) continue;
    ++equator;
    worst = std::max(worst, std::abs(double(b.model.thickness.plane(0)[i]) - 2 * kTorusr));
  }
  std::printf("torus thickness at the outer equator: %zu texels within %.2e of 2r\n", equator,
              worst);
  EXPECT_GT(equator, 500u);
  EXPECT_LT(worst, 2e-3);
}

TEST(Atlas, BundleRoundTrip) {
  const ModelBundle& m = sphere1024().model;
  const test::TempDir tmp("atlas");
  const std::filesystem::path dir = tmp / "sphere.model";
  writeModelBundle(dir, m);
  const ModelBundle r = readModelBundle(dir);
  EXPECT_EQ(r.width, m.width);
  EXPECT_EQ(r.gutter, m.gutter);
  EXPECT_FLOAT_EQ(r.max_displacement, m.max_displacement);
  EXPECT_EQ(r.valid, m.valid);
  EXPECT_EQ(r.material, m.material);
  EXPECT_EQ(r.displacement.data, m.displacement.data);
  EXPECT_EQ(r.surface_derivatives.data, m.surface_derivatives.data);
  EXPECT_EQ(r.thickness.data, m.thickness.data);
  ASSERT_EQ(r.seams.size(), m.seams.size());
  EXPECT_EQ(r.base_mesh.position_indices, m.base_mesh.position_indices);
  EXPECT_EQ(r.base_mesh.uv_indices, m.base_mesh.uv_indices);
  EXPECT_EQ(r.manifest["quality"]["charts"], m.manifest["quality"]["charts"]);
}

TEST(Atlas, MaterialsComeFromTheHitFaces) {
  TriMesh original = icosphere(5, 1.0);
  original.face_material.resize(original.faces.size());
  for (size_t f = 0; f < original.faces.size(); ++f) {
    double z = 0;
    for (const uint32_t v : original.faces[f]) z += original.positions[v][2];
    original.face_material[f] = z > 0 ? 3 : 1;
  }
  const Built b = build(original,
                        starBase(
                            2, [](V3) { return 1.0; }, 0.01),
                        256);
  const ModelBundle& m = b.model;
  size_t wrong = 0, checked = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i] && m.material[i] == 0) continue;
    const double z = surfaceAt(m, i).z;
    if (std::abs(z) < 0.05) continue;
    ++checked;
    wrong += m.material[i] != (z > 0 ? 3 : 1);
  }
  EXPECT_GT(checked, 10000u);
  EXPECT_EQ(wrong, 0u);
}

TEST(Atlas, OriginalWithAHole) {
  // Remove a cap of faces: rays over the hole fall back (closest point), are reported as
  // misses, not height-field violations, and the bundle stays complete.
  TriMesh original = icosphere(5, 1.0);
  std::vector<std::array<uint32_t, 3>> kept;
  for (const auto& f : original.faces) {
    double z = 0;
    for (const uint32_t v : f) z += original.positions[v][2] / 3.0;
    if (z < 0.95) kept.push_back(f);
  }
  ASSERT_LT(kept.size(), original.faces.size());
  original.faces = kept;
  const Built b = build(original,
                        starBase(
                            2, [](V3) { return 1.0; }, 0.01),
                        256);
  printReport("sphere with a hole", b);
  EXPECT_LT(b.report.ray_hit_fraction, 0.995);
  EXPECT_GT(b.report.ray_hit_fraction, 0.9);
  EXPECT_EQ(b.report.heightfield_violations, 0u);
  EXPECT_FALSE(b.model.manifest["quality"]["original_closed"].get<bool>());
  // Closest-point fill over the hole is only continuous, not smooth: looser partner match.
  expectSeamInvariants(b.model, 4.0);
  for (size_t i = 0; i < b.model.valid.size(); ++i)
    if (b.model.valid[i]) {
      ASSERT_GE(b.model.displacement.plane(0)[i], 0.0f);
      ASSERT_LE(len(surfaceAt(b.model, i)), 1.0 + 1e-3);
    }
  // Thickness: rays from around the bottom pole run up through the hole and escape (unknown);
  // around the equator they cross the sphere and leave it on the far side.
  const size_t unknown = expectThicknessSane(b.model);
  size_t bottom = 0, bottom_unknown = 0, band = 0, band_unknown = 0;
  for (size_t i = 0; i < b.model.valid.size(); ++i) {
    if (!b.model.valid[i]) continue;
    const V3 s = surfaceAt(b.model, i);
    const bool known = b.model.thickness.plane(0)[i] != kUnknownThickness;
    if (s.z < -0.97) {
      ++bottom;
      bottom_unknown += !known;
    }
    if (std::abs(s.z) < 0.5) {
      ++band;
      band_unknown += !known;
    }
  }
  const auto& q = b.model.manifest["quality"]["thickness"];
  std::printf(
      "sphere with a hole: %zu valid texels of unknown thickness (%zu of %zu around the "
      "bottom pole, %zu of %zu around the equator), %zu escaped, %zu entered\n",
      unknown, bottom_unknown, bottom, band_unknown, band, q["escaped"].get<size_t>(),
      q["entered"].get<size_t>());
  EXPECT_GT(bottom, 100u);
  EXPECT_EQ(bottom_unknown, bottom) << "rays through the hole found an exit";
  EXPECT_GT(band, 1000u);
  EXPECT_EQ(band_unknown, 0u);
  EXPECT_GE(q["escaped"].get<size_t>(), bottom);
  EXPECT_GT(q["unknown_fraction"].get<double>(), 0.0);
}

TEST(Atlas, SmallAtlasesAndGutters) {
  const TriMesh original = icosphere(4, 1.0);
  const TriMesh base = starBase(
      2, [](V3) { return 1.0; }, 0.02);
  for (const auto& [resolution, gutter] :
       {std::pair{96, 2}, std::pair{200, 3}, std::pair{256, 8}}) {
    SCOPED_TRACE(::testing::Message() << resolution << " / " << gutter);
    const Built b = build(original, base, resolution, gutter);
    EXPECT_EQ(b.model.width, resolution);
    EXPECT_EQ(b.model.gutter, gutter);
    expectSeamInvariants(b.model);
    size_t overlaps = 0, flips = 0;
    countOverlapsAndFlips(b.model, overlaps, flips);
    EXPECT_EQ(flips, 0u);
    EXPECT_EQ(overlaps, 0u);
    // Gutters: every data texel of a chart within `gutter` of a valid one (Chebyshev), so a
    // valid texel's nearest other-chart texel is more than 2 * gutter away.
    const int W = b.model.width;
    std::vector<uint8_t> data(b.model.valid.size(), 0);
    for (size_t i = 0; i < data.size(); ++i) data[i] = b.model.valid[i];
    for (const SeamEntry& e : b.model.seams) data[e.dst] = 1;
    size_t thin = 0;
    for (int y = 0; y < W; ++y)
      for (int x = 0; x < W; ++x) {
        if (!b.model.valid[size_t(y) * W + x]) continue;
        for (int dy = -gutter; dy <= gutter; ++dy)
          for (int dx = -gutter; dx <= gutter; ++dx) {
            const int xx = x + dx, yy = y + dy;
            thin += xx < 0 || yy < 0 || xx >= W || yy >= W || !data[size_t(yy) * W + xx];
          }
      }
    EXPECT_EQ(thin, 0u) << "valid texels closer than the gutter to a texel without data";
  }
}

TEST(Atlas, DeterministicForAnyThreadCount) {
  const TriMesh original = icosphere(4, 1.0);
  const TriMesh base = starBase(
      2, [](V3) { return 1.0; }, 0.02);
  AtlasOptions o;
  o.resolution = 256;
  o.threads = 1;
  const ModelBundle a = buildDisplacedModel(original, base, o);
  o.threads = 3;
  const ModelBundle b = buildDisplacedModel(original, base, o);
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.material, b.material);
  EXPECT_EQ(a.displacement.data, b.displacement.data);
  EXPECT_EQ(a.base_position.data, b.base_position.data);
  EXPECT_EQ(a.surface_derivatives.data, b.surface_derivatives.data);
  EXPECT_EQ(a.thickness.data, b.thickness.data);
  ASSERT_EQ(a.seams.size(), b.seams.size());
  for (size_t i = 0; i < a.seams.size(); ++i) {
    EXPECT_EQ(a.seams[i].dst, b.seams[i].dst);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(a.seams[i].src[k], b.seams[i].src[k]);
      EXPECT_EQ(a.seams[i].weight[k], b.seams[i].weight[k]);
    }
  }
  EXPECT_EQ(a.base_mesh.uvs, b.base_mesh.uvs);
}

// -----------------------------------------------------------------------------------------------
// Thickness.

TEST(Atlas, ThicknessOfTheSphereIsItsChordAlongTheRay) {
  const ModelBundle& m = sphere1024().model;
  EXPECT_EQ(expectThicknessSane(m), 0u) << "valid texels of a closed sphere without an exit";
  // The chord of the unit sphere from S along -N_B (S and the exit on the icosphere's facets,
  // within their 5e-5 sagitta of it), and nothing near 0: the ray never meets the surface at S.
  const std::vector<uint8_t> data = dataTexels(m);
  double worst = 0, lo = 1e300;
  size_t n = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    const double t = m.thickness.plane(0)[i];
    if (!data[i] || t == double(kUnknownThickness)) continue;
    ++n;
    lo = std::min(lo, t);
    worst =
        std::max(worst, std::abs(t - sphereExit(surfaceAt(m, i), -1.0 * pixel(m.base_normal, i))));
  }
  const auto& q = m.manifest["quality"]["thickness"];
  std::printf(
      "sphere thickness: %zu texels, worst |t - chord| %.2e, smallest %.4f, median %.4f "
      "of the diagonal\n",
      n, worst, lo, q["median_rel"].get<double>());
  EXPECT_LT(worst, 5e-4);
  EXPECT_GT(lo, 1.9);  // N_B is within a few degrees of the radius: the chord is about 2R
  EXPECT_NEAR(q["median_rel"].get<double>() * m.diagonal(), 2.0, 0.01);
  EXPECT_EQ(q["escaped"].get<size_t>(), 0u);
  EXPECT_EQ(q["entered"].get<size_t>(), 0u);
}

TEST(Atlas, ThicknessOfAClosedCubeFromAMeshFile) {
  // A cube read from an OFF file through the loader, baked from a blob-shaped base around it:
  // every thickness is the exit distance of the box along the ray, and at the face centres,
  // where N_B is the face normal, the edge length.
  const test::TempDir tmp("atlas-cube");
  const std::filesystem::path file = tmp / "cube.off";
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    const std::string s = cubeOff();
    std::fwrite(s.data(), 1, s.size(), f);
    std::fclose(f);
  }
  const TriMesh original = loadMesh(file);
  ASSERT_EQ(original.faces.size(), 6u * 16u * 2u);
  const Built b = build(original, starBase(3, cubeRadius, 0.02), 512);
  const ModelBundle& m = b.model;
  printReport("cube", b);
  EXPECT_EQ(expectThicknessSane(m), 0u) << "valid texels of a closed cube without an exit";
  const std::vector<uint8_t> data = dataTexels(m);
  double worst = 0, worst_centre = 0;
  size_t n = 0, centres = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    const double t = m.thickness.plane(0)[i];
    if (!data[i] || t == double(kUnknownThickness)) continue;
    const V3 s = surfaceAt(m, i), d = -1.0 * pixel(m.base_normal, i);
    ++n;
    worst = std::max(worst, std::abs(t - boxExit(s, d)));
    // Within 5% of the edge from a face centre.
    const double big = std::max({std::abs(s.x), std::abs(s.y), std::abs(s.z)});
    if (std::sqrt(std::max(0.0, dot(s, s) - big * big)) < 0.05) {
      ++centres;
      worst_centre = std::max(worst_centre, std::abs(t - 1.0));
    }
  }
  std::printf(
      "cube thickness: %zu texels within %.2e of the box exit; %zu at face centres "
      "within %.2e of the edge length\n",
      n, worst, centres, worst_centre);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(centres, 100u);
  EXPECT_LT(worst_centre, 0.01);
}

TEST(Atlas, BadOptionsAndBadBases) {
  const TriMesh original = icosphere(3, 1.0);
  const TriMesh base = starBase(
      1, [](V3) { return 1.0; }, 0.05);
  auto with = [&](auto change) {
    AtlasOptions o;
    o.resolution = 128;
    change(o);
    return o;
  };
  EXPECT_THROW(
      buildDisplacedModel(original, base, with([](AtlasOptions& o) { o.resolution = 32; })),
      InputError);
  EXPECT_THROW(buildDisplacedModel(original, base, with([](AtlasOptions& o) { o.gutter = 1; })),
               InputError);
  EXPECT_THROW(buildDisplacedModel(original, base,
                                   with([](AtlasOptions& o) { o.chart_max_normal_deviation = 0; })),
               InputError);
  EXPECT_THROW(
      buildDisplacedModel(original, base, with([](AtlasOptions& o) { o.stretch_exponent = -1; })),
      InputError);
  EXPECT_THROW(buildDisplacedModel(TriMesh{}, base, with([](AtlasOptions&) {})), InputError);
  TriMesh nan = original;
  nan.positions[0][1] = std::nan("");
  EXPECT_THROW(buildDisplacedModel(nan, base, with([](AtlasOptions&) {})), InputError);
  // A base with an inconsistently oriented face.
  TriMesh flipped = base;
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_THROW(buildDisplacedModel(original, flipped, with([](AtlasOptions&) {})), Error);
  // A base with a degenerate face.
  TriMesh degenerate = base;
  degenerate.positions[degenerate.faces[0][0]] = degenerate.positions[degenerate.faces[0][1]];
  EXPECT_THROW(buildDisplacedModel(original, degenerate, with([](AtlasOptions&) {})), Error);
  // Too many charts for a tiny atlas at a huge gutter.
  EXPECT_THROW(buildDisplacedModel(original,
                                   starBase(
                                       3, [](V3) { return 1.0; }, 0.01),
                                   with([](AtlasOptions& o) {
                                     o.resolution = 64;
                                     o.gutter = 64;
                                   })),
               Error);
}

}  // namespace
}  // namespace windworn

namespace windworn {
namespace {

V3 asV3(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

/// A closed box [-h, h] (per axis) with every face an n x n grid of quads split into
/// triangles, counter-clockwise seen from outside; grid vertices shared between faces.
TriMesh gridBox(const std::array<double, 3>& h, int n) {
  TriMesh m;
  std::map<std::array<int, 3>, uint32_t> index;
  auto vertex = [&](std::array<int, 3> g) {
    const auto it = index.find(g);
    if (it != index.end()) return it->second;
    const uint32_t i = uint32_t(m.positions.size());
    m.positions.push_back(
        {h[0] * (2.0 * g[0] / n - 1), h[1] * (2.0 * g[1] / n - 1), h[2] * (2.0 * g[2] / n - 1)});
    index.emplace(g, i);
    return i;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto g = [&](int di, int dj) {
            std::array<int, 3> p{};
            p[size_t(axis)] = side * n;
            p[size_t(a)] = i + di;
            p[size_t(b)] = j + dj;
            return vertex(p);
          };
          const uint32_t q[4] = {g(0, 0), g(1, 0), g(1, 1), g(0, 1)};
          // (a, b, axis) is right-handed: counter-clockwise in (a, b) faces +axis.
          if (side == 1) {
            m.faces.push_back({q[0], q[1], q[2]});
            m.faces.push_back({q[0], q[2], q[3]});
          } else {
            m.faces.push_back({q[0], q[2], q[1]});
            m.faces.push_back({q[0], q[3], q[2]});
          }
        }
    }
  return m;
}

/// Smallest depth at which the rays p - t n of two adjacent base vertices come closest (their
/// crossing), over the edges of `m`: the focal depth of the direction field.
double focalDepth(const TriMesh& m, const std::vector<std::array<double, 3>>& n) {
  double best = 1e300;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      const V3 da = -asV3(n[a]), db = -asV3(n[b]);
      // Closest approach of pa + s da and pb + t db.
      const V3 w = asV3(m.positions[a]) - asV3(m.positions[b]);
      const double A = dot(da, da), B = dot(da, db), C = dot(db, db), D = dot(da, w),
                   E = dot(db, w), den = A * C - B * B;
      if (den < 1e-12) continue;  // parallel rays never cross
      const double s = (B * E - C * D) / den;
      if (s > 0) best = std::min(best, s);
    }
  return best;
}

double angleDeg(const std::array<double, 3>& u, const std::array<double, 3>& v) {
  return std::acos(std::clamp(dot(asV3(u), asV3(v)), -1.0, 1.0)) * 180.0 / kPi;
}

TEST(BakeDirections, SmoothingMovesTheFocalSurfaceOfASharpEdgeDeeper) {
  // A box base around a slightly smaller solid box: the angle-weighted normals turn by 90
  // degrees across one grid edge at the box's edges, so neighbouring rays cross about one grid
  // edge deep (the box's corners, where three faces meet, first). Smoothed over a length L the
  // turn spreads over about L and the crossing lies about L / 2 deep.
  const TriMesh base = gridBox({1.05, 1.05, 1.05}, 20), solid = gridBox({1, 1, 1}, 4);
  const double diag = 2 * 1.05 * std::sqrt(3.0), edge = 2 * 1.05 / 20;
  const auto plain = vertexNormals(solid, base, 0);
  const double f0 = focalDepth(base, plain);
  EXPECT_LT(f0, 1.5 * edge);
  // Face centres keep the face normal; the field is unit.
  for (size_t v = 0; v < base.positions.size(); ++v) {
    EXPECT_NEAR(len(asV3(plain[v])), 1.0, 1e-12);
    const auto& p = base.positions[v];
    if (std::abs(p[0] - 1.05) < 1e-9 && std::abs(p[1]) < 1e-9 && std::abs(p[2]) < 1e-9) {
      EXPECT_NEAR(plain[v][0], 1.0, 1e-12);
    }
  }
  double last = f0;
  for (const double rel : {0.05, 0.1, 0.2}) {
    const auto smooth = vertexNormals(solid, base, rel * diag);
    const double f = focalDepth(base, smooth);
    std::printf("direction smoothing %.2f of the diagonal: focal depth %.4f (unsmoothed %.4f)\n",
                rel, f, f0);
    EXPECT_GT(f, 1.2 * last) << rel;
    EXPECT_GT(f, 0.4 * rel * diag) << rel;  // about the kernel's standard deviation, L / 2
    for (size_t v = 0; v < base.positions.size(); ++v) {
      EXPECT_NEAR(len(asV3(smooth[v])), 1.0, 1e-9);
      // Still outward: within 90 degrees of the angle-weighted normal, by a margin.
      EXPECT_LT(angleDeg(smooth[v], plain[v]), 60.0);
    }
    last = f;
  }
}

TEST(BakeDirections, ThinPartsKeepTheirSidesRays) {
  // A plate 0.1 thick: rays from its two large faces must meet at its middle, so the smoothing
  // stays within half its thickness there and the rays of the faces stay near their normals,
  // while those of a thick box of the same outline tilt towards its edges.
  const TriMesh plate_base = gridBox({1.05, 1.05, 0.1}, 20), plate = gridBox({1, 1, 0.05}, 4);
  const TriMesh box_base = gridBox({1.05, 1.05, 1.05}, 20), box = gridBox({1, 1, 1}, 4);
  const double length = 0.3;
  const auto np = vertexNormals(plate, plate_base, length);
  const auto nb = vertexNormals(box, box_base, length);
  double plate_tilt = 0, box_tilt = 0;
  auto tiltAt = [](const TriMesh& m, const std::vector<std::array<double, 3>>& n, double top) {
    // Largest tilt from +z over the top face's vertices 0.2 or more from its rim.
    double t = 0;
    for (size_t v = 0; v < m.positions.size(); ++v) {
      const auto& p = m.positions[v];
      if (std::abs(p[2] - top) > 1e-9 || std::abs(p[0]) > 0.85 || std::abs(p[1]) > 0.85) continue;
      t = std::max(t, angleDeg(n[v], {0, 0, 1}));
    }
    return t;
  };
  plate_tilt = tiltAt(plate_base, np, 0.1);
  box_tilt = tiltAt(box_base, nb, 1.05);
  std::printf("tilt of the top face's rays 0.2 from the rim: plate %.2f deg, box %.2f deg\n",
              plate_tilt, box_tilt);
  EXPECT_LT(plate_tilt, 2.0);
  EXPECT_GT(box_tilt, 5.0);
}

}  // namespace
}  // namespace windworn
