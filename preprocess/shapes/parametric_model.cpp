// The parametric producer (parametric.h, docs/design.md §2 "Parametric producer"): a built-in shape
// (shape.h) to a model bundle. Valid texels take the chart's own parameterization; gutter texels
// the unfolded surface point and a seam entry whose taps are the valid bilinear neighbours of
// that point's location in the chart that owns it. The surface S is evaluated in double and its
// derivatives come from the shared stencil (surface_derivatives.h). The base mesh's margin is
// enlarged until its triangles (chords of the shell) lie on or outside S. The thickness map
// traces the exact shape's signed distance along -N_B from every texel's S.
#include "windworn/parametric.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "common/parallel_for.h"
#include "common/seam_taps.h"
#include "common/thickness.h"
#include "common/vec.h"
#include "shapes/shape.h"
#include "windworn/error.h"
#include "windworn/surface_derivatives.h"

namespace windworn {
namespace {

using namespace shapes;

constexpr double kOmega = 1.9;  // over-relaxation of the thickness rays' steps

/// Deepest point of the base mesh inside S (0 when the mesh lies on or outside S), sampled on
/// a barycentric grid of every triangle.
double basePenetration(const Shape& shape, const BaseMesh& mesh) {
  constexpr int kSteps = 4;
  double deepest = 0;
  for (const auto& t : mesh.position_indices) {
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const auto& q = mesh.positions[t[size_t(k)]];
      p[k] = {q[0], q[1], q[2]};
    }
    for (int a = 0; a <= kSteps; ++a)
      for (int b = 0; a + b <= kSteps; ++b) {
        const double wa = double(a) / kSteps, wb = double(b) / kSteps;
        const glm::dvec3 x = wa * p[0] + wb * p[1] + (1.0 - wa - wb) * p[2];
        deepest = std::max(deepest, -shape.signedDistance(x));
      }
  }
  return deepest;
}

struct Atlas {
  int W = 0, H = 0, g = 0;
  std::vector<int16_t> chart_of;  // owning chart of valid and gutter texels, -1 elsewhere
  std::vector<uint8_t> valid, gutter;
};

/// Marks valid texels (centres in the chart domain) and gutter texels (within g texels,
/// Chebyshev, of a valid texel of the same chart, inside the chart's tile).
Atlas classifyTexels(const Shape& shape, int W, int H, int g) {
  Atlas a;
  a.W = W;
  a.H = H;
  a.g = g;
  a.chart_of.assign(size_t(W) * H, -1);
  a.valid.assign(size_t(W) * H, 0);
  a.gutter.assign(size_t(W) * H, 0);
  constexpr int kFar = 1 << 20;
  const auto& charts = shape.charts();
  for (size_t c = 0; c < charts.size(); ++c) {
    const Chart& ch = charts[c];
    WINDWORN_CHECK(ch.x0 >= 0 && ch.y0 >= 0 && ch.x0 + ch.w <= W && ch.y0 + ch.h <= H);
    std::vector<uint8_t> in(size_t(ch.w) * ch.h, 0);
    for (int y = 0; y < ch.h; ++y)
      for (int x = 0; x < ch.w; ++x) {
        const int ax = ch.x0 + x, ay = ch.y0 + y;
        if (!shape.inDomain(int(c), ax - ch.ox, ay - ch.oy)) continue;
        const size_t idx = size_t(ay) * W + ax;
        WINDWORN_CHECK(a.chart_of[idx] < 0);
        in[size_t(y) * ch.w + x] = 1;
        a.valid[idx] = 1;
        a.chart_of[idx] = int16_t(c);
      }
    // Separable dilation by g: rows, then columns.
    std::vector<uint8_t> rows(in.size(), 0);
    for (int y = 0; y < ch.h; ++y) {
      int last = -kFar;  // column of the last valid texel seen going right
      for (int x = 0; x < ch.w; ++x) {
        if (in[size_t(y) * ch.w + x]) last = x;
        if (x - last <= g) rows[size_t(y) * ch.w + x] = 1;
      }
      last = kFar;
      for (int x = ch.w - 1; x >= 0; --x) {
        if (in[size_t(y) * ch.w + x]) last = x;
        if (last - x <= g) rows[size_t(y) * ch.w + x] = 1;
      }
    }
    for (int x = 0; x < ch.w; ++x) {
      std::vector<uint8_t> col(size_t(ch.h), 0);
      int last = -kFar;
      for (int y = 0; y < ch.h; ++y) {
        if (rows[size_t(y) * ch.w + x]) last = y;
        if (y - last <= g) col[size_t(y)] = 1;
      }
      last = kFar;
      for (int y = ch.h - 1; y >= 0; --y) {
        if (rows[size_t(y) * ch.w + x]) last = y;
        if (last - y <= g) col[size_t(y)] = 1;
      }
      for (int y = 0; y < ch.h; ++y) {
        const size_t idx = size_t(ch.y0 + y) * W + (ch.x0 + x);
        if (!col[size_t(y)] || in[size_t(y) * ch.w + x]) continue;
        WINDWORN_CHECK(a.chart_of[idx] < 0);
        a.gutter[idx] = 1;
        a.chart_of[idx] = int16_t(c);
      }
    }
  }
  return a;
}

/// The seam entry of gutter texel `dst` whose partner is at local (i, j) of `chart`: bilinear
/// taps restricted to valid texels of that chart (weights renormalized), or the nearest valid
/// texel of that chart when no tap is valid.
SeamEntry makeSeamEntry(uint32_t dst, const Shape& shape, const Atlas& atlas, int chart, double i,
                        double j) {
  const Chart& ch = shape.charts()[size_t(chart)];
  auto texel = [&](int ii, int jj, size_t& idx) {
    if (ch.period_u > 0) ii = wrapIndex(ii, ch.period_u);
    if (ch.period_v > 0) jj = wrapIndex(jj, ch.period_v);
    const int x = ch.ox + ii, y = ch.oy + jj;
    if (!ch.inTile(x, y)) return false;
    idx = size_t(y) * atlas.W + x;
    return atlas.valid[idx] != 0 && atlas.chart_of[idx] == chart;
  };
  SeamEntry e;
  WINDWORN_CHECK(seamTaps(dst, i, j, std::max(ch.w, ch.h), texel, e));
  return e;
}

/// The thickness at S along the inward unit `dir` (docs/bundles.md, thickness.exr): sphere
/// tracing of the shape's signed distance from `epsilon` inside S to where it turns >= 0. Each
/// step goes the clearance c (insideClearance: no step passes the surface), at least `epsilon`
/// (an outside sliver thinner than that, at a grazing exit, is passed over). Over-relaxed
/// (Keinert et al. 2014, "Enhanced sphere tracing") a step goes kOmega c when the clearance
/// back from where it lands covers the rest of it, else the ray falls back to plain steps. The
/// last step is refined by the Illinois method. kUnknownThickness when the ray does not start
/// inside, or runs past `reach` or out of steps.
float exitDistance(const Shape& shape, glm::dvec3 s, glm::dvec3 dir, double epsilon, double reach) {
  constexpr int kMaxSteps = 1 << 16;
  const double tolerance = 1e-4 * epsilon;  // on the distance value at the exit
  double omega = kOmega;
  double t = epsilon;
  double f = shape.signedDistance(s + t * dir);
  if (!(f < 0)) return kUnknownThickness;
  double clearance = shape.insideClearance(s + t * dir, dir, f);
  for (int step = 0; step < kMaxSteps; ++step) {
    if (-f <= tolerance) return float(t);
    double next = t + std::max(omega * clearance, epsilon);
    double f_next = shape.signedDistance(s + next * dir);
    // Inside all the way when the clearance back from next reaches the clearance from t.
    if (omega > 1 &&
        !(f_next < 0 &&
          clearance + shape.insideClearance(s + next * dir, -1.0 * dir, f_next) >= next - t)) {
      omega = 1;  // plain steps from here
      next = t + std::max(clearance, epsilon);
      f_next = shape.signedDistance(s + next * dir);
    }
    if (next > reach) return kUnknownThickness;
    if (f_next < 0) {
      t = next;
      f = f_next;
      clearance = shape.insideClearance(s + t * dir, dir, f);
      continue;
    }
    if (f_next <= tolerance) return float(next);
    // Inside at lo, outside at hi: regula falsi, halving the kept end's value when the same end
    // is kept twice (Illinois).
    double lo = t, f_lo = f, hi = next, f_hi = f_next;
    int kept = 0;  // the end kept by the last step: -1 hi (lo moved), +1 lo (hi moved)
    for (int it = 0; it < 64 && hi - lo > tolerance; ++it) {
      double mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
      if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
      const double f_mid = shape.signedDistance(s + mid * dir);
      if (std::abs(f_mid) <= tolerance) return float(mid);
      if (f_mid < 0) {
        lo = mid;
        f_lo = f_mid;
        if (kept == -1) f_hi *= 0.5;
        kept = -1;
      } else {
        hi = mid;
        f_hi = f_mid;
        if (kept == 1) f_lo *= 0.5;
        kept = 1;
      }
    }
    return float(0.5 * (lo + hi));
  }
  return kUnknownThickness;
}

std::unique_ptr<Shape> makeShape(const ParametricOptions& o, const std::string& source) {
  if (o.shape == "torus") return makeTorus(o, source);
  if (o.shape == "sphere") return makeSphere(o, source);
  if (o.shape == "cylinder") return makeCylinder(o, source);
  if (o.shape == "cggm-cylinder") return makeCggmCylinder(o, source);
  return makeReliefCylinder(o, source);
}

void validate(const ParametricOptions& o, const std::string& source) {
  const auto names = parametricShapeNames();
  if (std::find(names.begin(), names.end(), o.shape) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError(source, fmt::format("unknown built-in shape '{}' (valid: {})", o.shape, list));
  }
  if (o.resolution < 64 || o.resolution > 8192)
    throw InputError(source, fmt::format("resolution {} outside [64, 8192]", o.resolution));
  if (o.gutter < 2 || o.gutter > 64)
    throw InputError(source, fmt::format("gutter {} outside [2, 64]", o.gutter));
  if (o.base_vertices < 64 || o.base_vertices > (1 << 24))
    throw InputError(source,
                     fmt::format("base_vertices {} outside [64, {}]", o.base_vertices, 1 << 24));
  auto positive = [&](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw InputError(source, fmt::format("{} must be positive and finite (got {})", name, v));
  };
  if (!(o.shell_margin > 0) || !(o.shell_margin <= 0.5))
    throw InputError(source, fmt::format("shell_margin {} outside (0, 0.5]", o.shell_margin));
  if (o.shape == "torus") {
    positive(o.major_radius, "major_radius");
    positive(o.minor_radius, "minor_radius");
    if (o.minor_radius >= o.major_radius)
      throw InputError(source, fmt::format("minor_radius {} must be smaller than major_radius {}",
                                           o.minor_radius, o.major_radius));
  } else if (o.shape == "sphere") {
    positive(o.radius, "radius");
  } else {
    positive(o.radius, "radius");
    positive(o.height, "height");
  }
}

}  // namespace

std::vector<std::string> parametricShapeNames() {
  return {"torus", "sphere", "cylinder", "cggm-cylinder", "relief-cylinder"};
}

ModelBundle makeParametricModel(const ParametricOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string source = "builtin:" + options.shape;
  validate(options, source);
  std::unique_ptr<Shape> shape = makeShape(options, source);
  const int W = options.resolution, H = options.resolution, g = options.gutter;

  // Shell margin: the requested one, enlarged until the base mesh's triangles (chords of the
  // shell) lie on or outside S.
  const double scale = shape->marginScale();
  double margin = options.shell_margin * scale;
  BaseMesh base;
  for (int iter = 0;; ++iter) {
    shape->setMargin(margin);
    base = shape->baseMesh(options.base_vertices);
    const double depth = basePenetration(*shape, base);
    if (depth <= 0) break;
    WINDWORN_CHECK(iter < 16);
    margin += 1.25 * depth + 1e-9 * scale;
  }
  shape->checkMargin(source);

  const Atlas atlas = classifyTexels(*shape, W, H, g);
  const size_t texels = size_t(W) * H;

  ModelBundle m = allocateModel(W, H, g);
  m.max_displacement = float(shape->maxDisplacement());
  m.valid = atlas.valid;

  std::vector<glm::dvec3> S(texels, glm::dvec3{});  // the surface at valid and gutter texels
  auto store = [&](size_t idx, const SurfaceSample& s, bool with_normal) {
    S[idx] = s.s;
    const glm::dvec3* v[2] = {&s.b, &s.nb};
    PlanarImage* img[2] = {&m.base_position, &m.base_normal};
    for (int k = 0; k < 2; ++k) {
      img[k]->plane(0)[idx] = float(v[k]->x);
      img[k]->plane(1)[idx] = float(v[k]->y);
      img[k]->plane(2)[idx] = float(v[k]->z);
    }
    m.displacement.plane(0)[idx] = float(s.d0);
    if (with_normal) {
      m.original_normal.plane(0)[idx] = float(s.n.x);
      m.original_normal.plane(1)[idx] = float(s.n.y);
      m.original_normal.plane(2)[idx] = float(s.n.z);
    }
  };

  // Valid texels: the chart's own parameterization.
  const auto& charts = shape->charts();
  parallelFor(H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!atlas.valid[idx]) continue;
      const int c = atlas.chart_of[idx];
      const Chart& ch = charts[size_t(c)];
      store(idx, shape->eval(c, x - ch.ox, y - ch.oy, false), false);
      m.material[idx] = shape->material(c, x - ch.ox, y - ch.oy);
    }
  });

  // Gutter texels: the unfolded surface point, its partner's seam entry and material.
  std::vector<std::vector<SeamEntry>> row_seams(static_cast<size_t>(H));
  parallelFor(H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!atlas.gutter[idx]) continue;
      const int c = atlas.chart_of[idx];
      const Chart& ch = charts[size_t(c)];
      const Unfolded u = shape->unfold(c, x - ch.ox, y - ch.oy);
      store(idx, u.sample, true);
      const SeamEntry e = makeSeamEntry(uint32_t(idx), *shape, atlas, u.chart, u.i, u.j);
      int heaviest = 0;
      for (int k = 1; k < 4; ++k)
        if (e.weight[k] > e.weight[heaviest]) heaviest = k;
      m.material[idx] = m.material[e.src[heaviest]];
      row_seams[size_t(y)].push_back(e);
    }
  });
  for (auto& r : row_seams) m.seams.insert(m.seams.end(), r.begin(), r.end());

  // Surface derivatives (central differences in texel steps, double) and the original normal
  // at valid texels. Every neighbour is a valid or gutter texel of the same chart.
  parallelFor(H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!atlas.valid[idx]) continue;
      const int c = atlas.chart_of[idx];
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          WINDWORN_CHECK(atlas.chart_of[size_t(y + dy) * W + (x + dx)] == c);
      const SurfaceDerivatives d = surfaceDerivatives(S.data(), W, x, y);
      storeSurfaceDerivatives(m.surface_derivatives, idx, d);
      const glm::dvec3 n = normalizeOrZero(glm::cross(d.su, d.sv));
      m.original_normal.plane(0)[idx] = float(n.x);
      m.original_normal.plane(1)[idx] = float(n.y);
      m.original_normal.plane(2)[idx] = float(n.z);
    }
  });

  m.base_mesh = std::move(base);

  glm::dvec3 lo{}, hi{};
  shape->bbox(lo, hi);
  const double diagonal = glm::length(hi - lo);

  // Thickness at valid and gutter texels: from S along -N_B (the stored base normal) to where
  // the ray leaves the exact shape.
  const auto thickness_start = std::chrono::steady_clock::now();
  parallelFor(H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (atlas.chart_of[idx] < 0) continue;
      const glm::dvec3 nb = normalizeOrZero(
          {m.base_normal.plane(0)[idx], m.base_normal.plane(1)[idx], m.base_normal.plane(2)[idx]});
      if (glm::length(nb) == 0) continue;
      m.thickness.plane(0)[idx] =
          exitDistance(*shape, S[idx], -1.0 * nb, kThicknessEpsilonRel * diagonal, 2.0 * diagonal);
    }
  });
  const double thickness_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - thickness_start).count();

  size_t valid_count = 0;
  for (const uint8_t v : atlas.valid) valid_count += v;
  const size_t faces = m.base_mesh.position_indices.size();
  const size_t verts = m.base_mesh.positions.size();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json& j = m.manifest;
  j["format"] = "windworn-model";
  j["source"] = source;
  j["units"] = "model";
  j["shape"] = shape->parameters();
  j["bbox"] = {{"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}};
  j["atlas"] = {{"width", W}, {"height", H}, {"gutter", g}};
  j["charts"] = charts.size();
  j["base_faces"] = faces;
  j["base_vertices"] = verts;
  j["max_displacement"] = m.max_displacement;
  j["shell_margin"] = margin / scale;
  j["quality"] = {{"hausdorff_rel", 0.0},
                  {"ray_hit_fraction", 1.0},
                  {"atlas_coverage", double(valid_count) / double(texels)},
                  {"heightfield_violations", 0},
                  {"base_faces", faces},
                  {"charts", charts.size()},
                  {"thickness", thicknessSummary(m.thickness, m.valid, diagonal)}};
  j["seconds"] = {{"thickness", thickness_seconds}, {"total", seconds}};
  j["preprocess"] = {{"resolution", options.resolution},
                     {"gutter", g},
                     {"base_vertices", options.base_vertices},
                     {"shell_margin", options.shell_margin}};
  return m;
}

}  // namespace windworn