// The vocabulary of the built-in parametric shapes (docs/design.md §2, "Parametric producer"): a
// shape is a few analytic charts; each chart owns a rectangular tile of the atlas and maps
// texel-index coordinates inside it (integers = texel centres) to chart parameters. A texel is
// valid when its centre lies in the chart's domain; gutter texels hold the surface point found by
// extending the chart past its border (periodic formula, the same cube-face formula, or the
// geodesic unfolding across a cylinder rim) and point at that point's owner. The base shell B
// is an outward offset of S (d0 = margin) or, for the relief cylinder, a plain cylinder
// enclosing the relief; S = B - d0 * N_B exactly. One file per shape (torus.cpp, sphere.cpp,
// cylinder.cpp, cggm_cylinder.cpp, relief_cylinder.cpp); parametric_model.cpp turns a shape
// into a model bundle.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "windworn/bundle.h"
#include "windworn/parametric.h"

namespace windworn::shapes {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

inline int wrapIndex(int i, int n) {
  return ((i % n) + n) % n;
}
/// Wraps a continuous texel-index coordinate of a periodic direction into [-0.5, n - 0.5).
inline double wrapCoordinate(double i, int n) {
  return i - n * std::floor((i + 0.5) / n);
}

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
  glm::dvec3 s{}, n{}, b{}, nb{};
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
  uint32_t addPosition(glm::dvec3 p, glm::dvec3 n);
  uint32_t addUv(std::array<float, 2> uv);
  void addTriangle(std::array<uint32_t, 3> p, std::array<uint32_t, 3> t);
  BaseMesh take() { return std::move(mesh_); }

 private:
  std::vector<glm::dvec3> positions_, normals_;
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
  virtual double signedDistance(glm::dvec3 p) const = 0;
  /// For a point p inside S (signed_distance = signedDistance(p) < 0): a lower bound on how far
  /// the ray p + t dir (dir unit, t >= 0) runs before it meets S. The thickness rays step this
  /// far, so no step passes the surface. The default, -signed_distance (p's distance to S),
  /// holds where signedDistance is exact.
  virtual double insideClearance(glm::dvec3 /*p*/, glm::dvec3 /*dir*/,
                                 double signed_distance) const {
    return -signed_distance;
  }
  /// The base mesh with about `target` vertices, at the current margin.
  virtual BaseMesh baseMesh(int target) const = 0;
  /// Throws InputError when the current margin makes the shell invalid.
  virtual void checkMargin(const std::string& /*source*/) const {}
  virtual nlohmann::json parameters() const = 0;
  virtual void bbox(glm::dvec3& lo, glm::dvec3& hi) const = 0;
  virtual double maxDisplacement() const = 0;

 protected:
  std::array<float, 2> atlasUv(int chart, double i, double j) const {
    const Chart& c = charts_[size_t(chart)];
    return {float((c.ox + i + 0.5) / width_), float((c.oy + j + 0.5) / height_)};
  }
  SurfaceSample offsetSample(glm::dvec3 s, glm::dvec3 n) const {
    return {s, n, s + margin_ * n, n, margin_};
  }

  int width_, height_;
  std::vector<Chart> charts_;
  double margin_ = 0;
};

// The shapes, by their names after "builtin:" (parametricShapeNames()). Throw InputError naming
// `source` when the resolution is too small for the gutter.
std::unique_ptr<Shape> makeTorus(const ParametricOptions& o, const std::string& source);
std::unique_ptr<Shape> makeSphere(const ParametricOptions& o, const std::string& source);
std::unique_ptr<Shape> makeCylinder(const ParametricOptions& o, const std::string& source);
std::unique_ptr<Shape> makeCggmCylinder(const ParametricOptions& o, const std::string& source);
std::unique_ptr<Shape> makeReliefCylinder(const ParametricOptions& o, const std::string& source);

}  // namespace windworn::shapes
