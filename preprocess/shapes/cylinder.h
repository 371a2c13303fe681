// Capped cylinders, axis y, radius rho, height h, centred at the origin: the plain cylinder
// (cylinder.cpp) and the two that build on it, the CGGM cylinder with letters in its material
// map (cggm_cylinder.cpp) and the relief cylinder with rings and ribs on its side
// (relief_cylinder.cpp). Charts: 0 = side (u = angle, periodic; v = height, texel row 0 at the
// top), 1 = top cap, 2 = bottom cap (planar disk coordinates). Side point
// (rho + f) (cos phi, 0, sin phi) + y (0, 1, 0), f = relief() (0 for the plain cylinders). Across
// a rim the gutter holds the point at the same geodesic distance on the other side of the edge.
#pragma once

#include <string>

#include "shapes/shape.h"

namespace windworn::shapes {

class CylinderShape : public Shape {
 public:
  /// `relief_max`: how far the side's relief reaches out of the radius (0 for none).
  CylinderShape(const ParametricOptions& o, const std::string& source, double relief_max = 0);

  double marginScale() const override { return rho_; }
  bool inDomain(int chart, int i, int j) const override;
  SurfaceSample eval(int chart, double i, double j, bool with_normal = true) const override;
  Unfolded unfold(int chart, int i, int j) const override;
  double signedDistance(glm::dvec3 p) const override;
  /// Within the plain cylinder of radius rho, where the ray leaves it (the caps' planes, the
  /// circle), at least; elsewhere (in a relief) distanceBound.
  double insideClearance(glm::dvec3 p, glm::dvec3 dir, double signed_distance) const override;
  BaseMesh baseMesh(int target) const override;
  nlohmann::json parameters() const override;
  void bbox(glm::dvec3& lo, glm::dvec3& hi) const override;
  double maxDisplacement() const override { return 0.9 * rho_ + margin_ + relief_max_; }

 protected:
  /// The shape's name after "builtin:".
  virtual const char* name() const { return "cylinder"; }
  /// The side's relief at (phi, y): the radial offset of S from rho.
  virtual double relief(double /*phi*/, double /*y*/) const { return 0.0; }
  /// The side's sample at angle phi and height y (S = B - margin * N_B on the plain cylinder).
  virtual SurfaceSample side(double phi, double y, bool with_normal = true) const;
  /// For a point p inside S: a lower bound on its distance to S (-signed_distance: exact without
  /// relief).
  virtual double distanceBound(glm::dvec3 /*p*/, double signed_distance) const {
    return -signed_distance;
  }

  double rho_, h_, relief_max_;
  int n_u_ = 0, n_v_ = 0, n_c_ = 0;     // side columns, side rows, cap diameter (texels)
  double t_u_ = 0, t_v_ = 0, t_c_ = 0;  // texel sizes (model units)

 private:
  void layout(const ParametricOptions& o, const std::string& source);
  // Cap chart frames: x = +X; top cap rows run towards -Z, bottom cap rows towards +Z, so that
  // S_u x S_v = +y on top and -y at the bottom.
  double capX(double i) const { return -rho_ + (i + 0.5) * t_c_; }
  double capZ(bool top, double j) const {
    return top ? rho_ - (j + 0.5) * t_c_ : -rho_ + (j + 0.5) * t_c_;
  }
  SurfaceSample cap(bool top, double x, double z) const;

  double radius_option_;
};

}  // namespace windworn::shapes
