// The plain capped cylinder (cylinder.h): layout of the side and cap charts, the unfolding across
// the periodic seam and the rims, and the base mesh (side grid, cap rings, rim strips).
#include "shapes/cylinder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn::shapes {

CylinderShape::CylinderShape(const ParametricOptions& o, const std::string& source,
                             double relief_max)
    : Shape(o.resolution, o.resolution),
      rho_(0.5 * o.radius),
      h_(o.height),
      relief_max_(relief_max),
      radius_option_(o.radius) {
  layout(o, source);
}

bool CylinderShape::inDomain(int chart, int i, int j) const {
  if (chart == 0) return i >= 0 && i < n_u_ && j >= 0 && j < n_v_;
  if (i < 0 || i >= n_c_ || j < 0 || j >= n_c_) return false;
  const double x = capX(i), z = capZ(chart == 1, j);
  return x * x + z * z < rho_ * rho_;
}

SurfaceSample CylinderShape::eval(int chart, double i, double j, bool with_normal) const {
  if (chart == 0) return side(kTwoPi * (i + 0.5) / n_u_, 0.5 * h_ - (j + 0.5) * t_v_, with_normal);
  return cap(chart == 1, capX(i), capZ(chart == 1, j));
}

Unfolded CylinderShape::unfold(int chart, int i, int j) const {
  Unfolded u;
  if (chart == 0) {
    const double phi = kTwoPi * (i + 0.5) / n_u_;
    const double y = 0.5 * h_ - (j + 0.5) * t_v_;
    if (j >= 0 && j < n_v_) {  // across the periodic seam only
      u.sample = side(phi, y);
      u.chart = 0;
      u.i = wrapIndex(i, n_u_);
      u.j = j;
      return u;
    }
    // Past a rim by s: the cap point at planar radius rho - s on the same angle.
    const bool top = y > 0;
    const double s = std::abs(y) - 0.5 * h_;
    const double rc = std::max(rho_ - s, 0.0);
    const double x = rc * std::cos(phi), z = rc * std::sin(phi);
    u.sample = cap(top, x, z);
    u.chart = top ? 1 : 2;
    u.i = (x + rho_) / t_c_ - 0.5;
    u.j = (top ? (rho_ - z) : (z + rho_)) / t_c_ - 0.5;
    return u;
  }
  // A cap texel at planar radius rho + s: the side point at height (top - s) on the same angle.
  const bool top = chart == 1;
  const double x = capX(i), z = capZ(top, j);
  const double s = std::clamp(std::hypot(x, z) - rho_, 0.0, 0.5 * h_);
  double phi = std::atan2(z, x);
  if (phi < 0) phi += kTwoPi;
  const double y = top ? 0.5 * h_ - s : -0.5 * h_ + s;
  u.sample = side(phi, y);
  u.chart = 0;
  u.i = wrapCoordinate(phi / kTwoPi * n_u_ - 0.5, n_u_);
  u.j = (0.5 * h_ - y) / t_v_ - 0.5;
  return u;
}

double CylinderShape::signedDistance(glm::dvec3 p) const {
  // sqrt rather than hypot, and no angle without relief: the thickness rays call it a lot.
  const double r = std::sqrt(p.x * p.x + p.z * p.z);
  double f = 0;
  if (relief_max_ > 0) {
    double phi = std::atan2(p.z, p.x);
    if (phi < 0) phi += kTwoPi;
    f = relief(phi, std::clamp(p.y, -0.5 * h_, 0.5 * h_));
  }
  const double dx = r - (rho_ + f);
  const double dy = std::abs(p.y) - 0.5 * h_;
  const double ox = std::max(dx, 0.0), oy = std::max(dy, 0.0);
  return std::min(std::max(dx, dy), 0.0) + std::sqrt(ox * ox + oy * oy);
}

double CylinderShape::insideClearance(glm::dvec3 p, glm::dvec3 dir, double signed_distance) const {
  const double bound = distanceBound(p, signed_distance);
  const double r2 = p.x * p.x + p.z * p.z;
  if (!(r2 < rho_ * rho_)) return bound;
  // The plain cylinder of radius rho lies inside S (the relief is outside it): the ray runs at
  // least to where it leaves that, through a cap's plane or the circle.
  double along = std::numeric_limits<double>::infinity();
  if (dir.y != 0) along = ((dir.y > 0 ? 0.5 * h_ : -0.5 * h_) - p.y) / dir.y;
  const double a = dir.x * dir.x + dir.z * dir.z;
  if (a > 0) {
    const double b = p.x * dir.x + p.z * dir.z, c = r2 - rho_ * rho_;
    along = std::min(along, (std::sqrt(b * b - a * c) - b) / a);
  }
  return std::max(along, bound);
}

nlohmann::json CylinderShape::parameters() const {
  return {{"name", name()},
          {"radius", radius_option_},
          {"cylinder_radius", rho_},
          {"height", h_},
          {"axis", "y"}};
}

void CylinderShape::bbox(glm::dvec3& lo, glm::dvec3& hi) const {
  const double r = rho_ + relief_max_;
  lo = {-r, -0.5 * h_, -r};
  hi = {r, 0.5 * h_, r};
}

// Chooses texel counts so that the texel size is about the same on the side and the caps, and
// lays out the side as a wide tile with the caps below it (or, for tall cylinders, beside it).
void CylinderShape::layout(const ParametricOptions& o, const std::string& source) {
  const int W = o.resolution, g = o.gutter;
  struct Fit {
    int n_u = 0, n_v = 0, n_c = 0;
    bool beside = false;
  } best;
  for (int beside = 0; beside < 2; ++beside)
    for (int n_u = W - 2 * g; n_u >= 8; --n_u) {
      const double t = kTwoPi * rho_ / n_u;
      const int n_v = std::max(2, int(std::lround(h_ / t)));
      const int n_c = std::max(4, int(std::lround(2.0 * rho_ / t)));
      const int sw = n_u + 2 * g, sh = n_v + 2 * g, cw = n_c + 2 * g;
      const int need_w = beside ? sw + cw : std::max(sw, 2 * cw);
      const int need_h = beside ? std::max(sh, 2 * cw) : sh + cw;
      if (need_w <= W && need_h <= W) {
        if (n_u > best.n_u) best = {n_u, n_v, n_c, beside != 0};
        break;
      }
    }
  if (best.n_u == 0)
    throw InputError(source, fmt::format("resolution {} too small for gutter {} and this "
                                         "cylinder's proportions",
                                         W, g));
  n_u_ = best.n_u;
  n_v_ = best.n_v;
  n_c_ = best.n_c;
  t_u_ = kTwoPi * rho_ / n_u_;
  t_v_ = h_ / n_v_;
  t_c_ = 2.0 * rho_ / n_c_;
  const int sw = n_u_ + 2 * g, sh = n_v_ + 2 * g, cw = n_c_ + 2 * g;
  charts_.push_back({0, 0, sw, sh, g, g, n_u_, 0});
  const int cx0 = best.beside ? sw : 0, cy0 = best.beside ? 0 : sh;
  const int dx = best.beside ? 0 : cw, dy = best.beside ? cw : 0;
  charts_.push_back({cx0, cy0, cw, cw, cx0 + g, cy0 + g, 0, 0});
  charts_.push_back({cx0 + dx, cy0 + dy, cw, cw, cx0 + dx + g, cy0 + dy + g, 0, 0});
}

SurfaceSample CylinderShape::side(double phi, double y, bool /*with_normal*/) const {
  const glm::dvec3 er{std::cos(phi), 0.0, std::sin(phi)};
  const glm::dvec3 ey{0, 1, 0};
  return offsetSample(rho_ * er + y * ey, er);
}

SurfaceSample CylinderShape::cap(bool top, double x, double z) const {
  const glm::dvec3 n{0, top ? 1.0 : -1.0, 0};
  return offsetSample({x, top ? 0.5 * h_ : -0.5 * h_, z}, n);
}

BaseMesh CylinderShape::baseMesh(int target) const {
  const double area = kTwoPi * rho_ * h_ + kTwoPi * rho_ * rho_;
  const double e = std::sqrt(area / std::max(target, 16));
  const int nphi = std::max(6, int(std::lround(kTwoPi * rho_ / e)));
  const int nh = std::max(1, int(std::lround(h_ / e)));
  const int rings = std::max(1, int(std::lround(rho_ / e)));
  const double side_radius = rho_ + relief_max_ + margin_;
  // The caps' outer ring circumscribes the disk so the cap triangles cover the whole chart.
  const double cap_radius = rho_ / std::cos(kPi / nphi);
  MeshBuilder mb;

  // Side: (nphi x (nh + 1)) positions, periodic in angle (the seam has its own uvs).
  std::vector<uint32_t> side_pos(size_t(nphi * (nh + 1))), side_uv(size_t((nphi + 1) * (nh + 1)));
  for (int b = 0; b <= nh; ++b)
    for (int a = 0; a <= nphi; ++a) {
      const double phi = kTwoPi * a / nphi, y = 0.5 * h_ - h_ * b / nh;
      const glm::dvec3 er{std::cos(phi), 0, std::sin(phi)};
      if (a < nphi)
        side_pos[size_t(b * nphi + a)] = mb.addPosition(side_radius * er + glm::dvec3{0, y, 0}, er);
      side_uv[size_t(b * (nphi + 1) + a)] =
          mb.addUv(atlasUv(0, double(a) / nphi * n_u_ - 0.5, double(b) / nh * n_v_ - 0.5));
    }
  auto sp = [&](int a, int b) { return side_pos[size_t(b * nphi + wrapIndex(a, nphi))]; };
  auto su = [&](int a, int b) { return side_uv[size_t(b * (nphi + 1) + a)]; };
  for (int b = 0; b < nh; ++b)
    for (int a = 0; a < nphi; ++a) {
      mb.addTriangle({sp(a, b), sp(a + 1, b), sp(a + 1, b + 1)},
                     {su(a, b), su(a + 1, b), su(a + 1, b + 1)});
      mb.addTriangle({sp(a, b), sp(a + 1, b + 1), sp(a, b + 1)},
                     {su(a, b), su(a + 1, b + 1), su(a, b + 1)});
    }

  for (int c = 1; c <= 2; ++c) {
    const bool top = c == 1;
    const double yc = (top ? 0.5 * h_ : -0.5 * h_) + (top ? margin_ : -margin_);
    const glm::dvec3 n{0, top ? 1.0 : -1.0, 0};
    auto capVertex = [&](double x, double z, uint32_t& p, uint32_t& t) {
      p = mb.addPosition({x, yc, z}, n);
      t = mb.addUv(atlasUv(c, (x + rho_) / t_c_ - 0.5, (top ? rho_ - z : z + rho_) / t_c_ - 0.5));
    };
    // Rings of vertices around the centre, vertex counts growing with the radius; the outer
    // ring has the side's angles so the rim strip below can join them.
    std::vector<std::vector<std::pair<uint32_t, uint32_t>>> ring(size_t(rings + 1));
    ring[0].resize(1);
    capVertex(0, 0, ring[0][0].first, ring[0][0].second);
    for (int k = 1; k <= rings; ++k) {
      const int count = k == rings ? nphi : std::max(6, int(std::lround(double(nphi) * k / rings)));
      const double r = cap_radius * k / rings;
      ring[size_t(k)].resize(size_t(count));
      for (int l = 0; l < count; ++l) {
        const double phi = kTwoPi * l / count;
        capVertex(r * std::cos(phi), r * std::sin(phi), ring[size_t(k)][size_t(l)].first,
                  ring[size_t(k)][size_t(l)].second);
      }
    }
    auto tri = [&](std::pair<uint32_t, uint32_t> a, std::pair<uint32_t, uint32_t> b,
                   std::pair<uint32_t, uint32_t> d) {
      mb.addTriangle({a.first, b.first, d.first}, {a.second, b.second, d.second});
    };
    for (size_t l = 0; l < ring[1].size(); ++l)
      tri(ring[0][0], ring[1][l], ring[1][(l + 1) % ring[1].size()]);
    for (int k = 1; k < rings; ++k) {  // zip ring k to ring k + 1 by angle
      const auto& in = ring[size_t(k)];
      const auto& out = ring[size_t(k + 1)];
      const size_t na = in.size(), nb = out.size();
      size_t i = 0, j = 0;
      while (i < na || j < nb) {
        const bool advance_in =
            i < na && (j >= nb || double(i + 1) / double(na) < double(j + 1) / double(nb));
        if (advance_in) {
          tri(in[i], in[(i + 1) % na], out[j % nb]);
          ++i;
        } else {
          tri(in[i % na], out[(j + 1) % nb], out[j]);
          ++j;
        }
      }
    }
    // Rim strip: joins the side's top (bottom) row to the cap's outer ring, closing the shell.
    // Its uvs run from the side chart's border into the side's gutter, which holds the cap.
    const int row = top ? 0 : nh;
    const double strip = std::hypot(side_radius - rho_, margin_);
    const double off = std::min(strip / t_v_, double(charts_[0].oy - charts_[0].y0) - 1.0);
    const double jv = top ? -0.5 - off : n_v_ - 0.5 + off;
    std::vector<uint32_t> strip_uv(size_t(nphi + 1));
    for (int a = 0; a <= nphi; ++a)
      strip_uv[size_t(a)] = mb.addUv(atlasUv(0, double(a) / nphi * n_u_ - 0.5, jv));
    const auto& outer = ring[size_t(rings)];
    for (int a = 0; a < nphi; ++a) {
      const uint32_t s0 = sp(a, row), s1 = sp(a + 1, row);
      const uint32_t c0 = outer[size_t(a)].first, c1 = outer[size_t((a + 1) % nphi)].first;
      mb.addTriangle({s0, s1, c1}, {su(a, row), su(a + 1, row), strip_uv[size_t(a + 1)]});
      mb.addTriangle({s0, c1, c0}, {su(a, row), strip_uv[size_t(a + 1)], strip_uv[size_t(a)]});
    }
  }
  return mb.take();
}
std::unique_ptr<Shape> makeCylinder(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<CylinderShape>(o, source);
}

}  // namespace windworn::shapes
