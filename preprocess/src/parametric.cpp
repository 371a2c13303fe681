// The parametric producer (DESIGN.md §2, "Parametric producer"): model bundles for the built-in
// shapes (torus, cube-sphere, capped cylinders) from their exact analytic parameterizations.
// Each shape is a few analytic charts; each chart owns a rectangular tile of the atlas and maps
// texel-index coordinates inside it (integers = texel centres) to chart parameters. A texel is
// valid when its centre lies in the chart's domain; texels within `gutter` texels (Chebyshev) of
// a valid texel of the same chart are gutter texels. A gutter texel holds the surface point found
// by extending its chart past the border (periodic formula, the same cube-face formula, or the
// geodesic unfolding across a cylinder rim), and a seam entry whose taps are the valid bilinear
// neighbours of that point's location in the chart that owns it. The surface S is evaluated in
// double; its derivatives (central differences in texel steps) are taken in double and stored as
// floats, so the simulation never forms second differences of absolute float positions
// (DESIGN.md §4, "Precision trap"). The base shell B is an outward offset of S (d0 = margin) or,
// for the relief cylinder, a plain cylinder enclosing the relief; S = B - d0 * N_B exactly.
#include "windworn/parametric.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "font5x7.h"
#include "parallel_for.h"
#include "seam_taps.h"
#include "windworn/error.h"

namespace windworn {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Small double-precision vector.

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double length(Vec3 a) {
  return std::sqrt(dot(a, a));
}
Vec3 normalize(Vec3 a) {
  const double l = length(a);
  return l > 0 ? (1.0 / l) * a : Vec3{};
}
double component(Vec3 a, int k) {
  return k == 0 ? a.x : (k == 1 ? a.y : a.z);
}
Vec3 axis(int k) {
  return k == 0 ? Vec3{1, 0, 0} : (k == 1 ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
}

int wrapIndex(int i, int n) {
  return ((i % n) + n) % n;
}
// Wraps a continuous texel-index coordinate of a periodic direction into [-0.5, n - 0.5).
double wrapCoordinate(double i, int n) {
  return i - n * std::floor((i + 0.5) / n);
}

double smootherstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (t * (6.0 * t - 15.0) + 10.0);
}
// Raised-cosine bump of half-width 1: 1 at 0, 0 from |x| >= 1 on (C1).
double bump(double x) {
  return std::abs(x) < 1.0 ? 0.5 * (1.0 + std::cos(kPi * x)) : 0.0;
}

// ---------------------------------------------------------------------------------------------
// Parallel loop over [0, count): plain std::thread workers pulling indices from a counter.
// Bodies write disjoint outputs, so results do not depend on the schedule.

/// All cores, one thread for small counts.
int workerCount(int count) {
  return count < 64 ? 1 : std::clamp(int(std::thread::hardware_concurrency()), 1, 32);
}

// ---------------------------------------------------------------------------------------------
// Charts and samples.

/// One chart's tile and local texel-index frame.
struct Chart {
  int x0 = 0, y0 = 0, w = 0, h = 0;  // tile: atlas texels [x0, x0 + w) x [y0, y0 + h)
  int ox = 0, oy = 0;                // atlas texel of local (0, 0): the first valid column/row
  int period_u = 0;                  // > 0: local columns are periodic with this period
  int period_v = 0;                  // > 0: local rows are periodic with this period
  bool inTile(int x, int y) const { return x >= x0 && x < x0 + w && y >= y0 && y < y0 + h; }
};

/// The surface at one point: S, its outward unit normal, the base shell point and normal, d0.
struct SurfaceSample {
  Vec3 s, n, b, nb;
  double d0 = 0;
};

/// A gutter texel's surface point and where it lives: local texel-index coordinates (i, j) of
/// the chart that owns it.
struct Unfolded {
  SurfaceSample sample;
  int chart = 0;
  double i = 0, j = 0;
};

/// Base-mesh assembly: positions with normals, separate uvs, triangles oriented counter-clockwise
/// seen from outside (checked against the vertex normals, the outward reference).
class MeshBuilder {
 public:
  uint32_t addPosition(Vec3 p, Vec3 n) {
    positions_.push_back(p);
    normals_.push_back(n);
    mesh_.positions.push_back({float(p.x), float(p.y), float(p.z)});
    mesh_.normals.push_back({float(n.x), float(n.y), float(n.z)});
    return uint32_t(positions_.size() - 1);
  }
  uint32_t addUv(std::array<float, 2> uv) {
    mesh_.uvs.push_back(uv);
    return uint32_t(mesh_.uvs.size() - 1);
  }
  void addTriangle(std::array<uint32_t, 3> p, std::array<uint32_t, 3> t) {
    const Vec3 face =
        cross(positions_[p[1]] - positions_[p[0]], positions_[p[2]] - positions_[p[0]]);
    const Vec3 ref = normals_[p[0]] + normals_[p[1]] + normals_[p[2]];
    if (dot(face, ref) < 0) {
      std::swap(p[1], p[2]);
      std::swap(t[1], t[2]);
    }
    mesh_.position_indices.push_back(p);
    mesh_.uv_indices.push_back(t);
  }
  BaseMesh take() { return std::move(mesh_); }

 private:
  std::vector<Vec3> positions_, normals_;
  BaseMesh mesh_;
};

/// An analytic shape: its charts, its parameterization (extended past the chart borders), the
/// unfolding of gutter texels, the base mesh and its metadata.
class Shape {
 public:
  Shape(int width, int height) : width_(width), height_(height) {}
  virtual ~Shape() = default;

  const std::vector<Chart>& charts() const { return charts_; }
  void setMargin(double margin) { margin_ = margin; }
  double margin() const { return margin_; }

  /// The radius that `shell_margin` is relative to (the shape's smallest radius).
  virtual double marginScale() const = 0;
  /// True when local texel (i, j) of `chart` has its centre in the chart's domain.
  virtual bool inDomain(int chart, int i, int j) const = 0;
  /// The chart's parameterization at local texel-index coordinates, extended past the border
  /// where the formula extends smoothly (periodic directions, cube faces). The analytic normal
  /// `n` is filled only when `with_normal` (valid texels take theirs from the derivatives).
  virtual SurfaceSample eval(int chart, double i, double j, bool with_normal = true) const = 0;
  /// The surface point a gutter texel stands for and its owner.
  virtual Unfolded unfold(int chart, int i, int j) const = 0;
  /// Material id of a valid texel.
  virtual uint8_t material(int /*chart*/, int /*i*/, int /*j*/) const { return 0; }
  /// Signed distance to S (exact or a close bound), > 0 outside.
  virtual double signedDistance(Vec3 p) const = 0;
  /// The base mesh with about `target` vertices, at the current margin.
  virtual BaseMesh baseMesh(int target) const = 0;
  /// Throws InputError when the current margin makes the shell invalid.
  virtual void checkMargin(const std::string& /*source*/) const {}
  virtual nlohmann::json parameters() const = 0;
  virtual void bbox(Vec3& lo, Vec3& hi) const = 0;
  virtual double maxDisplacement() const = 0;

 protected:
  std::array<float, 2> atlasUv(int chart, double i, double j) const {
    const Chart& c = charts_[size_t(chart)];
    return {float((c.ox + i + 0.5) / width_), float((c.oy + j + 0.5) / height_)};
  }
  SurfaceSample offsetSample(Vec3 s, Vec3 n) const { return {s, n, s + margin_ * n, n, margin_}; }

  int width_, height_;
  std::vector<Chart> charts_;
  double margin_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Torus, axis z: S(phi, theta) = ((R + r cos theta) cos phi, (R + r cos theta) sin phi,
// r sin theta), phi = 2 pi u, theta = 2 pi v. One chart, periodic in both directions.

class TorusShape : public Shape {
 public:
  TorusShape(const ParametricOptions& o, const std::string& source)
      : Shape(o.resolution, o.resolution), R_(o.major_radius), r_(o.minor_radius) {
    n_ = o.resolution - 2 * o.gutter;
    if (n_ < 16)
      throw InputError(
          source, fmt::format("resolution {} too small for gutter {}", o.resolution, o.gutter));
    charts_.push_back({0, 0, o.resolution, o.resolution, o.gutter, o.gutter, n_, n_});
  }
  double marginScale() const override { return r_; }
  bool inDomain(int, int i, int j) const override { return i >= 0 && i < n_ && j >= 0 && j < n_; }
  SurfaceSample eval(int, double i, double j, bool = true) const override {
    return at(kTwoPi * (i + 0.5) / n_, kTwoPi * (j + 0.5) / n_);
  }
  Unfolded unfold(int chart, int i, int j) const override {
    return {eval(chart, i, j), 0, double(wrapIndex(i, n_)), double(wrapIndex(j, n_))};
  }
  double signedDistance(Vec3 p) const override {
    const double q = std::hypot(p.x, p.y) - R_;
    return std::hypot(q, p.z) - r_;
  }
  BaseMesh baseMesh(int target) const override {
    const int nphi = std::max(4, int(std::lround(std::sqrt(double(target)))));
    const int ntheta = std::max(4, int(std::lround(double(target) / nphi)));
    MeshBuilder mb;
    for (int b = 0; b < ntheta; ++b)
      for (int a = 0; a < nphi; ++a) {
        const SurfaceSample s = at(kTwoPi * a / nphi, kTwoPi * b / ntheta);
        mb.addPosition(s.b, s.nb);
      }
    for (int b = 0; b <= ntheta; ++b)
      for (int a = 0; a <= nphi; ++a)
        mb.addUv(atlasUv(0, double(a) / nphi * n_ - 0.5, double(b) / ntheta * n_ - 0.5));
    auto pos = [&](int a, int b) {
      return uint32_t(wrapIndex(b, ntheta) * nphi + wrapIndex(a, nphi));
    };
    auto uv = [&](int a, int b) { return uint32_t(b * (nphi + 1) + a); };
    for (int b = 0; b < ntheta; ++b)
      for (int a = 0; a < nphi; ++a) {
        mb.addTriangle({pos(a, b), pos(a + 1, b), pos(a + 1, b + 1)},
                       {uv(a, b), uv(a + 1, b), uv(a + 1, b + 1)});
        mb.addTriangle({pos(a, b), pos(a + 1, b + 1), pos(a, b + 1)},
                       {uv(a, b), uv(a + 1, b + 1), uv(a, b + 1)});
      }
    return mb.take();
  }
  void checkMargin(const std::string& source) const override {
    if (r_ + margin_ >= R_)
      throw InputError(source, fmt::format("torus shell (minor radius {} + margin {}) reaches the "
                                           "axis (major radius {})",
                                           r_, margin_, R_));
  }
  nlohmann::json parameters() const override {
    return {{"name", "torus"}, {"major_radius", R_}, {"minor_radius", r_}, {"axis", "z"}};
  }
  void bbox(Vec3& lo, Vec3& hi) const override {
    lo = {-(R_ + r_), -(R_ + r_), -r_};
    hi = {R_ + r_, R_ + r_, r_};
  }
  double maxDisplacement() const override { return 0.9 * r_ + margin_; }

 private:
  SurfaceSample at(double phi, double theta) const {
    const double cp = std::cos(phi), sp = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
    const Vec3 n{ct * cp, ct * sp, st};
    const Vec3 s{(R_ + r_ * ct) * cp, (R_ + r_ * ct) * sp, r_ * st};
    return offsetSample(s, n);
  }

  double R_, r_;
  int n_ = 0;  // valid texels per direction
};

// ---------------------------------------------------------------------------------------------
// Cube-sphere: six face charts, point = rho * normalize(c + a U + b V), (a, b) in [-1, 1]^2,
// U x V = c so that S_u x S_v points outward. Tiles: 3 x 2 squares of side floor(W / 3).

class SphereShape : public Shape {
 public:
  SphereShape(const ParametricOptions& o, const std::string& source)
      : Shape(o.resolution, o.resolution), rho_(o.radius) {
    const int tile = o.resolution / 3;
    n_ = tile - 2 * o.gutter;
    if (n_ < 8)
      throw InputError(
          source, fmt::format("resolution {} too small for gutter {}", o.resolution, o.gutter));
    for (int f = 0; f < 6; ++f) {
      const int k = f / 2;
      const bool positive = (f % 2) == 0;
      Face face;
      face.c = (positive ? 1.0 : -1.0) * axis(k);
      face.u = axis(positive ? (k + 1) % 3 : (k + 2) % 3);
      face.v = axis(positive ? (k + 2) % 3 : (k + 1) % 3);
      WINDWORN_CHECK(dot(cross(face.u, face.v), face.c) > 0);
      faces_[size_t(f)] = face;
      const int x0 = (f % 3) * tile, y0 = (f / 3) * tile;
      charts_.push_back({x0, y0, tile, tile, x0 + o.gutter, y0 + o.gutter, 0, 0});
    }
  }
  double marginScale() const override { return rho_; }
  bool inDomain(int, int i, int j) const override { return i >= 0 && i < n_ && j >= 0 && j < n_; }
  SurfaceSample eval(int chart, double i, double j, bool = true) const override {
    return at(chart, -1.0 + 2.0 * (i + 0.5) / n_, -1.0 + 2.0 * (j + 0.5) / n_);
  }
  Unfolded unfold(int chart, int i, int j) const override {
    Unfolded u;
    u.sample = eval(chart, i, j);  // the same formula past the face edge stays on the sphere
    const Vec3 p = u.sample.s;
    int k = 0;
    for (int q = 1; q < 3; ++q)
      if (std::abs(component(p, q)) > std::abs(component(p, k))) k = q;
    const double pk = component(p, k);
    u.chart = 2 * k + (pk >= 0 ? 0 : 1);
    const Face& f = faces_[size_t(u.chart)];
    const double a = dot(p, f.u) / std::abs(pk), b = dot(p, f.v) / std::abs(pk);
    u.i = (a + 1.0) * 0.5 * n_ - 0.5;
    u.j = (b + 1.0) * 0.5 * n_ - 0.5;
    return u;
  }
  double signedDistance(Vec3 p) const override { return length(p) - rho_; }
  BaseMesh baseMesh(int target) const override {
    const int m = std::max(2, int(std::lround(std::sqrt(std::max(0.0, (target - 2) / 6.0)))));
    MeshBuilder mb;
    // Face-edge vertices are shared between faces: key positions by their rounded direction.
    std::map<std::tuple<long long, long long, long long>, uint32_t> shared;
    for (int f = 0; f < 6; ++f) {
      std::vector<uint32_t> pos(size_t((m + 1) * (m + 1))), uv(pos.size());
      for (int b = 0; b <= m; ++b)
        for (int a = 0; a <= m; ++a) {
          const double fa = -1.0 + 2.0 * a / m, fb = -1.0 + 2.0 * b / m;
          const SurfaceSample s = at(f, fa, fb);
          const auto key = std::make_tuple(std::llround(s.n.x * 1e9), std::llround(s.n.y * 1e9),
                                           std::llround(s.n.z * 1e9));
          auto it = shared.find(key);
          const uint32_t p = it != shared.end() ? it->second : mb.addPosition(s.b, s.nb);
          if (it == shared.end()) shared.emplace(key, p);
          const size_t k = size_t(b * (m + 1) + a);
          pos[k] = p;
          uv[k] = mb.addUv(atlasUv(f, (fa + 1.0) * 0.5 * n_ - 0.5, (fb + 1.0) * 0.5 * n_ - 0.5));
        }
      auto id = [&](int a, int b) { return size_t(b * (m + 1) + a); };
      for (int b = 0; b < m; ++b)
        for (int a = 0; a < m; ++a) {
          // Alternate the diagonal by quadrant so the triangulation is symmetric on the face.
          const bool flip = (a < m / 2) != (b < m / 2);
          if (!flip) {
            mb.addTriangle({pos[id(a, b)], pos[id(a + 1, b)], pos[id(a + 1, b + 1)]},
                           {uv[id(a, b)], uv[id(a + 1, b)], uv[id(a + 1, b + 1)]});
            mb.addTriangle({pos[id(a, b)], pos[id(a + 1, b + 1)], pos[id(a, b + 1)]},
                           {uv[id(a, b)], uv[id(a + 1, b + 1)], uv[id(a, b + 1)]});
          } else {
            mb.addTriangle({pos[id(a, b)], pos[id(a + 1, b)], pos[id(a, b + 1)]},
                           {uv[id(a, b)], uv[id(a + 1, b)], uv[id(a, b + 1)]});
            mb.addTriangle({pos[id(a + 1, b)], pos[id(a + 1, b + 1)], pos[id(a, b + 1)]},
                           {uv[id(a + 1, b)], uv[id(a + 1, b + 1)], uv[id(a, b + 1)]});
          }
        }
    }
    return mb.take();
  }
  nlohmann::json parameters() const override {
    return {{"name", "sphere"}, {"radius", rho_}, {"mapping", "cube"}};
  }
  void bbox(Vec3& lo, Vec3& hi) const override {
    lo = {-rho_, -rho_, -rho_};
    hi = {rho_, rho_, rho_};
  }
  double maxDisplacement() const override { return 0.9 * rho_ + margin_; }

 private:
  struct Face {
    Vec3 c, u, v;
  };
  SurfaceSample at(int face, double a, double b) const {
    const Face& f = faces_[size_t(face)];
    const Vec3 n = normalize(f.c + a * f.u + b * f.v);
    return offsetSample(rho_ * n, n);
  }

  double rho_;
  int n_ = 0;  // valid texels per face side
  std::array<Face, 6> faces_{};
};

// ---------------------------------------------------------------------------------------------
// Capped cylinders, axis y, radius rho, height h, centred at the origin. Charts: 0 = side
// (u = angle, periodic; v = height, texel row 0 at the top), 1 = top cap, 2 = bottom cap
// (planar disk coordinates). Side point (rho + f) (cos phi, 0, sin phi) + y (0, 1, 0), f = the
// relief (0 for the plain cylinders). Across a rim the gutter holds the point at the same
// geodesic distance on the other side of the edge.

class CylinderShape : public Shape {
 public:
  enum class Variant { kPlain, kCggm, kRelief };

  CylinderShape(const ParametricOptions& o, Variant variant, const std::string& source)
      : Shape(o.resolution, o.resolution),
        variant_(variant),
        radius_option_(o.radius),
        rho_(0.5 * o.radius),
        h_(o.height) {
    if (variant_ == Variant::kRelief) relief_max_ = 0.08 * rho_;
    layout(o, source);
  }
  double marginScale() const override { return rho_; }
  bool inDomain(int chart, int i, int j) const override {
    if (chart == 0) return i >= 0 && i < n_u_ && j >= 0 && j < n_v_;
    if (i < 0 || i >= n_c_ || j < 0 || j >= n_c_) return false;
    const double x = capX(i), z = capZ(chart == 1, j);
    return x * x + z * z < rho_ * rho_;
  }
  SurfaceSample eval(int chart, double i, double j, bool with_normal = true) const override {
    if (chart == 0)
      return side(kTwoPi * (i + 0.5) / n_u_, 0.5 * h_ - (j + 0.5) * t_v_, with_normal);
    return cap(chart == 1, capX(i), capZ(chart == 1, j));
  }
  Unfolded unfold(int chart, int i, int j) const override {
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
  uint8_t material(int chart, int i, int j) const override {
    if (variant_ != Variant::kCggm || chart != 0) return 0;
    return letterAt(kTwoPi * (i + 0.5) / n_u_, 0.5 * h_ - (j + 0.5) * t_v_) ? 1 : 0;
  }
  double signedDistance(Vec3 p) const override {
    const double r = std::hypot(p.x, p.z);
    double phi = std::atan2(p.z, p.x);
    if (phi < 0) phi += kTwoPi;
    const double dx = r - (rho_ + relief(phi, std::clamp(p.y, -0.5 * h_, 0.5 * h_)));
    const double dy = std::abs(p.y) - 0.5 * h_;
    return std::min(std::max(dx, dy), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
  }
  BaseMesh baseMesh(int target) const override;
  nlohmann::json parameters() const override {
    static const char* names[] = {"cylinder", "cggm-cylinder", "relief-cylinder"};
    nlohmann::json j = {{"name", names[int(variant_)]},
                        {"radius", radius_option_},
                        {"cylinder_radius", rho_},
                        {"height", h_},
                        {"axis", "y"}};
    if (variant_ == Variant::kCggm) {
      j["text"] = kText;
      j["text_height"] = kTextHeight * h_;
      j["materials"] = {0, 1};
    }
    if (variant_ == Variant::kRelief) j["relief_max"] = relief_max_;
    return j;
  }
  void bbox(Vec3& lo, Vec3& hi) const override {
    const double r = rho_ + relief_max_;
    lo = {-r, -0.5 * h_, -r};
    hi = {r, 0.5 * h_, r};
  }
  double maxDisplacement() const override { return 0.9 * rho_ + margin_ + relief_max_; }

 private:
  static constexpr const char* kText = "CGGM";
  static constexpr double kTextHeight = 0.6;  // of the cylinder height
  static constexpr double kTextSpan = kPi;    // angle the text spans, centred on +z

  // Chooses texel counts so that the texel size is about the same on the side and the caps, and
  // lays out the side as a wide tile with the caps below it (or, for tall cylinders, beside it).
  void layout(const ParametricOptions& o, const std::string& source) {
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

  // Cap chart frames: x = +X; top cap rows run towards -Z, bottom cap rows towards +Z, so that
  // S_u x S_v = +y on top and -y at the bottom.
  double capX(double i) const { return -rho_ + (i + 0.5) * t_c_; }
  double capZ(bool top, double j) const {
    return top ? rho_ - (j + 0.5) * t_c_ : -rho_ + (j + 0.5) * t_c_;
  }

  double relief(double phi, double y) const {
    if (variant_ != Variant::kRelief) return 0.0;
    // Fades to 0 within a band near each rim so the surface meets the caps continuously.
    const double rim = 0.5 * h_ - std::abs(y);
    const double fade = smootherstep((rim - 0.05 * h_) / (0.10 * h_));
    if (fade <= 0) return 0.0;
    // Three horizontal rings and twelve vertical ribs, raised-cosine profiles, soft union.
    double ring = 0;
    for (const double yc : {-0.25, 0.0, 0.25}) ring += bump((y - yc * h_) / (0.05 * h_));
    constexpr int kRibs = 12;  // 0.12 rad half-width: the nearest rib is the only one
    const double k = std::round(phi * kRibs / kTwoPi - 0.5);
    const double rib = 0.75 * bump((phi - kTwoPi * (k + 0.5) / kRibs) / 0.12);
    return relief_max_ * fade * (1.0 - (1.0 - std::min(ring, 1.0)) * (1.0 - rib));
  }

  SurfaceSample side(double phi, double y, bool with_normal = true) const {
    const Vec3 er{std::cos(phi), 0.0, std::sin(phi)};
    const Vec3 ey{0, 1, 0};
    if (variant_ != Variant::kRelief) return offsetSample(rho_ * er + y * ey, er);
    const double f = relief(phi, y);
    SurfaceSample s;
    s.s = (rho_ + f) * er + y * ey;
    s.b = (rho_ + relief_max_ + margin_) * er + y * ey;
    s.nb = er;
    s.d0 = relief_max_ + margin_ - f;
    if (!with_normal) return s;
    // Outward normal of (rho + f) e_r + y e_y: (rho + f) e_r - f_phi e_phi - (rho + f) f_y e_y.
    constexpr double kStep = 1e-6;
    const double f_phi = (relief(phi + kStep, y) - relief(phi - kStep, y)) / (2 * kStep);
    const double f_y = (relief(phi, y + kStep) - relief(phi, y - kStep)) / (2 * kStep);
    const Vec3 ephi{-std::sin(phi), 0.0, std::cos(phi)};
    s.n = normalize((rho_ + f) * er - f_phi * ephi - (rho_ + f) * f_y * ey);
    return s;
  }
  SurfaceSample cap(bool top, double x, double z) const {
    const Vec3 n{0, top ? 1.0 : -1.0, 0};
    return offsetSample({x, top ? 0.5 * h_ : -0.5 * h_, z}, n);
  }

  // True when side point (phi, y) is inside a letter of "CGGM" (5x7 glyphs, one blank column
  // between letters), read left to right by a viewer on +z with y up.
  bool letterAt(double phi, double y) const {
    constexpr int kLetters = 4;
    constexpr int kColumns = kLetters * (font5x7::kGlyphWidth + 1) - 1;
    const double left = 0.5 * kPi + 0.5 * kTextSpan;
    const double col = (left - phi) / kTextSpan * kColumns;
    const double row = (0.5 * kTextHeight * h_ - y) / (kTextHeight * h_) * font5x7::kGlyphHeight;
    if (col < 0 || col >= kColumns || row < 0 || row >= font5x7::kGlyphHeight) return false;
    const int c = int(col), letter = c / (font5x7::kGlyphWidth + 1);
    return font5x7::pixel(kText[letter], c % (font5x7::kGlyphWidth + 1), int(row));
  }

  Variant variant_;
  double radius_option_, rho_, h_, relief_max_ = 0;
  int n_u_ = 0, n_v_ = 0, n_c_ = 0;     // side columns, side rows, cap diameter (texels)
  double t_u_ = 0, t_v_ = 0, t_c_ = 0;  // texel sizes (model units)
};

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
      const Vec3 er{std::cos(phi), 0, std::sin(phi)};
      if (a < nphi)
        side_pos[size_t(b * nphi + a)] = mb.addPosition(side_radius * er + Vec3{0, y, 0}, er);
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
    const Vec3 n{0, top ? 1.0 : -1.0, 0};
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

// ---------------------------------------------------------------------------------------------
// Building the bundle from a shape.

/// Deepest point of the base mesh inside S (0 when the mesh lies on or outside S), sampled on
/// a barycentric grid of every triangle.
double basePenetration(const Shape& shape, const BaseMesh& mesh) {
  constexpr int kSteps = 4;
  double deepest = 0;
  for (const auto& t : mesh.position_indices) {
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const auto& q = mesh.positions[t[size_t(k)]];
      p[k] = {q[0], q[1], q[2]};
    }
    for (int a = 0; a <= kSteps; ++a)
      for (int b = 0; a + b <= kSteps; ++b) {
        const double wa = double(a) / kSteps, wb = double(b) / kSteps;
        const Vec3 x = wa * p[0] + wb * p[1] + (1.0 - wa - wb) * p[2];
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

std::unique_ptr<Shape> makeShape(const ParametricOptions& o, const std::string& source) {
  if (o.shape == "torus") return std::make_unique<TorusShape>(o, source);
  if (o.shape == "sphere") return std::make_unique<SphereShape>(o, source);
  if (o.shape == "cylinder")
    return std::make_unique<CylinderShape>(o, CylinderShape::Variant::kPlain, source);
  if (o.shape == "cggm-cylinder")
    return std::make_unique<CylinderShape>(o, CylinderShape::Variant::kCggm, source);
  return std::make_unique<CylinderShape>(o, CylinderShape::Variant::kRelief, source);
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

  ModelBundle m;
  m.width = W;
  m.height = H;
  m.gutter = g;
  m.max_displacement = float(shape->maxDisplacement());
  m.base_position = PlanarImage(W, H, 3);
  m.base_normal = PlanarImage(W, H, 3);
  m.displacement = PlanarImage(W, H, 1);
  m.original_normal = PlanarImage(W, H, 3);
  m.surface_derivatives = PlanarImage(W, H, 15);
  m.material.assign(texels, 0);
  m.valid = atlas.valid;

  std::vector<double> S(3 * texels, 0.0);  // the surface at valid and gutter texels, in double
  auto store = [&](size_t idx, const SurfaceSample& s, bool with_normal) {
    S[3 * idx] = s.s.x;
    S[3 * idx + 1] = s.s.y;
    S[3 * idx + 2] = s.s.z;
    const Vec3* v[2] = {&s.b, &s.nb};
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
  parallelFor(H, workerCount(H), [&](int y) {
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
  parallelFor(H, workerCount(H), [&](int y) {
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
  parallelFor(H, workerCount(H), [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t idx = size_t(y) * W + x;
      if (!atlas.valid[idx]) continue;
      const int c = atlas.chart_of[idx];
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          WINDWORN_CHECK(atlas.chart_of[size_t(y + dy) * W + (x + dx)] == c);
      auto at = [&](int dx, int dy) {
        const size_t k = 3 * (size_t(y + dy) * W + (x + dx));
        return Vec3{S[k], S[k + 1], S[k + 2]};
      };
      const Vec3 s0 = at(0, 0), sl = at(-1, 0), sr = at(1, 0), sd = at(0, -1), su = at(0, 1);
      const Vec3 d[5] = {
          0.5 * (sr - sl),    0.5 * (su - sd),
          sr - 2.0 * s0 + sl, 0.25 * (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1)),
          su - 2.0 * s0 + sd,
      };
      for (int k = 0; k < 5; ++k) {
        m.surface_derivatives.plane(3 * k)[idx] = float(d[k].x);
        m.surface_derivatives.plane(3 * k + 1)[idx] = float(d[k].y);
        m.surface_derivatives.plane(3 * k + 2)[idx] = float(d[k].z);
      }
      const Vec3 n = normalize(cross(d[0], d[1]));
      m.original_normal.plane(0)[idx] = float(n.x);
      m.original_normal.plane(1)[idx] = float(n.y);
      m.original_normal.plane(2)[idx] = float(n.z);
    }
  });

  m.base_mesh = std::move(base);

  size_t valid_count = 0;
  for (const uint8_t v : atlas.valid) valid_count += v;
  Vec3 lo, hi;
  shape->bbox(lo, hi);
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
                  {"charts", charts.size()}};
  j["seconds"] = {{"total", seconds}};
  j["preprocess"] = {{"resolution", options.resolution},
                     {"gutter", g},
                     {"base_vertices", options.base_vertices},
                     {"shell_margin", options.shell_margin}};
  return m;
}

}  // namespace windworn
