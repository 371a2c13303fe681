// The torus, axis z: S(phi, theta) = ((R + r cos theta) cos phi, (R + r cos theta) sin phi,
// r sin theta), phi = 2 pi u, theta = 2 pi v. One chart, periodic in both directions.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "shapes/shape.h"
#include "windworn/error.h"

namespace windworn::shapes {
namespace {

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
  double signedDistance(glm::dvec3 p) const override {
    // sqrt rather than hypot: several times faster, and the thickness rays call it a lot.
    const double q = std::sqrt(p.x * p.x + p.y * p.y) - R_;
    return std::sqrt(q * q + p.z * p.z) - r_;
  }
  // The tube's ball about the centre-circle point nearest p lies inside S: the ray runs at least
  // to where it leaves that ball.
  double insideClearance(glm::dvec3 p, glm::dvec3 dir, double signed_distance) const override {
    const double rho = std::sqrt(p.x * p.x + p.y * p.y);
    if (!(rho > 0)) return -signed_distance;
    const glm::dvec3 d = p - glm::dvec3{R_ * p.x / rho, R_ * p.y / rho, 0.0};
    const double b = glm::dot(d, dir), c = glm::dot(d, d) - r_ * r_;
    return std::max(std::sqrt(std::max(b * b - c, 0.0)) - b, -signed_distance);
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
  void bbox(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = {-(R_ + r_), -(R_ + r_), -r_};
    hi = {R_ + r_, R_ + r_, r_};
  }
  double maxDisplacement() const override { return 0.9 * r_ + margin_; }

 private:
  SurfaceSample at(double phi, double theta) const {
    const double cp = std::cos(phi), sp = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
    const glm::dvec3 n{ct * cp, ct * sp, st};
    const glm::dvec3 s{(R_ + r_ * ct) * cp, (R_ + r_ * ct) * sp, r_ * st};
    return offsetSample(s, n);
  }

  double R_, r_;
  int n_ = 0;  // valid texels per direction
};

}  // namespace

std::unique_ptr<Shape> makeTorus(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<TorusShape>(o, source);
}

}  // namespace windworn::shapes
