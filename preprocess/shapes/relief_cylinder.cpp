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
};

}  // namespace

std::unique_ptr<Shape> makeReliefCylinder(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<ReliefCylinder>(o, source);
}

}  // namespace windworn::shapes
