// The original mesh's ray and distance queries for the bake (docs/design.md §2 step 7) and the
// thickness map (docs/bundles.md): a CGAL AABB tree over its triangles (Epick). The only
// translation unit of the atlas stages that includes CGAL. The tree and its
// distance-acceleration KD-tree are built up front, so the const queries run concurrently from
// the bake's worker threads.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "atlas/internal.h"
#include "windworn/error.h"

namespace windworn::atlas {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Traits = CGAL::AABB_traits<K, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;
using windworn::toDvec3;

K::Point_3 toPoint(glm::dvec3 p) {
  return {p.x, p.y, p.z};
}
glm::dvec3 toDvec3(const K::Point_3& p) {
  return {p.x(), p.y(), p.z()};
}

/// Traversal traits for the first crossing of origin + t * dir with t > min_t: the tree's
/// traversal with priority (AABB_tree::traversal_with_priority, as CGAL's Hausdorff distance
/// uses it: the nearer child box first, boxes beyond the best crossing so far pruned), slab
/// tests of the boxes and Moller-Trumbore tests of the triangles in double. Several times
/// cheaper than first_intersection's exact constructions for rays that run through the solid,
/// past many boxes, before they meet the surface.
class NearestCrossing {
 public:
  using Priority = double;
  struct Query {};  // the ray lives in the traits

  NearestCrossing(const std::vector<std::array<glm::dvec3, 3>>& corner_edges,
                  const Triangles& triangles, glm::dvec3 origin, glm::dvec3 dir, double min_t)
      : corner_edges_(corner_edges),
        first_(triangles.begin()),
        origin_(origin),
        dir_(dir),
        inv_(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z),
        min_t_(min_t) {}

  bool found() const { return face_ >= 0; }
  double t() const { return best_t_; }
  uint32_t face() const { return uint32_t(face_); }

  bool go_further() const { return true; }
  void intersection(const Query&, const Primitive& primitive) {
    const size_t f = size_t(primitive.id() - first_);
    const auto& [a, e1, e2] = corner_edges_[f];
    const glm::dvec3 p = glm::cross(dir_, e2);
    const double det = glm::dot(e1, p);
    if (!(std::abs(det) > 0)) return;  // the ray runs in the triangle's plane
    const double inv_det = 1.0 / det;
    const glm::dvec3 s = origin_ - a;
    // Barycentric tests a hair wide, so a ray through an edge or a corner is never lost to
    // rounding between the faces that share it.
    constexpr double kSlack = 1e-10;
    const double u = glm::dot(s, p) * inv_det;
    if (u < -kSlack || u > 1 + kSlack) return;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(dir_, q) * inv_det;
    if (v < -kSlack || u + v > 1 + kSlack) return;
    const double t = glm::dot(e2, q) * inv_det;
    if (t > min_t_ && t < best_t_) {
      best_t_ = t;
      face_ = int64_t(f);
    }
  }
  template <class Node>
  bool do_intersect(const Query& query, const Node& node) const {
    return do_intersect_with_priority(query, node).first;
  }
  template <class Node>
  std::pair<bool, double> do_intersect_with_priority(const Query&, const Node& node) const {
    const CGAL::Bbox_3& b = node.bbox();
    double t0 = min_t_, t1 = best_t_;
    auto slab = [&](int k, double lo, double hi) {
      if (dir_[k] == 0) return origin_[k] >= lo && origin_[k] <= hi;
      const double a = (lo - origin_[k]) * inv_[k], c = (hi - origin_[k]) * inv_[k];
      t0 = std::max(t0, std::min(a, c));
      t1 = std::min(t1, std::max(a, c));
      return true;
    };
    const bool in =
        slab(0, b.xmin(), b.xmax()) && slab(1, b.ymin(), b.ymax()) && slab(2, b.zmin(), b.zmax());
    // Widened by far more than the rounding, so it never drops the box of a crossing.
    return {in && t0 <= t1 + 1e-12 * std::abs(t1), -t0};  // the nearer box first
  }

 private:
  const std::vector<std::array<glm::dvec3, 3>>& corner_edges_;
  Triangles::const_iterator first_;
  glm::dvec3 origin_, dir_, inv_;
  double min_t_;
  double best_t_ = std::numeric_limits<double>::infinity();
  int64_t face_ = -1;
};

}  // namespace

struct OriginalMesh::Impl {
  Triangles triangles;
  std::vector<glm::dvec3> normal;                       // unnormalized face normals (CCW, outward)
  std::vector<std::array<glm::dvec3, 3>> corner_edges;  // a, b - a, c - a (exitAlong)
  std::vector<uint8_t> two_sided, turned_over;
  Tree tree;

  struct RayHit {
    double t;
    uint32_t face;
    glm::dvec3 point{};
  };

  /// First hit of origin + t * dir, t >= 0.
  std::optional<RayHit> first(glm::dvec3 origin, glm::dvec3 dir) const {
    const K::Ray_3 ray(toPoint(origin), K::Vector_3(dir.x, dir.y, dir.z));
    const auto hit = tree.first_intersection(ray);
    if (!hit) return std::nullopt;
    const uint32_t face = uint32_t(hit->second - triangles.begin());
    glm::dvec3 p{};
    if (const K::Point_3* q = boost::get<K::Point_3>(&hit->first)) {
      p = toDvec3(*q);
    } else if (const K::Segment_3* s = boost::get<K::Segment_3>(&hit->first)) {
      const glm::dvec3 a = toDvec3(s->source()), b = toDvec3(s->target());
      p = glm::dot(a - origin, dir) <= glm::dot(b - origin, dir) ? a : b;
    } else {
      return std::nullopt;
    }
    return RayHit{std::max(0.0, glm::dot(p - origin, dir)), face, p};
  }
};

OriginalMesh::OriginalMesh(const TriMesh& mesh, std::vector<uint8_t> two_sided,
                           std::vector<uint8_t> turned_over)
    : impl_(std::make_unique<Impl>()) {
  WINDWORN_CHECK(two_sided.empty() || two_sided.size() == mesh.faces.size());
  WINDWORN_CHECK(turned_over.empty() || turned_over.size() == mesh.faces.size());
  impl_->two_sided = std::move(two_sided);
  impl_->turned_over = std::move(turned_over);
  impl_->triangles.reserve(mesh.faces.size());
  impl_->normal.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = toDvec3(mesh.positions[f[0]]), b = toDvec3(mesh.positions[f[1]]),
                     c = toDvec3(mesh.positions[f[2]]);
    impl_->triangles.emplace_back(toPoint(a), toPoint(b), toPoint(c));
    impl_->normal.push_back(glm::cross(b - a, c - a));
    impl_->corner_edges.push_back({a, b - a, c - a});
  }
  if (impl_->triangles.empty()) throw Error("original mesh has no faces");
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
  // One query of each kind on this thread, so nothing is built lazily under the workers.
  const K::Point_3 probe = impl_->triangles.front().vertex(0);
  (void)impl_->tree.closest_point(probe);
  (void)impl_->tree.first_intersection(K::Ray_3(probe, K::Vector_3(0, 0, 1)));
}

OriginalMesh::~OriginalMesh() = default;

OriginalMesh::Query OriginalMesh::castInward(glm::dvec3 origin, glm::dvec3 dir,
                                             double outward_limit) const {
  Query q;
  if (const auto hit = impl_->first(origin, -dir)) {
    const bool front = glm::dot(impl_->normal[hit->face], dir) > 0;
    const bool two_sided = !impl_->two_sided.empty() && impl_->two_sided[hit->face];
    // On an open sheet, a hit far beyond the nearest surface went through a hole to some other
    // part (the far wall): not what lies under this point. Rays within ~83 degrees of the
    // surface normal stay under 8x the distance.
    const bool through_hole =
        two_sided &&
        hit->t > 8.0 * std::sqrt(CGAL::squared_distance(
                           toPoint(origin), impl_->tree.closest_point(toPoint(origin))));
    const bool turned = !impl_->turned_over.empty() && impl_->turned_over[hit->face];
    if ((front || two_sided || turned) && !through_hole) {
      q.kind = Kind::kHit;
      q.flipped = !front;
      q.t = hit->t;
      q.face = hit->face;
      q.point = hit->point;
      return q;
    }
    q.back_face = true;
  }
  if (const auto out = impl_->first(origin, dir); out && out->t <= outward_limit) {
    q.kind = Kind::kOutward;
    q.t = 0;
    q.face = out->face;
    q.point = out->point;
    return q;
  }
  Query closest = closestOnRay(origin, dir);
  closest.back_face = q.back_face;
  return closest;
}

OriginalMesh::Query OriginalMesh::closestOnRay(glm::dvec3 origin, glm::dvec3 dir) const {
  Query q;
  // The point of the inward ray closest to the mesh. Samples over twice the
  // origin's distance find the best stretch of the ray; alternating projections from there
  // (closest mesh point of the ray point, then the ray point closest to that; each step lowers
  // the distance) settle on the local minimum. Queries start from the last closest point.
  K::Point_3 hint = impl_->tree.closest_point(toPoint(origin));
  const double reach = 2.0 * glm::length(origin - toDvec3(hint)) + 1e-300;
  auto closestAt = [&](double t) {
    const K::Point_3 p = toPoint(origin - t * dir);
    hint = impl_->tree.closest_point(p, hint);
    return CGAL::squared_distance(p, hint);
  };
  constexpr int kSamples = 8;
  double t = 0, best = CGAL::squared_distance(toPoint(origin), hint);
  K::Point_3 best_point = hint;
  for (int k = 1; k <= kSamples; ++k) {
    const double tk = reach * k / kSamples;
    const double d = closestAt(tk);
    if (d < best) {
      best = d;
      t = tk;
      best_point = hint;
    }
  }
  hint = best_point;
  for (int it = 0; it < 8; ++it) {
    const double next = std::max(0.0, glm::dot(origin - toDvec3(hint), dir));
    if (std::abs(next - t) <= 1e-9 * reach) break;
    const K::Point_3 previous = hint;
    const double d = closestAt(next);
    if (!(d < best)) {
      hint = previous;
      break;
    }
    best = d;
    t = next;
  }
  const auto cp = impl_->tree.closest_point_and_primitive(toPoint(origin - t * dir));
  q.kind = Kind::kClosest;
  q.point = toDvec3(cp.first);
  q.face = uint32_t(cp.second - impl_->triangles.begin());
  q.t = t;
  return q;
}

OriginalMesh::Thickness OriginalMesh::exitAlong(glm::dvec3 start, glm::dvec3 dir,
                                                double epsilon) const {
  NearestCrossing crossing(impl_->corner_edges, impl_->triangles, start, dir, epsilon);
  impl_->tree.traversal_with_priority(NearestCrossing::Query{}, crossing);
  Thickness r;
  if (!crossing.found()) return r;
  r.crossing =
      glm::dot(impl_->normal[crossing.face()], dir) > 0 ? Crossing::kExit : Crossing::kEntry;
  r.t = crossing.t();
  return r;
}

double OriginalMesh::distance(glm::dvec3 p, glm::dvec3* closest) const {
  const K::Point_3 c = impl_->tree.closest_point(toPoint(p));
  const glm::dvec3 cv = toDvec3(c);
  if (closest) *closest = cv;
  return glm::length(p - cv);
}

}  // namespace windworn::atlas
