// Tests of the parametric producer (preprocess/shapes/): analytic invariants of the
// built-in shapes' bundles. Curvature against the closed forms (torus, sphere, also next to
// seams), S = B - d0 * N_B on the analytic surface, outward orientation of normals and of
// S_u x S_v, the seam table (valid taps, unit weights, partner reproduces the gutter's surface
// point), stencil closure (every valid texel's 8 neighbours are valid or seam-fed), the base mesh
// (counts, orientation, watertightness, lies outside S), materials and relief, bad options, and
// the thickness map against the closed forms (tube diameter, sphere diameter, cylinder diameter
// and height, the relief on both sides) and through a bundle round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "temp_dir.h"
#include "test_vec.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/parametric.h"
#include "windworn/uv_raster.h"

namespace windworn {
namespace {

using testing::len;
using testing::pixel;
using testing::surfaceAt;
using testing::unit;
using testing::V3;

/// Signed mean curvature (convex > 0 with the outward normal n = normalize(S_u x S_v)) from the
/// stored derivatives via the fundamental forms. With an outward n, L = S_uu . n is negative on
/// convex surfaces, hence the minus sign.
double meanCurvature(const ModelBundle& m, size_t idx) {
  const auto& d = m.surface_derivatives;
  const V3 su = pixel(d, idx, 0), sv = pixel(d, idx, 3), suu = pixel(d, idx, 6),
           suv = pixel(d, idx, 9), svv = pixel(d, idx, 12);
  const V3 c = cross(su, sv);
  const V3 n = (1.0 / len(c)) * c;
  const double E = dot(su, su), F = dot(su, sv), G = dot(sv, sv);
  const double L = dot(suu, n), M = dot(suv, n), N = dot(svv, n);
  return -(E * N - 2 * F * M + G * L) / (2 * (E * G - F * F));
}

ParametricOptions options(const std::string& shape, int resolution) {
  ParametricOptions o;
  o.shape = shape;
  o.resolution = resolution;
  return o;
}

/// Signed distance to the analytic surface (> 0 outside); for the relief cylinder a
/// conservative one (the cylinder enclosing the relief).
double signedDistance(const ParametricOptions& o, const ModelBundle& m, V3 p) {
  if (o.shape == "torus") {
    return std::hypot(std::hypot(p.x, p.y) - o.major_radius, p.z) - o.minor_radius;
  }
  if (o.shape == "sphere") return len(p) - o.radius;
  double rho = 0.5 * o.radius;
  if (o.shape == "relief-cylinder") rho += m.manifest["shape"]["relief_max"].get<double>();
  const double dx = std::hypot(p.x, p.z) - rho, dy = std::abs(p.y) - 0.5 * o.height;
  return std::min(std::max(dx, dy), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
}

/// A point inside the surface "below" S, for the outward tests.
V3 innerReference(const ParametricOptions& o, V3 s) {
  if (o.shape == "torus") {
    const double r = std::hypot(s.x, s.y);
    return {o.major_radius * s.x / r, o.major_radius * s.y / r, 0.0};
  }
  return {0, 0, 0};
}

struct Built {
  ParametricOptions options;
  ModelBundle model;
};

const Built& cached(const std::string& shape, int resolution) {
  static std::map<std::pair<std::string, int>, Built> cache;
  auto key = std::make_pair(shape, resolution);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Built b;
    b.options = options(shape, resolution);
    b.model = makeParametricModel(b.options);
    it = cache.emplace(key, std::move(b)).first;
  }
  return it->second;
}

// -----------------------------------------------------------------------------------------------

TEST(Parametric, ShapeNames) {
  const auto names = parametricShapeNames();
  EXPECT_EQ(names, (std::vector<std::string>{"torus", "sphere", "cylinder", "cggm-cylinder",
                                             "relief-cylinder"}));
}

TEST(Parametric, BadOptionsThrowInputError) {
  auto expectBad = [](ParametricOptions o, const char* what) {
    EXPECT_THROW(makeParametricModel(o), InputError) << what;
  };
  ParametricOptions o = options("torus", 128);
  {
    auto b = o;
    b.resolution = 63;
    expectBad(b, "resolution < 64");
    b.resolution = 8193;
    expectBad(b, "resolution > 8192");
  }
  {
    auto b = o;
    b.gutter = 1;
    expectBad(b, "gutter < 2");
  }
  {
    auto b = o;
    b.base_vertices = 63;
    expectBad(b, "base_vertices < 64");
  }
  {
    auto b = o;
    b.minor_radius = 0;
    expectBad(b, "minor radius 0");
    b.minor_radius = -1;
    expectBad(b, "negative minor radius");
    b.minor_radius = 1.0;
    expectBad(b, "minor == major");
    b.minor_radius = 1.5;
    expectBad(b, "minor > major");
    b = o;
    b.major_radius = std::nan("");
    expectBad(b, "NaN major radius");
  }
  for (const char* shape : {"sphere", "cylinder", "cggm-cylinder", "relief-cylinder"}) {
    auto b = options(shape, 128);
    b.radius = 0;
    expectBad(b, "radius 0");
    b.radius = -2;
    expectBad(b, "negative radius");
  }
  {
    auto b = options("cylinder", 128);
    b.height = 0;
    expectBad(b, "height 0");
  }
  {
    auto b = o;
    b.shell_margin = 0;
    expectBad(b, "shell margin 0");
  }
  auto b = o;
  b.shape = "teapot";
  try {
    makeParametricModel(b);
    ADD_FAILURE() << "unknown shape accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("teapot"), std::string::npos) << msg;
    for (const auto& name : parametricShapeNames())
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line";
  }
}

/// RMS relative error of the torus mean curvature from the stored derivatives.
double torusCurvatureError(int resolution) {
  const Built& b = cached("torus", resolution);
  const ModelBundle& m = b.model;
  const double R = b.options.major_radius, r = b.options.minor_radius;
  double sum = 0;
  size_t count = 0;
  for (size_t idx = 0; idx < m.valid.size(); ++idx) {
    if (!m.valid[idx]) continue;
    const V3 s = surfaceAt(m, idx);
    const double cos_theta = std::clamp((std::hypot(s.x, s.y) - R) / r, -1.0, 1.0);
    const double exact = (R + 2 * r * cos_theta) / (2 * r * (R + r * cos_theta));
    const double rel = (meanCurvature(m, idx) - exact) / exact;
    sum += rel * rel;
    ++count;
  }
  return std::sqrt(sum / double(count));
}

TEST(Parametric, TorusMeanCurvatureConverges) {
  const double e256 = torusCurvatureError(256);
  const double e512 = torusCurvatureError(512);
  const double e1024 = torusCurvatureError(1024);
  std::printf("torus mean curvature RMS relative error: 256: %.3e  512: %.3e  1024: %.3e\n", e256,
              e512, e1024);
  EXPECT_LE(e512, 0.01);
  EXPECT_LT(e512, e256);
  EXPECT_LT(e1024, e512);
}

TEST(Parametric, SphereMeanCurvatureIncludingSeams) {
  const Built& b = cached("sphere", 512);
  const ModelBundle& m = b.model;
  const double rho = b.options.radius;
  const int W = m.width;
  double interior = 0, seam = 0, worst = 0;
  size_t n_interior = 0, n_seam = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) continue;
      bool next_to_seam = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          next_to_seam = next_to_seam || !m.valid[size_t(y + dy) * W + (x + dx)];
      const double err = meanCurvature(m, idx) * rho - 1.0;
      worst = std::max(worst, std::abs(err));
      (next_to_seam ? seam : interior) += err * err;
      ++(next_to_seam ? n_seam : n_interior);
    }
  const double rms_interior = std::sqrt(interior / double(n_interior));
  const double rms_seam = std::sqrt(seam / double(n_seam));
  std::printf(
      "sphere H*rho-1 RMS: interior %.3e (%zu), seam-adjacent %.3e (%zu), ratio %.3f, "
      "max %.3e\n",
      rms_interior, n_interior, rms_seam, n_seam, rms_seam / rms_interior, worst);
  EXPECT_GT(n_seam, 0u);
  EXPECT_LE(rms_seam, 2.0 * rms_interior);
  EXPECT_LT(worst, 1e-3);
}

// -----------------------------------------------------------------------------------------------
// Invariants every shape's bundle satisfies.

class EveryShape : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryShape, MapsAndManifest) {
  const Built& b = cached(GetParam(), 256);
  const ModelBundle& m = b.model;
  const size_t n = size_t(m.width) * m.height;
  EXPECT_EQ(m.width, 256);
  EXPECT_EQ(m.height, 256);
  EXPECT_EQ(m.gutter, b.options.gutter);
  EXPECT_EQ(m.base_position.channels, 3);
  EXPECT_EQ(m.base_normal.channels, 3);
  EXPECT_EQ(m.displacement.channels, 1);
  EXPECT_EQ(m.original_normal.channels, 3);
  EXPECT_EQ(m.surface_derivatives.channels, 15);
  EXPECT_EQ(m.surface_derivatives.pixels(), n);
  EXPECT_EQ(m.material.size(), n);
  EXPECT_EQ(m.valid.size(), n);

  const auto& j = m.manifest;
  EXPECT_EQ(j["format"], "windworn-model");
  EXPECT_EQ(j["source"], "builtin:" + GetParam());
  EXPECT_EQ(j["units"], "model");
  EXPECT_EQ(j["shape"]["name"], GetParam());
  EXPECT_EQ(j["atlas"]["width"], 256);
  EXPECT_EQ(j["atlas"]["gutter"], b.options.gutter);
  EXPECT_EQ(j["base_faces"].get<size_t>(), m.base_mesh.position_indices.size());
  EXPECT_EQ(j["base_vertices"].get<size_t>(), m.base_mesh.positions.size());
  EXPECT_EQ(j["quality"]["charts"], j["charts"]);
  EXPECT_FLOAT_EQ(j["max_displacement"].get<float>(), m.max_displacement);
  EXPECT_GE(j["shell_margin"].get<double>(), b.options.shell_margin);
  size_t valid = 0;
  for (auto v : m.valid) valid += v;
  EXPECT_NEAR(j["quality"]["atlas_coverage"].get<double>(), double(valid) / double(n), 1e-12);
  EXPECT_GT(valid, n / 2);
  for (int k = 0; k < 3; ++k)
    EXPECT_LT(j["bbox"]["min"][k].get<double>(), j["bbox"]["max"][k].get<double>());
  EXPECT_TRUE(j["seconds"]["total"].is_number());
}

TEST_P(EveryShape, SurfaceIsOnTheShapeAndNormalsPointOutward) {
  const Built& b = cached(GetParam(), 256);
  const ModelBundle& m = b.model;
  const bool relief = GetParam() == "relief-cylinder";
  size_t bad_orientation = 0;
  for (size_t idx = 0; idx < m.valid.size(); ++idx) {
    if (!m.valid[idx]) continue;
    const V3 s = surfaceAt(m, idx);
    const double d0 = m.displacement.plane(0)[idx];
    ASSERT_GE(d0, 0.0);
    ASSERT_LE(d0, m.max_displacement);
    const double sd = signedDistance(b.options, m, s);
    if (relief) {
      ASSERT_LE(sd, 1e-5);  // inside the enclosing cylinder
    } else {
      ASSERT_NEAR(sd, 0.0, 1e-5) << "texel " << idx;
    }
    const V3 out = s - innerReference(b.options, s);
    const V3 nb = pixel(m.base_normal, idx), no = pixel(m.original_normal, idx);
    ASSERT_NEAR(len(nb), 1.0, 1e-5);
    ASSERT_NEAR(len(no), 1.0, 1e-5);
    ASSERT_GT(dot(nb, out), 0.0);
    ASSERT_GT(dot(no, out), 0.0);
    // The simulation takes normalize(P_u x P_v) as the normal: S_u x S_v must point outward.
    const V3 c = cross(pixel(m.surface_derivatives, idx, 0), pixel(m.surface_derivatives, idx, 3));
    if (dot(c, out) <= 0 || dot(c, no) <= 0) ++bad_orientation;
  }
  EXPECT_EQ(bad_orientation, 0u);
}

/// The seam table's invariants: one entry per gutter texel, taps on valid texels with weights
/// summing to 1, the partner reproduces the gutter's surface point, gutters hold points of the
/// shape, and every valid texel's 8 neighbours are valid or seam-fed.
void expectSeamInvariants(const ParametricOptions& o, const ModelBundle& m, bool report = false) {
  const std::string& shape = o.shape;
  const int W = m.width;
  const size_t n = size_t(W) * m.height;
  // Texel size in model units, for the reconstruction tolerance.
  double texel = 0;
  for (size_t idx = 0; idx < n; ++idx)
    if (m.valid[idx])
      texel = std::max({texel, len(pixel(m.surface_derivatives, idx, 0)),
                        len(pixel(m.surface_derivatives, idx, 3))});
  ASSERT_GT(texel, 0.0);
  std::vector<int> seam_of(n, -1);
  double worst = 0;
  for (size_t k = 0; k < m.seams.size(); ++k) {
    const SeamEntry& e = m.seams[k];
    ASSERT_LT(e.dst, n);
    ASSERT_EQ(seam_of[e.dst], -1) << "two entries for texel " << e.dst;
    seam_of[e.dst] = int(k);
    ASSERT_FALSE(m.valid[e.dst]) << "seam entry for a valid texel";
    double sum = 0;
    V3 rebuilt{};
    for (int t = 0; t < 4; ++t) {
      ASSERT_LT(e.src[t], n);
      ASSERT_GE(e.weight[t], 0.0f);
      ASSERT_LE(e.weight[t], 1.0f);
      if (e.weight[t] == 0) continue;
      ASSERT_TRUE(m.valid[e.src[t]]) << "tap reads a non-valid texel";
      sum += e.weight[t];
      rebuilt = rebuilt + double(e.weight[t]) * surfaceAt(m, e.src[t]);
    }
    ASSERT_NEAR(sum, 1.0, 1e-6);
    const double err = len(rebuilt - surfaceAt(m, e.dst));
    worst = std::max(worst, err);
    ASSERT_LT(err, 2.0 * texel) << "partner of texel (" << e.dst % W << ", " << e.dst / W << ")";
  }
  if (report)
    std::printf("%s: %zu seam entries, worst partner mismatch %.3f texels\n", shape.c_str(),
                m.seams.size(), worst / texel);
  // Stencil closure: every valid texel's 8 neighbours are valid or refreshed from the table.
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) {
        if (seam_of[idx] < 0) {  // empty texel: no data
          ASSERT_EQ(m.displacement.plane(0)[idx], 0.0f);
          ASSERT_EQ(m.base_position.plane(0)[idx], 0.0f);
        }
        continue;
      }
      ASSERT_TRUE(x > 0 && y > 0 && x + 1 < W && y + 1 < m.height);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t nb = size_t(y + dy) * W + (x + dx);
          ASSERT_TRUE(m.valid[nb] || seam_of[nb] >= 0) << "texel (" << x << ", " << y << ")";
        }
    }
  // Gutter texels hold the extended surface: also on the shape.
  if (shape != "relief-cylinder") {
    for (const SeamEntry& e : m.seams) {
      ASSERT_NEAR(signedDistance(o, m, surfaceAt(m, e.dst)), 0.0, 1e-5);
    }
  }
}

TEST_P(EveryShape, SeamTableFeedsEveryGutterTexelFromValidTaps) {
  const Built& b = cached(GetParam(), 256);
  expectSeamInvariants(b.options, b.model, true);
}

TEST_P(EveryShape, SmallAtlasesWideGuttersAndOddProportions) {
  struct Variant {
    int resolution, gutter;
    double major, minor, radius, height;
  };
  const Variant variants[] = {
      {64, 2, 1.0, 0.4, 1.0, 2.0},    // smallest atlas
      {64, 4, 1.0, 0.4, 1.0, 2.0},    // default gutter on it
      {200, 8, 3.0, 0.2, 2.0, 0.1},   // wide gutter; thin tube, flat disk-like cylinder
      {257, 3, 1.0, 0.9, 0.3, 10.0},  // odd size; fat torus, tall thin cylinder
  };
  for (const Variant& v : variants) {
    ParametricOptions o = options(GetParam(), v.resolution);
    o.gutter = v.gutter;
    o.major_radius = v.major;
    o.minor_radius = v.minor;
    o.radius = v.radius;
    o.height = v.height;
    o.base_vertices = 2000;
    SCOPED_TRACE(::testing::Message() << v.resolution << " gutter " << v.gutter);
    const ModelBundle m = makeParametricModel(o);
    EXPECT_GT(m.manifest["quality"]["atlas_coverage"].get<double>(), 0.05);
    expectSeamInvariants(o, m);
  }
}

/// Rasterizes the base mesh in uv space: every valid texel centre lies in some triangle, and the
/// triangle's position interpolated there is the texel's base position up to the chordal error.
void expectBaseMeshCoversValidTexels(const ModelBundle& m, double tolerance) {
  const BaseMesh& mesh = m.base_mesh;
  const int W = m.width, H = m.height;
  std::vector<uint8_t> covered(size_t(W) * H, 0);
  double worst = 0;
  for (size_t t = 0; t < mesh.position_indices.size(); ++t) {
    double u[3], v[3];
    V3 p[3];
    for (int k = 0; k < 3; ++k) {
      u[k] = uvToTexel(mesh.uvs[mesh.uv_indices[t][k]][0], W);  // texel-index coordinates
      v[k] = uvToTexel(mesh.uvs[mesh.uv_indices[t][k]][1], H);
      const auto& q = mesh.positions[mesh.position_indices[t][k]];
      p[k] = {q[0], q[1], q[2]};
    }
    rasterizeTriangle(u, v, W, H, [&](int x, int y, const std::array<double, 3>& w) {
      const size_t idx = size_t(y) * W + x;
      if (!m.valid[idx]) return;
      covered[idx] = 1;
      const V3 interpolated = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
      worst = std::max(worst, len(interpolated - pixel(m.base_position, idx)));
    });
  }
  size_t missing = 0;
  for (size_t idx = 0; idx < covered.size(); ++idx) missing += m.valid[idx] && !covered[idx];
  EXPECT_EQ(missing, 0u) << "valid texels outside every base triangle";
  EXPECT_LT(worst, tolerance) << "base mesh and base_position map disagree";
}

TEST_P(EveryShape, BaseMeshIsOrientedClosedAndOutsideTheSurface) {
  for (const int vertices : {16384, 64}) {
    SCOPED_TRACE(vertices);
    ParametricOptions o = options(GetParam(), 256);
    o.base_vertices = vertices;
    const ModelBundle m = makeParametricModel(o);
    const BaseMesh& mesh = m.base_mesh;
    ASSERT_EQ(mesh.positions.size(), mesh.normals.size());
    ASSERT_EQ(mesh.position_indices.size(), mesh.uv_indices.size());
    EXPECT_GT(double(mesh.positions.size()), 0.7 * vertices);
    EXPECT_LT(double(mesh.positions.size()), 1.5 * vertices + 32);
    const bool smooth = GetParam() == "torus" || GetParam() == "sphere";
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    double deepest = 0, worst_normal = 1;
    for (size_t t = 0; t < mesh.position_indices.size(); ++t) {
      const auto& pi = mesh.position_indices[t];
      const auto& ti = mesh.uv_indices[t];
      V3 p[3], nrm{};
      std::array<float, 2> uv[3];
      for (int k = 0; k < 3; ++k) {
        ASSERT_LT(pi[k], mesh.positions.size());
        ASSERT_LT(ti[k], mesh.uvs.size());
        const auto& q = mesh.positions[pi[k]];
        const auto& qn = mesh.normals[pi[k]];
        p[k] = {q[0], q[1], q[2]};
        nrm = nrm + V3{qn[0], qn[1], qn[2]};
        uv[k] = mesh.uvs[ti[k]];
        ASSERT_GE(uv[k][0], 0.0f);
        ASSERT_LE(uv[k][0], 1.0f);
        ASSERT_GE(uv[k][1], 0.0f);
        ASSERT_LE(uv[k][1], 1.0f);
        edges[{pi[k], pi[(k + 1) % 3]}] += 1;
      }
      const V3 face = cross(p[1] - p[0], p[2] - p[0]);
      ASSERT_GT(len(face), 0.0);
      const double agree = dot(face, nrm) / (len(face) * len(nrm));
      worst_normal = std::min(worst_normal, agree);
      // Charts are oriented like the surface: counter-clockwise in 3D is counter-clockwise in
      // (u = +x, v = +y) texel space.
      const double uv_area = (uv[1][0] - uv[0][0]) * (uv[2][1] - uv[0][1]) -
                             (uv[2][0] - uv[0][0]) * (uv[1][1] - uv[0][1]);
      ASSERT_GT(uv_area, 0.0) << "triangle " << t;
      for (int a = 0; a <= 4; ++a)
        for (int c = 0; a + c <= 4; ++c) {
          const V3 x = (a / 4.0) * p[0] + (c / 4.0) * p[1] + (1.0 - a / 4.0 - c / 4.0) * p[2];
          deepest = std::max(deepest, -signedDistance(o, m, x));
        }
    }
    EXPECT_GT(worst_normal, smooth && vertices > 1000 ? 0.98 : 0.5);
    EXPECT_LE(deepest, 1e-6) << "base mesh dips into the surface";
    // Closed 2-manifold, consistently oriented: each directed edge once, with its reverse.
    for (const auto& [edge, count] : edges) {
      ASSERT_EQ(count, 1) << "directed edge used twice";
      ASSERT_EQ(edges.count({edge.second, edge.first}), 1u) << "boundary edge";
    }
    if (vertices > 1000) {
      EXPECT_NEAR(m.manifest["shell_margin"].get<double>(), o.shell_margin, 1e-12);
      expectBaseMeshCoversValidTexels(m, 1e-2 * (GetParam() == "torus" ? 0.4 : 0.5));
    }
  }
}

TEST_P(EveryShape, ThicknessIsKnownFiniteAndAtLeastTheStartOffset) {
  // Thickness (docs/bundles.md): every texel with surface data (valid or seam-fed) has a known,
  // finite thickness of at least the ray's start offset (1e-5 of the diagonal) and at most the
  // diagonal; every other texel holds the sentinel.
  const Built& b = cached(GetParam(), 256);
  const ModelBundle& m = b.model;
  ASSERT_EQ(m.thickness.channels, 1);
  ASSERT_EQ(m.thickness.width, m.width);
  ASSERT_EQ(m.thickness.height, m.height);
  const double diagonal = m.diagonal();
  std::vector<uint8_t> data(m.valid.begin(), m.valid.end());
  for (const SeamEntry& e : m.seams) data[e.dst] = 1;
  size_t unknown = 0, bad = 0, stray = 0;
  double lo = 1e300;
  for (size_t i = 0; i < data.size(); ++i) {
    const float t = m.thickness.plane(0)[i];
    if (!data[i]) {
      stray += t != kUnknownThickness;
      continue;
    }
    if (t == kUnknownThickness) {
      ++unknown;
      continue;
    }
    bad += !std::isfinite(t) || !(t >= 0.99e-5 * diagonal) || !(t <= diagonal);
    lo = std::min(lo, double(t));
  }
  std::printf("%s: smallest thickness %.4f of the diagonal\n", GetParam().c_str(), lo / diagonal);
  EXPECT_EQ(unknown, 0u) << "texels with surface data and no exit";
  EXPECT_EQ(bad, 0u) << "thickness not finite or outside [1e-5, 1] diagonals";
  EXPECT_EQ(stray, 0u) << "texels without surface data with a thickness";
  const auto& q = m.manifest["quality"]["thickness"];
  EXPECT_EQ(q["unknown_fraction"].get<double>(), 0.0);
  EXPECT_NEAR(q["min_rel"].get<double>(), lo / diagonal, 1e-6);
  EXPECT_GT(q["median_rel"].get<double>(), q["min_rel"].get<double>() * (1 - 1e-6));
  EXPECT_TRUE(m.manifest["seconds"]["thickness"].is_number());
}

INSTANTIATE_TEST_SUITE_P(Parametric, EveryShape,
                         ::testing::Values("torus", "sphere", "cylinder", "cggm-cylinder",
                                           "relief-cylinder"),
                         [](const auto& param_info) {
                           std::string s = param_info.param;
                           std::replace(s.begin(), s.end(), '-', '_');
                           return s;
                         });

// -----------------------------------------------------------------------------------------------
// Shape-specific checks.

TEST(Parametric, TorusDefaultBaseMeshHas16384Vertices) {
  const ModelBundle& m = cached("torus", 256).model;
  EXPECT_EQ(m.base_mesh.positions.size(), 16384u);
  EXPECT_EQ(m.base_mesh.position_indices.size(), 2u * 16384u);
  EXPECT_EQ(m.base_mesh.uvs.size(), 129u * 129u);  // the periodic seams have their own uvs
  // Base vertices are exact shell points: B = S + margin * N.
  const double margin = m.manifest["shell_margin"].get<double>() * 0.4;
  for (const auto& q : m.base_mesh.positions) {
    const double d = std::hypot(std::hypot(q[0], q[1]) - 1.0, q[2]) - 0.4;
    ASSERT_NEAR(d, margin, 1e-6);
  }
  EXPECT_EQ(m.manifest["charts"], 1);
  EXPECT_NEAR(m.max_displacement, 0.9 * 0.4 + margin, 1e-6);
}

TEST(Parametric, TorusPeriodicSeamsAreExactTexelCopies) {
  const ModelBundle& m = cached("torus", 256).model;
  const int W = m.width, g = m.gutter, n = W - 2 * g;
  EXPECT_EQ(m.seams.size(), size_t(W) * W - size_t(n) * n);
  for (const SeamEntry& e : m.seams) {
    const int x = int(e.dst % W), y = int(e.dst / W);
    const int px = g + ((x - g) % n + n) % n, py = g + ((y - g) % n + n) % n;
    ASSERT_EQ(e.src[0], uint32_t(py * W + px));
    ASSERT_EQ(e.weight[0], 1.0f);
    // The gutter's base data is the partner's (same surface point).
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(m.base_position.plane(c)[e.dst], m.base_position.plane(c)[e.src[0]], 1e-6);
  }
}

TEST(Parametric, CylinderTexelDensityIsUniformAndRimsAreSeams) {
  const Built& b = cached("cylinder", 512);
  const ModelBundle& m = b.model;
  EXPECT_EQ(m.manifest["charts"], 3);
  std::vector<double> sizes;
  for (size_t idx = 0; idx < m.valid.size(); ++idx)
    if (m.valid[idx]) {
      sizes.push_back(len(pixel(m.surface_derivatives, idx, 0)));
      sizes.push_back(len(pixel(m.surface_derivatives, idx, 3)));
    }
  std::sort(sizes.begin(), sizes.end());
  const double median = sizes[sizes.size() / 2];
  // Texels next to the rim see the fold in their central differences; look at the bulk.
  EXPECT_GT(sizes[sizes.size() / 100], 0.85 * median);
  EXPECT_LT(sizes[sizes.size() * 99 / 100], 1.15 * median);
  // Across the rims: a side gutter texel above the top holds the cap (normal +y, y = h/2) and a
  // cap gutter texel outside the disk holds the side (radial normal). Found as gutter texels
  // whose valid atlas neighbours have base normals of the other kind.
  const double top = 0.5 * b.options.height, rho = 0.5 * b.options.radius;
  const int W = m.width;
  size_t side_to_cap = 0, cap_to_side = 0;
  for (const SeamEntry& e : m.seams) {
    const V3 nb = pixel(m.base_normal, e.dst);
    const int x = int(e.dst % W), y = int(e.dst / W);
    bool fold = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (x + dx < 0 || y + dy < 0 || x + dx >= W || y + dy >= m.height) continue;
        const size_t k = size_t(y + dy) * W + (x + dx);
        if (m.valid[k] && dot(pixel(m.base_normal, k), nb) < 0.5) fold = true;
      }
    if (!fold) continue;
    for (int t = 0; t < 4; ++t) {
      if (e.weight[t] > 0) {
        ASSERT_GT(dot(pixel(m.base_normal, e.src[t]), nb), 0.99);
      }
    }
    const V3 s = surfaceAt(m, e.dst);
    if (std::abs(nb.y) > 0.99) {
      ++side_to_cap;
      EXPECT_NEAR(std::abs(s.y), top, 1e-5);
      EXPECT_LT(std::hypot(s.x, s.z), rho);
    } else {
      ++cap_to_side;
      EXPECT_NEAR(std::hypot(s.x, s.z), rho, 1e-5);
      EXPECT_LT(std::abs(s.y), top);
    }
  }
  EXPECT_GT(side_to_cap, 0u);
  EXPECT_GT(cap_to_side, 0u);
}

TEST(Parametric, CylinderMeanCurvatureAwayFromTheRims) {
  const Built& b = cached("cylinder", 512);
  const ModelBundle& m = b.model;
  const double rho = 0.5 * b.options.radius, top = 0.5 * b.options.height;
  double worst_side = 0, worst_cap = 0;
  for (size_t idx = 0; idx < m.valid.size(); ++idx) {
    if (!m.valid[idx]) continue;
    const V3 s = surfaceAt(m, idx);
    const double H = meanCurvature(m, idx);
    const bool cap = std::abs(pixel(m.base_normal, idx).y) > 0.5;
    if (cap && std::hypot(s.x, s.z) < 0.95 * rho) worst_cap = std::max(worst_cap, std::abs(H));
    if (!cap && std::abs(s.y) < 0.95 * top)
      worst_side = std::max(worst_side, std::abs(H * 2 * rho - 1));
  }
  EXPECT_LT(worst_side, 1e-4);
  EXPECT_LT(worst_cap, 1e-4);
}

TEST(Parametric, CggmCylinderSpellsWithMaterialOneFacingPlusZ) {
  const ModelBundle& m = cached("cggm-cylinder", 512).model;
  size_t ones = 0, zeros = 0, gutter_ones = 0;
  for (size_t idx = 0; idx < m.valid.size(); ++idx) {
    if (!m.valid[idx]) {
      gutter_ones += m.material[idx] == 1;
      continue;
    }
    if (m.material[idx] == 1) {
      ++ones;
      const V3 s = surfaceAt(m, idx);
      ASSERT_GT(s.z, 0.0) << "letters face +z";
      ASSERT_LT(std::abs(s.y), 0.31 * 2.0) << "letters span 60% of the height";
      ASSERT_NEAR(std::hypot(s.x, s.z), 0.5, 1e-5) << "letters are on the side";
    } else {
      ASSERT_EQ(m.material[idx], 0);
      ++zeros;
    }
  }
  EXPECT_GT(ones, 1000u);
  EXPECT_GT(zeros, ones);
  EXPECT_GT(gutter_ones, 0u) << "gutters carry their partner's material";
  // Plain cylinder has only material 0.
  const ModelBundle& plain = cached("cylinder", 256).model;
  EXPECT_TRUE(
      std::all_of(plain.material.begin(), plain.material.end(), [](uint8_t v) { return v == 0; }));
}

TEST(Parametric, ReliefCylinderHasVaryingDisplacementAndPlainRims) {
  const Built& b = cached("relief-cylinder", 512);
  const ModelBundle& m = b.model;
  const double rho = 0.5 * b.options.radius, h = b.options.height;
  const double relief_max = m.manifest["shape"]["relief_max"].get<double>();
  EXPECT_NEAR(relief_max, 0.08 * rho, 1e-12);
  double lo = 1e9, hi = -1e9;
  for (size_t idx = 0; idx < m.valid.size(); ++idx) {
    if (!m.valid[idx]) continue;
    const V3 s = surfaceAt(m, idx);
    const V3 nb = pixel(m.base_normal, idx);
    if (std::abs(nb.y) > 0.5) {  // caps: plain offset
      ASSERT_NEAR(std::abs(s.y), 0.5 * h, 1e-5);
      continue;
    }
    const double d0 = m.displacement.plane(0)[idx];
    lo = std::min(lo, d0);
    hi = std::max(hi, d0);
    const double r = std::hypot(s.x, s.z);
    ASSERT_GE(r, rho - 1e-5);
    ASSERT_LE(r, rho + relief_max + 1e-5);
    if (0.5 * h - std::abs(s.y) < 0.05 * h) {
      ASSERT_NEAR(r, rho, 1e-5) << "relief fades at rims";
    }
  }
  EXPECT_GT(hi - lo, 0.9 * relief_max);
  // Where the relief peaks, d0 is the margin alone; the shell depth adds the relief.
  EXPECT_NEAR(m.max_displacement, 0.9 * rho + lo + relief_max, 1e-4);
}

TEST(Parametric, DeterministicAcrossRuns) {
  const ModelBundle a = makeParametricModel(options("sphere", 128));
  const ModelBundle c = makeParametricModel(options("sphere", 128));
  EXPECT_EQ(a.base_position.data, c.base_position.data);
  EXPECT_EQ(a.surface_derivatives.data, c.surface_derivatives.data);
  ASSERT_EQ(a.seams.size(), c.seams.size());
  for (size_t k = 0; k < a.seams.size(); ++k) {
    ASSERT_EQ(a.seams[k].dst, c.seams[k].dst);
    for (int t = 0; t < 4; ++t) {
      ASSERT_EQ(a.seams[k].src[t], c.seams[k].src[t]);
      ASSERT_EQ(a.seams[k].weight[t], c.seams[k].weight[t]);
    }
  }
}

// -----------------------------------------------------------------------------------------------
// Thickness against the closed forms: the ray from S along -N_B to where it leaves the shape.

/// Texels with surface data (valid or seam-fed).
std::vector<uint8_t> dataTexels(const ModelBundle& m) {
  std::vector<uint8_t> data(m.valid.begin(), m.valid.end());
  for (const SeamEntry& e : m.seams) data[e.dst] = 1;
  return data;
}

TEST(Parametric, TorusThicknessIsTheTubeDiameter) {
  // -N_B points at the tube's centre circle in the plane through the axis, so every ray crosses
  // the tube along a diameter: 2r, at the outer equator as everywhere else.
  const Built& b = cached("torus", 256);
  const ModelBundle& m = b.model;
  const double R = b.options.major_radius, r = b.options.minor_radius;
  const std::vector<uint8_t> data = dataTexels(m);
  double worst = 0, worst_equator = 0;
  size_t equator = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    if (!data[i]) continue;
    const double err = std::abs(double(m.thickness.plane(0)[i]) - 2 * r);
    worst = std::max(worst, err);
    const V3 s = surfaceAt(m, i);
    if (std::abs(s.z) < 0.02 * r && std::hypot(s.x, s.y) > R) {  // outer equator
      ++equator;
      worst_equator = std::max(worst_equator, err);
    }
  }
  std::printf("torus thickness - 2r: worst %.2e (outer equator %.2e, %zu texels)\n", worst,
              worst_equator, equator);
  EXPECT_GT(equator, 200u);
  EXPECT_LT(worst_equator, 1e-6);
  EXPECT_LT(worst, 1e-6);
}

TEST(Parametric, SphereThicknessIsTheDiameterEverywhere) {
  const Built& b = cached("sphere", 256);
  const ModelBundle& m = b.model;
  const std::vector<uint8_t> data = dataTexels(m);
  double worst = 0;
  size_t n = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    if (!data[i]) continue;
    ++n;
    worst = std::max(worst, std::abs(double(m.thickness.plane(0)[i]) - 2 * b.options.radius));
  }
  std::printf("sphere thickness - 2R: worst %.2e over %zu texels\n", worst, n);
  EXPECT_LT(worst, 1e-6);
}

TEST(Parametric, CylinderThicknessIsTheDiameterOnTheSideAndTheHeightOnTheCaps) {
  for (const char* shape : {"cylinder", "cggm-cylinder"}) {
    SCOPED_TRACE(shape);
    const Built& b = cached(shape, 256);
    const ModelBundle& m = b.model;
    const double diameter = b.options.radius, height = b.options.height;  // rho = radius / 2
    const std::vector<uint8_t> data = dataTexels(m);
    double worst_side = 0, worst_cap = 0;
    size_t side = 0, cap = 0;
    for (size_t i = 0; i < data.size(); ++i) {
      if (!data[i]) continue;
      const V3 nb = pixel(m.base_normal, i);
      const double t = m.thickness.plane(0)[i];
      if (std::abs(nb.y) < 1e-6) {  // radial: through the axis to the other side
        ++side;
        worst_side = std::max(worst_side, std::abs(t - diameter));
      } else {
        ASSERT_NEAR(std::abs(nb.y), 1.0, 1e-6);  // a cap: straight through to the other cap
        ++cap;
        worst_cap = std::max(worst_cap, std::abs(t - height));
      }
    }
    std::printf("%s thickness: side - 2 rho worst %.2e (%zu), cap - h worst %.2e (%zu)\n", shape,
                worst_side, side, worst_cap, cap);
    EXPECT_GT(side, 1000u);
    EXPECT_GT(cap, 1000u);
    EXPECT_LT(worst_side, 1e-6);
    EXPECT_LT(worst_cap, 1e-6);
  }
}

TEST(Parametric, ReliefCylinderThicknessSpansTheReliefOnBothSides) {
  // A side ray runs radially at its height through the axis and leaves at the opposite angle:
  // its thickness is the radius of S plus the radius of the opposite side's S (relief
  // included), found at the texel of the same row whose N_B is opposite.
  const Built& b = cached("relief-cylinder", 256);
  const ModelBundle& m = b.model;
  const int W = m.width;
  std::map<std::pair<int, long long>, double> radius;  // (row, angle key) -> |S_xz|
  auto angleKey = [](V3 nb) { return std::llround(std::atan2(nb.z, nb.x) * 1e5); };
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const V3 nb = pixel(m.base_normal, i);
    if (std::abs(nb.y) > 1e-6) continue;
    const V3 s = surfaceAt(m, i);
    radius[{int(i / size_t(W)), angleKey(nb)}] = std::hypot(s.x, s.z);
  }
  double worst = 0, spread_lo = 1e300, spread_hi = 0;
  size_t checked = 0, caps = 0;
  double worst_cap = 0;
  for (size_t i = 0; i < m.valid.size(); ++i) {
    if (!m.valid[i]) continue;
    const V3 nb = pixel(m.base_normal, i);
    const double t = m.thickness.plane(0)[i];
    if (std::abs(nb.y) > 1e-6) {
      ++caps;
      worst_cap = std::max(worst_cap, std::abs(t - b.options.height));
      continue;
    }
    const auto it = radius.find({int(i / size_t(W)), angleKey(-1.0 * nb)});
    if (it == radius.end()) continue;
    const V3 s = surfaceAt(m, i);
    const double expected = std::hypot(s.x, s.z) + it->second;
    worst = std::max(worst, std::abs(t - expected));
    spread_lo = std::min(spread_lo, t);
    spread_hi = std::max(spread_hi, t);
    ++checked;
  }
  std::printf(
      "relief-cylinder thickness: %zu side texels within %.2e of both radii (%.4f .. "
      "%.4f), caps within %.2e of h\n",
      checked, worst, spread_lo, spread_hi, worst_cap);
  EXPECT_GT(checked, 10000u);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(spread_hi - spread_lo, 0.5 * m.manifest["shape"]["relief_max"].get<double>());
  EXPECT_GT(caps, 1000u);
  EXPECT_LT(worst_cap, 1e-6);
}

TEST(Parametric, ThicknessRoundTripsThroughTheBundle) {
  const ModelBundle& m = cached("torus", 256).model;
  const test::TempDir tmp("parametric");
  writeModelBundle(tmp / "torus.model", m);
  const ModelBundle r = readModelBundle(tmp / "torus.model");
  EXPECT_EQ(r.thickness.channels, 1);
  EXPECT_EQ(r.thickness.data, m.thickness.data);
  EXPECT_EQ(r.manifest["quality"]["thickness"], m.manifest["quality"]["thickness"]);
}

TEST(Parametric, Torus1024BuildsQuickly) {
  const auto start = std::chrono::steady_clock::now();
  const ModelBundle m = makeParametricModel(options("torus", 1024));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("torus 1024^2: %.3f s (manifest: %.3f s, of which thickness %.3f s)\n", s,
              m.manifest["seconds"]["total"].get<double>(),
              m.manifest["seconds"]["thickness"].get<double>());
  EXPECT_LT(s, 20.0);  // loose: sanitizer and debug builds run here too
}

}  // namespace
}  // namespace windworn
