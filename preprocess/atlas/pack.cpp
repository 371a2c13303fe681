// Packing and the seam table (docs/design.md §2 steps 4-5).
//
// Density: one texel density rho (texels per model unit) for every chart, so texel area is
// proportional to 3D area; the largest rho that packs is searched (secant steps from the used
// height, then bisection).
// Packing: each chart is turned to its minimum-area bounding rectangle, rasterized at rho
// (valid texels: centres inside a uv triangle), dilated by the gutter (Chebyshev) and placed
// with a "tetris" skyline: per atlas column the lowest free row; a footprint drops onto it as
// low as its bottom profile allows, in four orientations, scored by its top row plus the mean
// gap it leaves below. Footprints never overlap, so every gutter texel has exactly one chart
// and no stencil of one chart reads another's texels. The texels are classified again from the
// float-rounded uvs the bundle stores; if rounding ever makes two charts claim a texel, the
// packing is redone with one texel more of margin.
// Seams: a gutter texel g of chart c takes the base point found by walking the straight
// texel-space segment from the nearest valid texel centre of c to g's centre across the base
// triangles, unfolding each triangle past c's border into the plane of the previous one
// (isometrically, about the shared 3D edge), so the texel grid continues across the seam as if
// the surface were flat there. The triangle the walk ends in gives the 3D point and the partner
// location in its own chart; the seam entry holds that location's bilinear taps restricted to
// the chart's valid texels, weights renormalized.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "atlas/internal.h"
#include "common/seam_taps.h"
#include "windworn/error.h"

namespace windworn::atlas {

namespace {

constexpr double kInside = -1e-9;  // barycentric tolerance of the texel-centre test

/// Convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<glm::dvec2> convexHull(std::vector<glm::dvec2> p) {
  std::sort(p.begin(), p.end(),
            [](glm::dvec2 a, glm::dvec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  if (p.size() < 3) return p;
  std::vector<glm::dvec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && orient(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && orient(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

/// The rotation angle that makes the hull's bounding rectangle smallest (wider than tall).
double bestRotation(const std::vector<glm::dvec2>& uv) {
  const std::vector<glm::dvec2> hull = convexHull(uv);
  double best_area = std::numeric_limits<double>::max(), best = 0;
  bool best_wide = true;
  for (size_t i = 0; i < hull.size(); ++i) {
    const glm::dvec2 e = hull[(i + 1) % hull.size()] - hull[i];
    const double angle = -std::atan2(e.y, e.x);
    const double c = std::cos(angle), s = std::sin(angle);
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const glm::dvec2 q : hull) {
      const double x = c * q.x - s * q.y, y = s * q.x + c * q.y;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
    const double area = (x1 - x0) * (y1 - y0);
    if (area < best_area * (1 - 1e-9)) {
      best_area = area;
      best = angle;
      best_wide = (x1 - x0) >= (y1 - y0);
    }
  }
  return best_wide ? best : best + 0.5 * std::numbers::pi;
}

/// A chart's raster at one density and orientation.
struct Footprint {
  int w = 0, h = 0;              // raster size
  glm::dvec2 shift{};            // local texel coords = rho * R uv + shift
  std::vector<uint8_t> mask;     // valid dilated by gutter + 1
  std::vector<int> bottom, top;  // per column: lowest / highest footprint row (-1 = empty)
  int height = 0;                // max top + 1
};

struct ChartFrame {
  double angle = 0;                 // rotation of the chart's uv
  std::vector<glm::dvec2> rotated;  // R(angle) uv
};

/// The chart's local texel coordinates at density rho, orientation o (0 or 90 degrees more).
std::vector<glm::dvec2> localCoordinates(const ChartFrame& f, double rho, int o) {
  std::vector<glm::dvec2> q(f.rotated.size());
  for (size_t i = 0; i < q.size(); ++i) {
    const glm::dvec2 r = f.rotated[i];
    const glm::dvec2 turned = o == 0   ? r
                              : o == 1 ? glm::dvec2{-r.y, r.x}
                              : o == 2 ? glm::dvec2{-r.x, -r.y}
                                       : glm::dvec2{r.y, -r.x};
    q[i] = rho * turned;
  }
  return q;
}

/// Marks the texels (integer centres) inside the triangles of `q` (already shifted) in a w x h
/// raster.
void rasterizeValid(const Chart& chart, const std::vector<glm::dvec2>& q, int w, int h,
                    std::vector<uint8_t>& mask) {
  for (const auto& lf : chart.local_faces) {
    const glm::dvec2 a = q[lf[0]], b = q[lf[1]], c = q[lf[2]];
    const int x0 = std::max(0, int(std::ceil(std::min({a.x, b.x, c.x}) - 1e-6)));
    const int x1 = std::min(w - 1, int(std::floor(std::max({a.x, b.x, c.x}) + 1e-6)));
    const int y0 = std::max(0, int(std::ceil(std::min({a.y, b.y, c.y}) - 1e-6)));
    const int y1 = std::min(h - 1, int(std::floor(std::max({a.y, b.y, c.y}) + 1e-6)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        double l[3];
        if (!barycentric({double(x), double(y)}, a, b, c, l)) continue;
        if (l[0] >= kInside && l[1] >= kInside && l[2] >= kInside) mask[size_t(y) * w + x] = 1;
      }
  }
}

/// Chebyshev dilation of a w x h mask by r (separable running windows).
std::vector<uint8_t> dilate(const std::vector<uint8_t>& in, int w, int h, int r) {
  std::vector<uint8_t> rows(in.size(), 0), out(in.size(), 0);
  constexpr int kFar = 1 << 28;
  for (int y = 0; y < h; ++y) {
    int last = -kFar;
    for (int x = 0; x < w; ++x) {
      if (in[size_t(y) * w + x]) last = x;
      if (x - last <= r) rows[size_t(y) * w + x] = 1;
    }
    last = kFar;
    for (int x = w - 1; x >= 0; --x) {
      if (in[size_t(y) * w + x]) last = x;
      if (last - x <= r) rows[size_t(y) * w + x] = 1;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -kFar;
    for (int y = 0; y < h; ++y) {
      if (rows[size_t(y) * w + x]) last = y;
      if (y - last <= r) out[size_t(y) * w + x] = 1;
    }
    last = kFar;
    for (int y = h - 1; y >= 0; --y) {
      if (rows[size_t(y) * w + x]) last = y;
      if (last - y <= r) out[size_t(y) * w + x] = 1;
    }
  }
  return out;
}

/// The raster of a chart at density rho and orientation o, its valid texels dilated by
/// `margin` (Chebyshev).
Footprint makeFootprint(const Chart& chart, const ChartFrame& frame, double rho, int o,
                        int margin) {
  Footprint fp;
  std::vector<glm::dvec2> q = localCoordinates(frame, rho, o);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const glm::dvec2 p : q) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  const int pad = margin + 2;
  fp.shift = {pad - x0, pad - y0};
  for (glm::dvec2& p : q) p = p + fp.shift;
  fp.w = int(std::ceil(x1 - x0)) + 2 * pad + 1;
  fp.h = int(std::ceil(y1 - y0)) + 2 * pad + 1;
  std::vector<uint8_t> valid(size_t(fp.w) * fp.h, 0);
  rasterizeValid(chart, q, fp.w, fp.h, valid);
  fp.mask = dilate(valid, fp.w, fp.h, margin);
  fp.bottom.assign(size_t(fp.w), -1);
  fp.top.assign(size_t(fp.w), -1);
  for (int x = 0; x < fp.w; ++x)
    for (int y = 0; y < fp.h; ++y)
      if (fp.mask[size_t(y) * fp.w + x]) {
        if (fp.bottom[size_t(x)] < 0) fp.bottom[size_t(x)] = y;
        fp.top[size_t(x)] = y;
      }
  for (int x = 0; x < fp.w; ++x) fp.height = std::max(fp.height, fp.top[size_t(x)] + 1);
  return fp;
}

struct Placement {
  int orientation = 0;
  int x = 0, y = 0;  // atlas texel of the footprint's raster origin
  glm::dvec2 shift{};
};

/// Packs every chart at density rho with footprints dilated by `margin`. Returns the atlas rows
/// used, or -1 when the charts do not fit. Each chart tries four orientations; a position's
/// score is its top row plus the mean gap left under its bottom profile (less waste, then
/// lower).
int tryPack(const std::vector<Chart>& charts, const std::vector<ChartFrame>& frames,
            const std::vector<size_t>& order, double rho, int W, int H, int margin, int workers,
            std::vector<Placement>& out) {
  constexpr int kOrientations = 4;
  std::vector<Footprint> fps(charts.size() * kOrientations);
  parallelFor(
      int(fps.size()),
      [&](int k) {
        const size_t c = size_t(k) / kOrientations;
        fps[size_t(k)] = makeFootprint(charts[c], frames[c], rho, k % kOrientations, margin);
      },
      1, workers);
  out.assign(charts.size(), {});
  std::vector<int> sky(size_t(W), 0);
  int used = 0;
  for (const size_t c : order) {
    int best_top = std::numeric_limits<int>::max(), best_x = 0, best_y = 0, best_o = 0;
    double best_score = std::numeric_limits<double>::max();
    for (int o = 0; o < kOrientations; ++o) {
      const Footprint& fp = fps[c * kOrientations + size_t(o)];
      if (fp.w > W || fp.height > H) continue;
      for (int X = 0; X + fp.w <= W; ++X) {
        int Y = 0;
        for (int x = 0; x < fp.w; ++x)
          if (fp.bottom[size_t(x)] >= 0) Y = std::max(Y, sky[size_t(X + x)] - fp.bottom[size_t(x)]);
        const int top = Y + fp.height;
        if (top > H || top >= best_score) continue;
        double waste = 0;
        for (int x = 0; x < fp.w; ++x)
          if (fp.bottom[size_t(x)] >= 0) waste += Y + fp.bottom[size_t(x)] - sky[size_t(X + x)];
        const double score = top + waste / fp.w;
        if (score < best_score) {
          best_score = score;
          best_top = top;
          best_x = X;
          best_y = Y;
          best_o = o;
        }
      }
    }
    if (best_top > H) return -1;
    const Footprint& fp = fps[c * kOrientations + size_t(best_o)];
    for (int x = 0; x < fp.w; ++x)
      if (fp.top[size_t(x)] >= 0)
        sky[size_t(best_x + x)] = std::max(sky[size_t(best_x + x)], best_y + fp.top[size_t(x)] + 1);
    out[c] = {best_o, best_x, best_y, fp.shift};
    used = std::max(used, best_top);
  }
  return used;
}

/// Unfolds the neighbour's third vertex d across edge (a, b) of triangle (a, b, c) into the
/// plane of (a, b, c), and maps it through the affine map (a, b, c) -> (qa, qb, qc).
glm::dvec2 unfoldVertex(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 d, glm::dvec2 qa,
                        glm::dvec2 qb, glm::dvec2 qc) {
  const glm::dvec3 e = normalizeOrZero(b - a);
  const double len = glm::length(b - a);
  const glm::dvec3 ac = c - a, ad = d - a;
  const double cx = glm::dot(ac, e), cy = glm::length(ac - cx * e);
  const double dx = glm::dot(ad, e), dy = glm::length(ad - dx * e);
  double l[3];
  if (!barycentric({dx, -dy}, {0, 0}, {len, 0}, {cx, cy}, l)) return qa;
  return l[0] * qa + l[1] * qb + l[2] * qc;
}

struct WalkResult {
  BasePoint point;
  int32_t chart = -1;
  glm::dvec2 partner{};
  bool ok = false;
};

/// Walks from s (inside face f0 of chart face_chart[f0]) to p across the base triangles,
/// unfolding past the start chart's border (see the file comment).
WalkResult walk(const BaseTopology& topo, const std::vector<int32_t>& face_chart,
                const std::vector<std::array<glm::dvec2, 3>>& corner, uint32_t f0, glm::dvec2 s,
                glm::dvec2 p) {
  constexpr int kMaxSteps = 512;
  const int32_t c0 = face_chart[f0];
  uint32_t f = f0;
  std::array<glm::dvec2, 3> q = corner[f0];
  bool unfolded = false;
  int entry = -1;
  double t_enter = 0;
  WalkResult r;
  for (int step = 0; step < kMaxSteps; ++step) {
    double lp[3], ls[3];
    if (!barycentric(p, q[0], q[1], q[2], lp) || !barycentric(s, q[0], q[1], q[2], ls)) break;
    if (lp[0] >= kInside && lp[1] >= kInside && lp[2] >= kInside) {
      double sum = 0;
      for (double& v : lp) sum += (v = std::max(v, 0.0));
      r.point.face = int32_t(f);
      for (int k = 0; k < 3; ++k) r.point.bary[k] = lp[k] / sum;
      r.chart = face_chart[f];
      const auto& own = corner[f];
      r.partner = r.point.bary[0] * own[0] + r.point.bary[1] * own[1] + r.point.bary[2] * own[2];
      r.ok = true;
      return r;
    }
    // Exit edge: among the edges p lies beyond, the one the segment crosses first.
    int exit = -1;
    double best_t = std::numeric_limits<double>::max(), most_negative = 0;
    int fallback = -1;
    for (int k = 0; k < 3; ++k) {
      if (k == entry) continue;
      const int o = (k + 2) % 3;
      if (lp[o] >= 0) continue;
      if (lp[o] < most_negative) {
        most_negative = lp[o];
        fallback = k;
      }
      const double t = ls[o] / (ls[o] - lp[o]);
      if (t < t_enter - 1e-9) continue;
      if (t < best_t) {
        best_t = t;
        exit = k;
      }
    }
    if (exit < 0) exit = fallback;
    if (exit < 0) break;
    const int32_t nb = topo.adjacent[f][size_t(exit)];
    if (nb < 0) break;
    const int ne = topo.adjacent_edge[f][size_t(exit)];
    std::array<glm::dvec2, 3> nq;
    nq[size_t(ne)] = q[size_t((exit + 1) % 3)];
    nq[size_t((ne + 1) % 3)] = q[size_t(exit)];
    const int third = (ne + 2) % 3;
    if (!unfolded && face_chart[size_t(nb)] == c0) {
      nq[size_t(third)] = corner[size_t(nb)][size_t(third)];
    } else {
      unfolded = true;
      const auto& F = topo.face[f];
      nq[size_t(third)] =
          unfoldVertex(topo.position[F[size_t(exit)]], topo.position[F[size_t((exit + 1) % 3)]],
                       topo.position[F[size_t((exit + 2) % 3)]],
                       topo.position[topo.face[size_t(nb)][size_t(third)]], q[size_t(exit)],
                       q[size_t((exit + 1) % 3)], q[size_t((exit + 2) % 3)]);
    }
    f = uint32_t(nb);
    q = nq;
    entry = ne;
    t_enter = best_t < std::numeric_limits<double>::max() ? best_t : t_enter;
  }
  // Failed: extrapolate in the start triangle's plane (clamped to it).
  double l[3];
  const auto& q0 = corner[f0];
  if (!barycentric(p, q0[0], q0[1], q0[2], l)) l[0] = l[1] = l[2] = 1.0 / 3.0;
  r.point.face = int32_t(f0);
  for (int k = 0; k < 3; ++k) r.point.bary[k] = l[k];
  r.chart = c0;
  r.partner = s;
  r.ok = false;
  return r;
}

/// The seam entry of `dst` for the partner location `pos` in chart `chart`: the bilinear taps
/// that are valid texels of that chart, or its nearest valid texel within 8 texels, or else
/// (a chart too small to hold texels near there) `fallback` alone; `clamped` says so.
SeamEntry makeSeamEntry(uint32_t dst, glm::dvec2 pos, int32_t chart, const AtlasLayout& a,
                        uint32_t fallback, bool& clamped) {
  const int W = a.width, H = a.height;
  auto texel = [&](int x, int y, size_t& idx) {
    if (x < 0 || y < 0 || x >= W || y >= H) return false;
    idx = size_t(y) * W + x;
    return a.valid[idx] && a.chart_of[idx] == chart;
  };
  SeamEntry e;
  clamped = !seamTaps(dst, pos.x, pos.y, 8, texel, e);
  if (clamped) {
    e.src[0] = e.src[1] = e.src[2] = e.src[3] = fallback;
    e.weight[0] = 1.0f;
  }
  return e;
}

}  // namespace

AtlasLayout packAtlas(const BaseTopology& topo, const std::vector<Chart>& charts,
                      const AtlasOptions& options, const std::vector<int32_t>& face_chart,
                      int workers) {
  const int W = options.resolution, H = options.resolution, g = options.gutter;
  AtlasLayout a;
  a.width = W;
  a.height = H;
  a.gutter = g;

  std::vector<ChartFrame> frames(charts.size());
  parallelFor(
      int(charts.size()),
      [&](int c) {
        ChartFrame& f = frames[size_t(c)];
        f.angle = bestRotation(charts[size_t(c)].uv);
        const double cs = std::cos(f.angle), sn = std::sin(f.angle);
        for (const glm::dvec2 p : charts[size_t(c)].uv)
          f.rotated.push_back({cs * p.x - sn * p.y, sn * p.x + cs * p.y});
      },
      1, workers);
  std::vector<size_t> order(charts.size());
  for (size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return charts[x].area > charts[y].area; });

  // Footprints dilated by exactly the gutter: disjoint footprints give disjoint gutters. The
  // final classification uses the float-rounded uvs; should rounding ever move a texel across
  // a footprint's border into a conflict, everything is packed again with one texel more.
  const size_t texels = size_t(W) * H;
  std::vector<std::array<glm::dvec2, 3>> corner(topo.face.size());
  bool packed = false;
  for (int margin = g; margin <= g + 1 && !packed; ++margin) {
    // Density: the largest that packs, bracketed [lo, hi) and narrowed by secant-like steps
    // (the used height of a successful packing predicts the scale) and bisection.
    const double rho_max = std::sqrt(double(W) * H / topo.total_area);
    std::vector<Placement> placement, trial;
    double lo = 0, hi = rho_max;
    int used = -1;
    for (double rho = 0.75 * rho_max;; rho *= 0.75) {
      if (rho < 1e-4 * rho_max)
        throw Error(fmt::format("{} charts do not fit into a {}x{} atlas with gutter {}",
                                charts.size(), W, H, g));
      used = tryPack(charts, frames, order, rho, W, H, margin, workers, trial);
      if (used >= 0) {
        lo = rho;
        placement = trial;
        break;
      }
      hi = rho;
    }
    for (int it = 0; it < 16 && hi / lo > 1.003; ++it) {
      double mid = std::sqrt(lo * hi);
      if (used > 0 && used < H)
        mid = std::clamp(lo * std::sqrt(double(H) / used) * 0.998, lo * 1.002, mid);
      const int u = tryPack(charts, frames, order, mid, W, H, margin, workers, trial);
      if (u >= 0) {
        lo = mid;
        used = u;
        placement = trial;
      } else {
        hi = mid;
        used = -1;
      }
    }
    a.density = lo;

    // Final texel coordinates from the float uvs, the base-mesh uvs.
    a.texel_uv.assign(charts.size(), {});
    a.uv_offset.assign(charts.size(), 0);
    a.uvs.clear();
    for (size_t c = 0; c < charts.size(); ++c) {
      const Placement& pl = placement[c];
      const std::vector<glm::dvec2> q = localCoordinates(frames[c], a.density, pl.orientation);
      a.uv_offset[c] = uint32_t(a.uvs.size());
      a.texel_uv[c].resize(q.size());
      for (size_t v = 0; v < q.size(); ++v) {
        const glm::dvec2 t = q[v] + pl.shift + glm::dvec2{double(pl.x), double(pl.y)};
        const std::array<float, 2> uv = {float((t.x + 0.5) / W), float((t.y + 0.5) / H)};
        a.uvs.push_back(uv);
        a.texel_uv[c][v] = {double(uv[0]) * W - 0.5, double(uv[1]) * H - 0.5};
      }
    }
    for (size_t c = 0; c < charts.size(); ++c)
      for (size_t t = 0; t < charts[c].faces.size(); ++t) {
        const auto& lf = charts[c].local_faces[t];
        corner[charts[c].faces[t]] = {a.texel_uv[c][lf[0]], a.texel_uv[c][lf[1]],
                                      a.texel_uv[c][lf[2]]};
      }

    // Valid texels: centres inside a chart's uv triangles.
    a.chart_of.assign(texels, -1);
    a.valid.assign(texels, 0);
    a.valid_point.assign(texels, {});
    bool conflict = false;
    for (size_t c = 0; c < charts.size() && !conflict; ++c)
      for (size_t t = 0; t < charts[c].faces.size(); ++t) {
        const uint32_t f = charts[c].faces[t];
        const glm::dvec2 p0 = corner[f][0], p1 = corner[f][1], p2 = corner[f][2];
        const int x0 = std::max(0, int(std::ceil(std::min({p0.x, p1.x, p2.x}) - 1e-6)));
        const int x1 = std::min(W - 1, int(std::floor(std::max({p0.x, p1.x, p2.x}) + 1e-6)));
        const int y0 = std::max(0, int(std::ceil(std::min({p0.y, p1.y, p2.y}) - 1e-6)));
        const int y1 = std::min(H - 1, int(std::floor(std::max({p0.y, p1.y, p2.y}) + 1e-6)));
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) {
            double l[3];
            if (!barycentric({double(x), double(y)}, p0, p1, p2, l)) continue;
            if (!(l[0] >= kInside && l[1] >= kInside && l[2] >= kInside)) continue;
            const size_t idx = size_t(y) * W + x;
            if (a.valid[idx]) {
              conflict = conflict || a.chart_of[idx] != int32_t(c);
              continue;
            }
            a.valid[idx] = 1;
            a.chart_of[idx] = int32_t(c);
            BasePoint& bp = a.valid_point[idx];
            bp.face = int32_t(f);
            double sum = 0;
            for (double& v : l) sum += (v = std::max(v, 0.0));
            for (int k = 0; k < 3; ++k) bp.bary[k] = l[k] / sum;
          }
      }

    // Gutter texels: within g (Chebyshev) of a valid texel of the same chart.
    for (size_t c = 0; c < charts.size() && !conflict; ++c) {
      const Placement& pl = placement[c];
      const Footprint fp = makeFootprint(charts[c], frames[c], a.density, pl.orientation, margin);
      std::vector<uint8_t> mine(size_t(fp.w) * fp.h, 0);
      for (int y = 0; y < fp.h; ++y)
        for (int x = 0; x < fp.w; ++x) {
          const int ax = pl.x + x, ay = pl.y + y;
          if (ax >= W || ay >= H) continue;
          const size_t idx = size_t(ay) * W + ax;
          mine[size_t(y) * fp.w + x] = a.valid[idx] && a.chart_of[idx] == int32_t(c);
        }
      const std::vector<uint8_t> near = dilate(mine, fp.w, fp.h, g);
      for (int y = 0; y < fp.h && !conflict; ++y)
        for (int x = 0; x < fp.w; ++x) {
          if (!near[size_t(y) * fp.w + x] || mine[size_t(y) * fp.w + x]) continue;
          const int ax = pl.x + x, ay = pl.y + y;
          if (ax >= W || ay >= H || a.chart_of[size_t(ay) * W + ax] != -1) {
            conflict = true;
            break;
          }
          a.chart_of[size_t(ay) * W + ax] = int32_t(c);
        }
    }
    packed = !conflict;
    a.margin = margin;
  }
  if (!packed) throw Error("atlas packing: charts overlap after rounding the uvs");
  for (size_t idx = 0; idx < texels; ++idx)
    if (a.chart_of[idx] >= 0 && !a.valid[idx]) {
      GutterTexel gt;
      gt.texel = uint32_t(idx);
      a.gutters.push_back(gt);
    }

  // Unfold every gutter texel, then its seam entry.
  a.seams.resize(a.gutters.size());
  std::vector<uint8_t> clamp_flags(a.gutters.size(), 0);
  parallelFor(
      int(a.gutters.size()),
      [&](int k) {
        GutterTexel& gt = a.gutters[size_t(k)];
        const int gx = int(gt.texel % uint32_t(W)), gy = int(gt.texel / uint32_t(W));
        const int32_t c = a.chart_of[gt.texel];
        // Nearest valid texel centre of the chart.
        int best_x = -1, best_y = -1, best_d = std::numeric_limits<int>::max();
        for (int dy = -g; dy <= g; ++dy)
          for (int dx = -g; dx <= g; ++dx) {
            const int x = gx + dx, y = gy + dy;
            if (x < 0 || y < 0 || x >= W || y >= H) continue;
            const size_t idx = size_t(y) * W + x;
            if (!a.valid[idx] || a.chart_of[idx] != c) continue;
            const int d = dx * dx + dy * dy;
            if (d < best_d) {
              best_d = d;
              best_x = x;
              best_y = y;
            }
          }
        WINDWORN_CHECK(best_x >= 0);
        const size_t start = size_t(best_y) * W + best_x;
        const WalkResult r = walk(topo, face_chart, corner, uint32_t(a.valid_point[start].face),
                                  {double(best_x), double(best_y)}, {double(gx), double(gy)});
        gt.point = r.point;
        gt.partner_chart = r.chart;
        gt.partner = r.partner;
        gt.walked = r.ok;
        bool clamped = false;
        a.seams[size_t(k)] =
            makeSeamEntry(gt.texel, r.partner, r.chart, a, uint32_t(start), clamped);
        clamp_flags[size_t(k)] = clamped;
      },
      1, workers);
  for (const GutterTexel& gt : a.gutters) a.failed_walks += gt.walked ? 0 : 1;
  for (const uint8_t c : clamp_flags) a.clamped_seams += c;
  return a;
}

}  // namespace windworn::atlas
