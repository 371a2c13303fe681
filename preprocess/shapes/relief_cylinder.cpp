// The relief cylinder: the capped cylinder (cylinder.h) with three horizontal rings and twelve
// vertical ribs on its side (raised-cosine profiles, soft union, fading out near the rims). Its
// base B is the plain cylinder of radius rho + relief_max + margin enclosing the relief, so d0
// varies: S = B - d0 * N_B with d0 = relief_max + margin - relief.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "common/vec.h"
#include "shapes/cylinder.h"

namespace windworn::shapes {
namespace {

double smootherstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (t * (6.0 * t - 15.0) + 10.0);
}
// Raised-cosine bump of half-width 1: 1 at 0, 0 from |x| >= 1 on (C1).
double bump(double x) {
  return std::abs(x) < 1.0 ? 0.5 * (1.0 + std::cos(kPi * x)) : 0.0;
}

class ReliefCylinder : public CylinderShape {
  // The relief's profiles: rings and the rim fade relative to the height, ribs in radians.
  static constexpr double kRingOffset = 0.25, kRingHalfWidth = 0.05;
  static constexpr double kFadeStart = 0.05, kFadeWidth = 0.10;
  static constexpr double kRibHalfWidth = 0.12, kRibHeight = 0.75;
  // The rings end before the rim fade begins (distanceBound relies on it).
  static_assert(kRingOffset + kRingHalfWidth <= 0.5 - kFadeStart - kFadeWidth);

 public:
  ReliefCylinder(const ParametricOptions& o, const std::string& source)
      : CylinderShape(o, source, 0.08 * (0.5 * o.radius)) {}

  nlohmann::json parameters() const override {
    nlohmann::json j = CylinderShape::parameters();
    j["relief_max"] = relief_max_;
    return j;
  }

 protected:
  const char* name() const override { return "relief-cylinder"; }

  double relief(double phi, double y) const override {
    // Fades to 0 within a band near each rim so the surface meets the caps continuously.
    const double rim = 0.5 * h_ - std::abs(y);
    const double fade = smootherstep((rim - kFadeStart * h_) / (kFadeWidth * h_));
    if (fade <= 0) return 0.0;
    // Three horizontal rings and twelve vertical ribs, raised-cosine profiles, soft union.
    double ring = 0;
    for (const double yc : {-kRingOffset, 0.0, kRingOffset})
      ring += bump((y - yc * h_) / (kRingHalfWidth * h_));
    constexpr int kRibs = 12;  // kRibHalfWidth: the nearest rib is the only one
    const double k = std::round(phi * kRibs / kTwoPi - 0.5);
    const double rib = kRibHeight * bump((phi - kTwoPi * (k + 0.5) / kRibs) / kRibHalfWidth);
    return relief_max_ * fade * (1.0 - (1.0 - std::min(ring, 1.0)) * (1.0 - rib));
  }

  // Inside the plain cylinder of radius rho the relief (r >= rho) and the caps are at least
  // plain = min(rho - r, h / 2 - |y|) away. signedDistance's side part r - rho - f(phi, y) is
  // not a distance: where r >= r0 its gradient is at most L(r0) = sqrt(1 + (f_phi / r0)^2 +
  // f_y^2), with the slopes of the profiles (smootherstep' <= 15/8, bump' <= pi/2; the rings and
  // the fade do not overlap, so f_y is the larger of theirs). From a point at r, S is at most
  // rho + relief_max - r away, so the way there stays beyond 2 r - rho - relief_max: from
  // r >= (1.9 rho + relief_max) / 2 beyond 0.9 rho, from r >= 3/4 rho + relief_max / 2 beyond
  // rho / 2. Nearer the axis |r - rho - f| / (rho - r) < 1.4 < L(rho / 2) (relief_max =
  // 0.08 rho). So |signedDistance| / L is a bound.
  double distanceBound(glm::dvec3 p, double signed_distance) const override {
    const double r = std::sqrt(p.x * p.x + p.z * p.z);
    if (r >= 0.5 * (1.9 * rho_ + relief_max_)) return -signed_distance / lipschitz_shell_;
    const double plain = std::min(rho_ - r, 0.5 * h_ - std::abs(p.y));
    return std::max(plain, -signed_distance / lipschitz_);
  }
  double lipschitz(double r0) const {
    const double f_y = relief_max_ / h_ *
                       std::max(kRibHeight * 15.0 / 8.0 / kFadeWidth, 0.5 * kPi / kRingHalfWidth);
    const double f_phi = relief_max_ * kRibHeight * 0.5 * kPi / kRibHalfWidth;
    return std::sqrt(1.0 + (f_phi / r0) * (f_phi / r0) + f_y * f_y);
  }

  SurfaceSample side(double phi, double y, bool with_normal = true) const override {
    const glm::dvec3 er{std::cos(phi), 0.0, std::sin(phi)};
    const glm::dvec3 ey{0, 1, 0};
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
    const glm::dvec3 ephi{-std::sin(phi), 0.0, std::cos(phi)};
    s.n = normalizeOrZero((rho_ + f) * er - f_phi * ephi - (rho_ + f) * f_y * ey);
    return s;
  }

 private:
  // distanceBound's: L(rho / 2) and, near the side, L(0.9 rho).
  const double lipschitz_ = lipschitz(0.5 * rho_), lipschitz_shell_ = lipschitz(0.9 * rho_);
};

}  // namespace

std::unique_ptr<Shape> makeReliefCylinder(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<ReliefCylinder>(o, source);
}

}  // namespace windworn::shapes
