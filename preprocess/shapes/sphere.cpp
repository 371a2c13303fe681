// The cube-sphere: six face charts, point = rho * normalize(c + a U + b V), (a, b) in [-1, 1]^2,
// U x V = c so that S_u x S_v points outward. Tiles: 3 x 2 squares of side floor(W / 3).
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "common/vec.h"
#include "shapes/shape.h"
#include "windworn/error.h"

namespace windworn::shapes {
namespace {

glm::dvec3 axis(int k) {
  return k == 0 ? glm::dvec3{1, 0, 0} : (k == 1 ? glm::dvec3{0, 1, 0} : glm::dvec3{0, 0, 1});
}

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
      WINDWORN_CHECK(glm::dot(glm::cross(face.u, face.v), face.c) > 0);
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
    const glm::dvec3 p = u.sample.s;
    int k = 0;
    for (int q = 1; q < 3; ++q)
      if (std::abs(p[q]) > std::abs(p[k])) k = q;
    const double pk = p[k];
    u.chart = 2 * k + (pk >= 0 ? 0 : 1);
    const Face& f = faces_[size_t(u.chart)];
    const double a = glm::dot(p, f.u) / std::abs(pk), b = glm::dot(p, f.v) / std::abs(pk);
    u.i = (a + 1.0) * 0.5 * n_ - 0.5;
    u.j = (b + 1.0) * 0.5 * n_ - 0.5;
    return u;
  }
  double signedDistance(glm::dvec3 p) const override { return glm::length(p) - rho_; }
  // The ray runs to where it leaves the ball.
  double insideClearance(glm::dvec3 p, glm::dvec3 dir, double signed_distance) const override {
    const double b = glm::dot(p, dir), c = glm::dot(p, p) - rho_ * rho_;
    return std::max(std::sqrt(std::max(b * b - c, 0.0)) - b, -signed_distance);
  }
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
  void bbox(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = {-rho_, -rho_, -rho_};
    hi = {rho_, rho_, rho_};
  }
  double maxDisplacement() const override { return 0.9 * rho_ + margin_; }

 private:
  struct Face {
    glm::dvec3 c, u, v;
  };
  SurfaceSample at(int face, double a, double b) const {
    const Face& f = faces_[size_t(face)];
    const glm::dvec3 n = normalizeOrZero(f.c + a * f.u + b * f.v);
    return offsetSample(rho_ * n, n);
  }

  double rho_;
  int n_ = 0;  // valid texels per face side
  std::array<Face, 6> faces_{};
};

}  // namespace

std::unique_ptr<Shape> makeSphere(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<SphereShape>(o, source);
}

}  // namespace windworn::shapes
