// The base mesh (docs/design.md §2 step 3, seed §3.2.1): QEM edge collapses of the outer shell
// (CGAL Surface_mesh_simplification, Garland–Heckbert plane policies, on the halfedge mesh:
// OpenMesh's TriMesh through CGAL's BGL adapter, mesh/cgal_mesh.h) under a veto filter for the
// seed's two constraints, and the height-field check used to validate the result.
//
// Input samples: every input face centroid (normal: the crease-aware interpolated normal a bake
// sees there) and every input vertex (area-weighted normal). Each sample is assigned to the base
// face above it (closest face); collapses only change the faces of the edge's star, so a
// candidate collapse re-assigns the star's samples to the star's new faces and checks them:
//   (1) no new face intersects the input (AABB tree, exact predicates); every sample stays
//       strictly under the base (below the plane of its new face) and at most `outer_bound`
//       under it (the outer bound: the offset surface of the input at that distance);
//   (2) every sample's normal stays within `max_normal_angle` of its base face's normal, the
//       margin that keeps the input a height field over the base (Collins & Hilton: overlap
//       appears where the two normals become perpendicular).
// Constraints the shell already breaks at a sample (a bridged crevice) may not get worse there.
// New faces may not flip (> 80 degrees turn) or become slivers. The accepted re-assignment is
// applied in the visitor's OnCollapsed, which CGAL calls right after the filter accepted.
// GCC 12 warns inside Eigen's 4x4 matrices of CGAL's Garland-Heckbert quadrics
// (-Wmaybe-uninitialized, a known false positive after inlining).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <unordered_map>
#include <vector>

// The BGL adapter for OpenMesh (and CGAL's BGL helpers) before the simplification headers: their
// templates call is_border etc. unqualified on OpenMesh handles, which ADL does not find.
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>
#include <CGAL/boost/graph/helpers.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <fmt/format.h>
#include <OpenMesh/Tools/Decimater/McDecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include "common/bake_directions.h"
#include "mesh/cgal_mesh.h"
#include "mesh/mesh_topology.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Mesh = detail::CgalMesh;  // OpenMesh through CGAL's BGL adapter
using Traits = detail::CgalTraits;
using TriangleVector = std::vector<Triangle>;
using TrianglePrimitive = CGAL::AABB_triangle_primitive<Kernel, TriangleVector::const_iterator>;
using TriangleTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, TrianglePrimitive>>;
namespace SMS = CGAL::Surface_mesh_simplification;

constexpr double kPi = 3.14159265358979323846;

glm::dvec3 toDvec3(const Point& p) {
  return {p.x(), p.y(), p.z()};
}
glm::dvec3 toDvec3(const Mesh::Point& p) {
  return {p[0], p[1], p[2]};
}
using windworn::toDvec3;
Point toPoint(const glm::dvec3& p) {
  return Point(p[0], p[1], p[2]);
}
Point toPoint(const std::array<double, 3>& p) {
  return Point(p[0], p[1], p[2]);
}

/// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection 5.1.5).
glm::dvec3 closestOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                             const glm::dvec3& c) {
  using namespace detail;
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ((d1 / (d1 - d3)) * ab);
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ((d2 / (d2 - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  const double denom = 1.0 / (va + vb + vc);
  return a + (((vb * denom) * ab) + ((vc * denom) * ac));
}

/// Contribution of triangle p[0..2] to the angle-weighted normal of its corner k.
glm::dvec3 cornerNormal(const glm::dvec3 p[3], int k) {
  const glm::dvec3 n = normalizeOrZero(glm::cross(p[1] - p[0], p[2] - p[0]));
  return cornerAngle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]) * n;
}

double triangleQuality(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  using namespace detail;
  const double area2 = glm::length(glm::cross(b - a, c - a));
  const glm::dvec3 e0 = b - a, e1 = c - b, e2 = a - c;
  const double s = glm::dot(e0, e0) + glm::dot(e1, e1) + glm::dot(e2, e2);
  return s > 0 ? 2.0 * std::sqrt(3.0) * area2 / s : 0.0;  // 4 sqrt(3) area / sum l^2
}

struct Sample {
  glm::dvec3 p, n;
  bool two_sided = false;  // on an open component: either side may face the base
};

/// The input samples (see the file comment; rim vertices excluded).
std::vector<Sample> inputSamples(const TriMesh& m, double crease_deg = 45.0) {
  const size_t nv = m.positions.size(), nf = m.faces.size();
  // Vertex -> faces (CSR).
  std::vector<uint32_t> start(nv + 1, 0), list(3 * nf);
  for (const auto& f : m.faces)
    for (uint32_t v : f) ++start[v + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < nf; ++f)
      for (uint32_t v : m.faces[f]) list[fill[v]++] = f;
  }
  std::vector<glm::dvec3> area_n(nf), unit_n(nf);
  for (size_t f = 0; f < nf; ++f) {
    area_n[f] = detail::faceCross(m, f);
    unit_n[f] = normalizeOrZero(area_n[f]);
  }
  // Open components (boundary or non-manifold edges): samples there are two-sided.
  const detail::OpenParts parts = detail::openParts(m);
  const std::vector<uint8_t>& rim = parts.rim;

  const double cos_crease = std::cos(crease_deg * kPi / 180.0);
  std::vector<Sample> s(nf + nv);
  std::vector<uint8_t> keep(nf + nv, 1);
  parallelFor(nf, [&](size_t f) {
    glm::dvec3 n{0, 0, 0};
    glm::dvec3 c{0, 0, 0};
    for (uint32_t v : m.faces[f]) {
      glm::dvec3 corner{0, 0, 0};
      for (uint32_t k = start[v]; k < start[v + 1]; ++k) {
        const uint32_t g = list[k];
        if (glm::dot(unit_n[g], unit_n[f]) >= cos_crease) corner = corner + area_n[g];
      }
      n = n + normalizeOrZero(corner);
      c = c + toDvec3(m.positions[v]);
    }
    s[f].p = (1.0 / 3.0) * c;
    s[f].n = normalizeOrZero(n);
    s[f].two_sided = parts.open[f] != 0;
    if (glm::length(s[f].n) == 0) keep[f] = 0;
  });
  parallelFor(nv, [&](size_t v) {
    glm::dvec3 n{0, 0, 0};
    bool two = false;
    for (uint32_t k = start[v]; k < start[v + 1]; ++k) {
      n = n + area_n[list[k]];
      two = two || parts.open[list[k]];
    }
    Sample& x = s[nf + v];
    x.p = toDvec3(m.positions[v]);
    x.n = normalizeOrZero(n);
    x.two_sided = two;
    // Vertices on boundary or non-manifold edges sit on a rim the shell wraps around: no single
    // base normal is "above" them (their faces' centroids stand for them).
    if (glm::length(x.n) == 0 || rim[v]) keep[nf + v] = 0;
  });
  std::vector<Sample> out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i)
    if (keep[i]) out.push_back(s[i]);
  return out;
}

TriangleVector trianglesOf(const TriMesh& m) {
  TriangleVector t;
  t.reserve(m.faces.size());
  for (const auto& f : m.faces)
    t.emplace_back(toPoint(m.positions[f[0]]), toPoint(m.positions[f[1]]),
                   toPoint(m.positions[f[2]]));
  return t;
}

// ---------------------------------------------------------------------------------------------
// The constrained simplification.

struct Context {
  const SimplifyOptions* options = nullptr;
  SimplifyStats stats;
  std::vector<Sample> samples;
  std::vector<uint32_t> sample_face;
  std::vector<float> sample_cos, sample_height;
  std::vector<uint8_t> sample_below;
  std::vector<std::vector<uint32_t>> face_samples;
  TriangleVector original_triangles;
  TriangleTree original_tree;
  double cos_min = 0, cos_flip = 0;
  double touch = 0;      // heights below this count as touching the input
  double sin_graze = 0;  // bake rays closer than this to a hit face's plane graze it
  bool closed_input = false;
  std::vector<glm::dvec3> vnsum;  // per base vertex: sum of its faces' area-weighted normals

  // The star of the candidate collapse, and the pending re-assignment.
  struct StarFace {
    Traits::face_descriptor face;
    glm::dvec3 a, b, c;  // new triangle (the moved vertex replaced by the placement)
    glm::dvec3 normal;   // unit normal of the new triangle
  };
  std::vector<StarFace> star;
  std::vector<Traits::face_descriptor> removed;
  struct Pending {
    uint32_t sample;
    uint32_t star;
    float cos, height;
    uint8_t below;
  };
  std::vector<Pending> pending;
  std::vector<std::pair<uint32_t, glm::dvec3>> pending_normals;  // vertex -> new normal sum
  bool pending_valid = false;

  size_t progress_every = 0, last_progress = 0;
  bool progress = false;
};

/// Whether collapsing the edge v0-v1 with its vertex placed at `q` keeps the base's constraints
/// (the veto filter of the file's comment); when it does, the re-assignment of the star's samples
/// is left pending in `c` for commitCollapse. The same check runs under CGAL's edge collapse and
/// OpenMesh's Decimater.
bool acceptCollapse(Context& c, const Mesh& m, Traits::vertex_descriptor v0,
                    Traits::vertex_descriptor v1, const glm::dvec3& q) {
  c.pending_valid = false;
  c.star.clear();
  c.removed.clear();
  c.pending_normals.clear();
  glm::dvec3 moved_sum{0, 0, 0};
  auto delta = [&](uint32_t w) -> glm::dvec3& {
    for (auto& [id, d] : c.pending_normals)
      if (id == w) return d;
    c.pending_normals.emplace_back(w, glm::dvec3{0, 0, 0});
    return c.pending_normals.back().second;
  };
  double old_quality = 1.0;
  for (const auto v : {v0, v1}) {
    for (const auto h : CGAL::halfedges_around_target(halfedge(v, m), m)) {
      const auto f = face(h, m);
      if (f == Traits::null_face()) continue;
      std::array<Traits::vertex_descriptor, 3> tv;
      int k = 0;
      for (const auto w : CGAL::vertices_around_face(halfedge(f, m), m)) tv[size_t(k++)] = w;
      const bool has0 = tv[0] == v0 || tv[1] == v0 || tv[2] == v0;
      const bool has1 = tv[0] == v1 || tv[1] == v1 || tv[2] == v1;
      glm::dvec3 p[3], np[3];
      for (int i = 0; i < 3; ++i) {
        p[i] = toDvec3(m.point(tv[size_t(i)]));
        np[i] = (tv[size_t(i)] == v0 || tv[size_t(i)] == v1) ? q : p[i];
      }
      old_quality = std::min(old_quality, triangleQuality(p[0], p[1], p[2]));
      const bool removed_twice = has0 && has1 && v == v1;  // removed faces: seen from both
      for (int i = 0; i < 3 && !removed_twice; ++i) {
        const auto w = tv[size_t(i)];
        if (w == v0 || w == v1) {
          if (!(has0 && has1)) moved_sum = moved_sum + cornerNormal(np, i);
          continue;
        }
        auto& d = delta(uint32_t(w.idx()));
        d = d - cornerNormal(p, i);
        if (!(has0 && has1)) d = d + cornerNormal(np, i);
      }
      if (has0 && has1) {
        if (v == v0) c.removed.push_back(f);
        continue;
      }
      const glm::dvec3 old_n = normalizeOrZero(glm::cross(p[1] - p[0], p[2] - p[0]));
      const glm::dvec3 new_n = normalizeOrZero(glm::cross(np[1] - np[0], np[2] - np[0]));
      if (glm::dot(old_n, new_n) < c.cos_flip) {
        ++c.stats.vetoed_shape;
        return false;
      }
      c.star.push_back({f, np[0], np[1], np[2], new_n});
    }
  }
  const double q_limit = std::min(c.options->min_triangle_quality, old_quality);
  for (const auto& s : c.star)
    if (triangleQuality(s.a, s.b, s.c) < q_limit) {
      ++c.stats.vetoed_shape;
      return false;
    }
  if (c.star.empty()) return false;

  // Samples of the star (kept and removed faces) onto the new faces.
  c.pending.clear();
  auto check_face = [&](Traits::face_descriptor f) -> int {
    for (const uint32_t si : c.face_samples[f.idx()]) {
      const Sample& s = c.samples[si];
      double best = std::numeric_limits<double>::max();
      uint32_t best_k = 0;
      glm::dvec3 best_q{};
      for (uint32_t k = 0; k < c.star.size(); ++k) {
        const auto& t = c.star[k];
        const glm::dvec3 x = closestOnTriangle(s.p, t.a, t.b, t.c);
        const glm::dvec3 d = s.p - x;
        const double dd = glm::dot(d, d);
        if (dd < best) {
          best = dd;
          best_k = k;
          best_q = x;
        }
      }
      const auto& t = c.star[best_k];
      const double h = std::sqrt(best);
      const double side = glm::dot(s.p - best_q, t.normal);
      const bool below = side < 0 && h > c.touch;
      double cs = glm::dot(s.n, t.normal);
      if (s.two_sided) cs = std::abs(cs);
      if (!below && c.sample_below[si]) return 1;
      if (cs < std::min(c.cos_min, double(c.sample_cos[si])) - 1e-6) return 1;
      if (c.options->outer_bound > 0 &&
          h > std::max(c.options->outer_bound, double(c.sample_height[si])) * (1 + 1e-6))
        return 2;
      c.pending.push_back({si, best_k, float(cs), float(h), uint8_t(below)});
    }
    return 0;
  };
  for (const auto& s : c.star) {
    const int r = check_face(s.face);
    if (r == 1) ++c.stats.vetoed_heightfield;
    if (r == 2) ++c.stats.vetoed_outer;
    if (r) return false;
  }
  for (const auto f : c.removed) {
    const int r = check_face(f);
    if (r == 1) ++c.stats.vetoed_heightfield;
    if (r == 2) ++c.stats.vetoed_outer;
    if (r) return false;
  }

  // No new face may cut the input.
  for (const auto& s : c.star) {
    const Triangle t(toPoint(s.a), toPoint(s.b), toPoint(s.c));
    if (c.original_tree.do_intersect(t)) {
      ++c.stats.vetoed_intersection;
      return false;
    }
  }

  // Bake rays (along minus the interpolated normal, as the bake casts them) from the moved
  // vertex, the ring vertices and the new edges' midpoints: none may graze an input face
  // (convex sharp edges), and on closed inputs none may miss or hit a back face.
  for (auto& [w, d] : c.pending_normals) d = c.vnsum[w] + d;
  const glm::dvec3 nq = normalizeOrZero(moved_sum);
  auto bad_ray = [&](const glm::dvec3& from, const glm::dvec3& n) {
    const Kernel::Ray_3 ray(toPoint(from), Kernel::Vector_3(-n[0], -n[1], -n[2]));
    const auto hit = c.original_tree.first_intersection(ray);
    if (!hit) return c.closed_input;
    if (!boost::get<Point>(&hit->first)) return true;  // along a face's plane
    const Triangle& t = *hit->second;
    const glm::dvec3 fn =
        normalizeOrZero(glm::cross(toDvec3(t[1]) - toDvec3(t[0]), toDvec3(t[2]) - toDvec3(t[0])));
    const double cs = glm::dot(fn, n);
    return std::abs(cs) < c.sin_graze || (c.closed_input && cs < 0);
  };
  if (bad_ray(q, nq)) {
    ++c.stats.vetoed_rays;
    return false;
  }
  auto normal_of = [&](Traits::vertex_descriptor w) {
    for (const auto& [id, sum] : c.pending_normals)
      if (id == uint32_t(w.idx())) return normalizeOrZero(sum);
    return normalizeOrZero(c.vnsum[w.idx()]);
  };
  auto bad_edge = [&](const glm::dvec3& pa, const glm::dvec3& na, const glm::dvec3& pb,
                      const glm::dvec3& nb) {
    for (const double t : {0.25, 0.5, 0.75}) {
      const glm::dvec3 p = ((1 - t) * pa) + (t * pb);
      const glm::dvec3 n = normalizeOrZero(((1 - t) * na) + (t * nb));
      if (bad_ray(p, n)) return true;
    }
    return false;
  };
  for (const auto& [w, sum] : c.pending_normals) {
    const glm::dvec3 pw = toDvec3(m.point(Traits::vertex_descriptor(int(w))));
    const glm::dvec3 nw = normalizeOrZero(sum);
    if (bad_ray(pw, nw) || bad_edge(q, nq, pw, nw)) {
      ++c.stats.vetoed_rays;
      return false;
    }
  }
  // Centroids of the new faces (their normals: the corners' new normals).
  for (const auto& sf : c.star) {
    const auto h = halfedge(sf.face, m);
    glm::dvec3 n{0, 0, 0};
    for (const auto w : CGAL::vertices_around_face(h, m))
      n = n + ((w == v0 || w == v1) ? nq : normal_of(w));
    const glm::dvec3 centre = (1.0 / 3.0) * ((sf.a + sf.b) + sf.c);
    if (bad_ray(centre, normalizeOrZero(n))) {
      ++c.stats.vetoed_rays;
      return false;
    }
  }
  c.pending_normals.emplace_back(UINT32_MAX, moved_sum);  // the kept vertex, in OnCollapsed
  c.pending_normals.emplace_back(UINT32_MAX, moved_sum);  // the kept vertex, in commitCollapse
  c.pending_valid = true;
  return true;
}

/// Applies the re-assignment acceptCollapse left pending, once the collapse is done (`kept`: the
/// vertex that remains).
void commitCollapse(Context& c, Traits::vertex_descriptor kept) {
  ++c.stats.collapses;
  if (!c.pending_valid) return;  // zero-length edge collapses: assignments stay
  for (const auto& [w, sum] : c.pending_normals) c.vnsum[w == UINT32_MAX ? kept.idx() : w] = sum;
  for (const auto& s : c.star) c.face_samples[s.face.idx()].clear();
  for (const auto f : c.removed) c.face_samples[f.idx()].clear();
  for (const auto& p : c.pending) {
    const auto f = c.star[p.star].face;
    c.face_samples[f.idx()].push_back(p.sample);
    c.sample_face[p.sample] = uint32_t(f.idx());
    c.sample_cos[p.sample] = p.cos;
    c.sample_height[p.sample] = p.height;
    c.sample_below[p.sample] = p.below;
  }
  c.pending_valid = false;
  if (c.progress && c.stats.collapses - c.last_progress >= c.progress_every) {
    c.last_progress = c.stats.collapses;
    std::fprintf(stderr, "  simplify: %zu collapses\n", c.stats.collapses);
  }
}

/// CGAL's filter: the veto on the placement CGAL computed.
class VetoFilter {
 public:
  explicit VetoFilter(Context* c) : c_(c) {}

  template <class Profile>
  boost::optional<typename Profile::Point> operator()(
      const Profile& profile, boost::optional<typename Profile::Point> op) const {
    c_->pending_valid = false;
    if (!op) return op;
    if (!acceptCollapse(*c_, profile.surface_mesh(), profile.v0(), profile.v1(), toDvec3(*op)))
      return boost::none;
    return op;
  }

 private:
  Context* c_;
};

/// The edges the simplification may not collapse, as a property map (one flag per edge index).
struct ProtectedEdges {
  using key_type = Traits::edge_descriptor;
  using value_type = bool;
  using reference = bool;
  using category = boost::readable_property_map_tag;
  const std::vector<uint8_t>* flags;
  friend bool get(const ProtectedEdges& p, key_type e) { return (*p.flags)[e.idx()] != 0; }
};

class Visitor : public SMS::Edge_collapse_visitor_base<Mesh> {
 public:
  explicit Visitor(Context* c) : c_(c) {}
  void OnCollapsed(const Profile&, const vertex_descriptor& kept) { commitCollapse(*c_, kept); }

 private:
  Context* c_;
};

/// The veto as an OpenMesh Decimater module (binary: legal or illegal). OpenMesh collapses
/// halfedges (v0 into v1, which keeps its position), so the placement is v1's point.
template <class MeshT>
class VetoModule : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(VetoModule, MeshT, WindwornVeto);
  explicit VetoModule(MeshT& mesh) : Base(mesh, true) {}
  void bind(Context* c, const std::vector<uint8_t>* protected_flags) {
    c_ = c;
    protected_ = protected_flags;
  }
  float collapse_priority(const CollapseInfo& ci) override {
    for (const auto e : Base::mesh().ve_range(ci.v0))  // v0 goes: its edges move
      if ((*protected_)[size_t(e.idx())]) return Base::ILLEGAL_COLLAPSE;
    return acceptCollapse(*c_, Base::mesh(), ci.v0, ci.v1, toDvec3(ci.p1)) ? Base::LEGAL_COLLAPSE
                                                                           : Base::ILLEGAL_COLLAPSE;
  }
  // The multiple-choice decimater evaluates several candidates before it collapses the best:
  // the chosen one is evaluated again so that the pending re-assignment is its own.
  void preprocess_collapse(const CollapseInfo& ci) override {
    if (!acceptCollapse(*c_, Base::mesh(), ci.v0, ci.v1, toDvec3(ci.p1))) c_->pending_valid = false;
  }
  void postprocess_collapse(const CollapseInfo& ci) override { commitCollapse(*c_, ci.v1); }

 private:
  Context* c_ = nullptr;
  const std::vector<uint8_t>* protected_ = nullptr;
};

/// OpenMesh's multiple-choice Decimater (quadric cost, the veto module): each collapse is the
/// cheapest legal one of `kSamples` random halfedges, checked at the time it is made (the
/// heap-based DecimaterT caches priorities that the veto, whose answer depends on the samples'
/// current faces two rings away, would leave stale). rand() is seeded for reproducible bases.
void decimate(Mesh& m, Context& c, const std::vector<uint8_t>& protected_flags,
              size_t target_faces) {
  constexpr size_t kSamples = 16;
  OpenMesh::Decimater::McDecimaterT<Mesh> decimater(m);
  typename OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
  typename VetoModule<Mesh>::Handle veto;
  decimater.add(quadric);
  decimater.add(veto);
  decimater.module(quadric).unset_max_err();
  decimater.module(veto).bind(&c, &protected_flags);
  decimater.set_samples(kSamples);
  if (!decimater.initialize()) throw Error("OpenMesh Decimater: modules not initialized");
  std::srand(1);
  decimater.decimate_to_faces(0, target_faces);
}

}  // namespace

TriMesh simplifyShell(const TriMesh& original, const TriMesh& shell, const SimplifyOptions& options,
                      SimplifyStats* stats) {
  Context c;
  c.options = &options;
  c.cos_min = std::cos(options.max_normal_angle * kPi / 180.0);
  c.cos_flip = std::cos(80.0 * kPi / 180.0);
  c.touch = 1e-9 * boundingBox(original).diagonal();
  c.sin_graze = std::sin(3.0 * kPi / 180.0);
  {
    const detail::EdgeCounts ec = detail::countEdges(detail::edgeUses(original));
    c.closed_input = ec.boundary == 0 && ec.non_manifold == 0;
  }
  {
    c.vnsum.assign(shell.positions.size(), glm::dvec3{0, 0, 0});
    for (const auto& f : shell.faces) {
      const glm::dvec3 p[3] = {toDvec3(shell.positions[f[0]]), toDvec3(shell.positions[f[1]]),
                               toDvec3(shell.positions[f[2]])};
      for (int k = 0; k < 3; ++k)
        c.vnsum[f[size_t(k)]] = c.vnsum[f[size_t(k)]] + cornerNormal(p, k);
    }
  }
  c.samples = inputSamples(original);
  c.original_triangles = trianglesOf(original);
  c.original_tree.insert(c.original_triangles.begin(), c.original_triangles.end());
  c.original_tree.build();

  Mesh m;
  if (!detail::toHalfedgeMesh(shell, m)) throw Error("outer shell is not a 2-manifold mesh");

  // Initial assignment: each sample to its closest shell face.
  {
    const TriangleVector shell_tris = trianglesOf(shell);
    TriangleTree tree(shell_tris.begin(), shell_tris.end());
    tree.accelerate_distance_queries();
    const size_t ns = c.samples.size();
    c.sample_face.resize(ns);
    c.sample_cos.resize(ns);
    c.sample_height.resize(ns);
    c.sample_below.resize(ns);
    parallelFor(ns, [&](size_t i) {
      const Sample& s = c.samples[i];
      const auto hit = tree.closest_point_and_primitive(toPoint(s.p));
      const size_t f = size_t(hit.second - shell_tris.begin());
      const auto& tf = shell.faces[f];
      const glm::dvec3 n = normalizeOrZero(detail::faceCross(shell, f));
      const glm::dvec3 d = s.p - toDvec3(hit.first);
      double cs = glm::dot(s.n, n);
      if (s.two_sided) cs = std::abs(cs);
      (void)tf;
      c.sample_face[i] = uint32_t(f);
      c.sample_cos[i] = float(cs);
      c.sample_height[i] = float(glm::length(d));
      c.sample_below[i] = glm::dot(d, n) < 0;
    });
    c.face_samples.assign(shell.faces.size(), {});
    for (uint32_t i = 0; i < ns; ++i) c.face_samples[c.sample_face[i]].push_back(i);
  }

  // Protected edges: an end within protect_radius of a protect point (hash grid of the points).
  std::vector<uint8_t> protected_flags(m.n_edges(), 0);
  if (!options.protect.empty() && options.protect_radius > 0) {
    const double cell = options.protect_radius;
    auto key = [&](const glm::dvec3& p, int dx, int dy, int dz) {
      const int64_t x = int64_t(std::floor(p[0] / cell)) + dx;
      const int64_t y = int64_t(std::floor(p[1] / cell)) + dy;
      const int64_t z = int64_t(std::floor(p[2] / cell)) + dz;
      return (uint64_t(x & 0x1fffff) << 42) | (uint64_t(y & 0x1fffff) << 21) |
             uint64_t(z & 0x1fffff);
    };
    std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
    for (uint32_t i = 0; i < options.protect.size(); ++i)
      grid[key(toDvec3(options.protect[i]), 0, 0, 0)].push_back(i);
    for (const auto v : m.vertices()) {
      const glm::dvec3 p = toDvec3(m.point(v));
      bool near = false;
      for (int dz = -1; dz <= 1 && !near; ++dz)
        for (int dy = -1; dy <= 1 && !near; ++dy)
          for (int dx = -1; dx <= 1 && !near; ++dx) {
            const auto it = grid.find(key(p, dx, dy, dz));
            if (it == grid.end()) continue;
            for (const uint32_t i : it->second)
              if (glm::length(toDvec3(options.protect[i]) - p) <= options.protect_radius) {
                near = true;
                break;
              }
          }
      if (!near) continue;
      for (const auto h : CGAL::halfedges_around_target(halfedge(v, m), m))
        protected_flags[edge(h, m).idx()] = 1;
    }
  }

  const size_t edges_now = m.n_edges();
  const size_t target_edges = options.target_faces * 3 / 2;
  c.progress = false;
  c.progress_every = std::max<size_t>(1, edges_now / 10);
  if (target_edges < edges_now && options.method == Simplifier::Decimater) {
    decimate(m, c, protected_flags, options.target_faces);
  } else if (target_edges < edges_now) {
    SMS::GarlandHeckbert_plane_policies<Mesh, Kernel> gh(m);
    SMS::Count_stop_predicate<Mesh> stop(target_edges);
    SMS::edge_collapse(m, stop,
                       CGAL::parameters::get_cost(gh.get_cost())
                           .get_placement(gh.get_placement())
                           .filter(VetoFilter(&c))
                           .visitor(Visitor(&c))
                           .edge_is_constrained_map(ProtectedEdges{&protected_flags}));
  }
  m.garbage_collection();
  TriMesh base = detail::fromHalfedgeMesh(m);
  if (stats) *stats = c.stats;
  return base;
}

namespace {

/// Half the thickness of `original` under each vertex of `base`: half the distance from the
/// first crossing of the ray p - t n (n the angle-weighted normal) with the original to the
/// next one, where the ray leaves the solid. 0 where there is no second crossing (an open sheet,
/// a ray that misses): no smoothing there.
std::vector<double> vertexReach(const TriangleTree& original_tree, const TriMesh& base,
                                const std::vector<glm::dvec3>& normals) {
  std::vector<double> reach(base.positions.size(), 0.0);
  using Hit = std::optional<TriangleTree::Intersection_and_primitive_id<Kernel::Ray_3>::Type>;
  parallelFor(base.positions.size(), [&](size_t v) {
    const glm::dvec3 p = toDvec3(base.positions[v]), n = normals[v];
    if (glm::length(n) == 0) return;
    const Kernel::Ray_3 ray(toPoint(p), Kernel::Vector_3(-n[0], -n[1], -n[2]));
    std::vector<Hit> hits;
    original_tree.all_intersections(ray, std::back_inserter(hits));
    std::vector<double> t;
    t.reserve(hits.size());
    for (const Hit& h : hits)
      if (h)
        if (const Point* q = boost::get<Point>(&h->first))
          t.push_back(glm::dot(toDvec3(*q) - p, -n));
    std::sort(t.begin(), t.end());
    // Crossings closer together than a millionth of the first distance are one (a shared edge).
    const double eps = 1e-6 * std::max(std::abs(t.empty() ? 0.0 : t.front()), 1e-12);
    for (size_t i = 1; i < t.size(); ++i)
      if (t[i] - t[0] > eps) {
        reach[v] = 0.5 * (t[i] - t[0]);
        break;
      }
  });
  return reach;
}

std::vector<glm::dvec3> directionsOver(const TriangleTree& original_tree, const TriMesh& base,
                                       double direction_length) {
  if (!(direction_length > 0)) return detail::bakeDirections(base, 0);
  const std::vector<double> reach =
      vertexReach(original_tree, base, detail::bakeDirections(base, 0));
  return detail::bakeDirections(base, direction_length, &reach);
}

/// The same, building the input's tree only when the smoothing needs it.
std::vector<glm::dvec3> directionsOf(const TriMesh& original, const TriMesh& base,
                                     double direction_length) {
  if (!(direction_length > 0)) return detail::bakeDirections(base, 0);
  const TriangleVector tris = trianglesOf(original);
  TriangleTree tree(tris.begin(), tris.end());
  tree.build();
  return directionsOver(tree, base, direction_length);
}

}  // namespace

std::vector<std::array<double, 3>> vertexNormals(const TriMesh& original, const TriMesh& base,
                                                 double direction_length) {
  const std::vector<glm::dvec3> n = directionsOf(original, base, direction_length);
  std::vector<std::array<double, 3>> out;
  out.reserve(n.size());
  for (const glm::dvec3& v : n) out.push_back(toArray(v));
  return out;
}

size_t countHeightfieldViolations(const TriMesh& original, const TriMesh& base, double max_angle,
                                  double direction_length) {
  const std::vector<Sample> samples = inputSamples(original);
  const std::vector<glm::dvec3> normals = directionsOf(original, base, direction_length);
  const TriangleVector tris = trianglesOf(base);
  TriangleTree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();
  const double cos_max = std::cos(max_angle * kPi / 180.0);
  std::atomic<size_t> bad{0};
  parallelFor(samples.size(), [&](size_t i) {
    const Sample& s = samples[i];
    const auto hit = tree.closest_point_and_primitive(toPoint(s.p));
    const size_t f = size_t(hit.second - tris.begin());
    const auto& t = base.faces[f];
    const auto w = barycentric(toDvec3(hit.first), toDvec3(base.positions[t[0]]),
                               toDvec3(base.positions[t[1]]), toDvec3(base.positions[t[2]]));
    glm::dvec3 n{0, 0, 0};
    for (int k = 0; k < 3; ++k) n = n + (w[size_t(k)] * normals[t[size_t(k)]]);
    n = normalizeOrZero(n);
    double cs = glm::dot(n, s.n);
    if (s.two_sided) cs = std::abs(cs);
    if (cs < cos_max) ++bad;
  });
  return bad;
}

double maxDistanceToMesh(const std::vector<std::array<double, 3>>& points, const TriMesh& mesh) {
  const TriangleVector tris = trianglesOf(mesh);
  TriangleTree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();
  std::vector<double> d(points.size(), 0.0);
  parallelFor(points.size(),
              [&](size_t i) { d[i] = std::sqrt(tree.squared_distance(toPoint(points[i]))); });
  return d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
}

RayCheck castBaseRays(const TriMesh& original, const TriMesh& base, double max_depth,
                      double grazing_angle, int steps, bool collect, double direction_length) {
  const detail::OpenParts parts = detail::openParts(original);
  const bool closed = !parts.any;
  // Rim faces (with a vertex on a boundary or non-manifold edge): the shell wraps around the
  // rim, so rays passing it at any angle are inherent there, not a defect of the base.
  std::vector<uint8_t> rim_face(original.faces.size(), 0);
  for (size_t f = 0; f < original.faces.size(); ++f)
    for (uint32_t v : original.faces[f]) rim_face[f] |= parts.rim[v];
  // Faces turned over against their surroundings are seen from behind (as in the bake).
  const std::vector<uint8_t> turned = detail::turnedOverFaces(original);
  const TriangleVector tris = trianglesOf(original);
  TriangleTree tree(tris.begin(), tris.end());
  tree.build();
  const std::vector<glm::dvec3> normals = directionsOver(tree, base, direction_length);
  const double sin_grazing = std::sin(grazing_angle * kPi / 180.0);
  // Faces with a ray this close to grazing are cast again at 4x the density: violations are
  // rare events in thin bands (convex sharp edges), easy to step over.
  const double sin_suspect = std::sin(std::max(15.0, 4 * grazing_angle) * kPi / 180.0);
  struct FaceResult {
    uint32_t rays = 0, misses = 0, back = 0, grazing = 0, deep = 0;
    bool suspect = false;
    std::vector<glm::dvec3> bad;
  };
  std::vector<FaceResult> result(base.faces.size());
  // The whole barycentric grid of `s` steps, edges and corners included (where sharp features
  // graze), so points on shared edges are cast once per face.
  auto castFace = [&](size_t f, int s, FaceResult& r) {
    const auto& t = base.faces[f];
    for (int i = 0; i <= s; ++i)
      for (int j = 0; i + j <= s; ++j) {
        const double w[3] = {double(s - i - j) / s, double(i) / s, double(j) / s};
        glm::dvec3 p{0, 0, 0}, n{0, 0, 0};
        for (int k = 0; k < 3; ++k) {
          p = p + (w[k] * toDvec3(base.positions[t[size_t(k)]]));
          n = n + (w[k] * normals[t[size_t(k)]]);
        }
        n = normalizeOrZero(n);
        ++r.rays;
        const Kernel::Ray_3 ray(toPoint(p), Kernel::Vector_3(-n[0], -n[1], -n[2]));
        const auto hit = tree.first_intersection(ray);
        auto violation = [&] {
          if (collect) r.bad.push_back(p);
        };
        if (!hit) {
          ++r.misses;
          if (closed) violation();
          continue;
        }
        const Point* q = boost::get<Point>(&hit->first);
        if (!q) {  // a segment: the ray runs inside a face's plane
          ++r.grazing;
          violation();
          continue;
        }
        const Triangle& tri = *hit->second;
        const glm::dvec3 a = toDvec3(tri[0]), b = toDvec3(tri[1]), c = toDvec3(tri[2]);
        const glm::dvec3 fn = normalizeOrZero(glm::cross(b - a, c - a));
        const double cs = glm::dot(fn, n);
        const bool rim = rim_face[size_t(hit->second - tris.begin())] != 0;
        if (std::abs(cs) < sin_suspect && !rim) r.suspect = true;
        if (std::abs(cs) < sin_grazing) {
          ++r.grazing;
          if (!rim) violation();
        } else if (cs < 0 && !turned[size_t(hit->second - tris.begin())]) {
          ++r.back;
          if (closed) violation();
        }
        if (max_depth > 0 && glm::length(toDvec3(*q) - p) > max_depth) ++r.deep;
      }
  };
  const int s = std::max(1, steps);
  parallelFor(
      base.faces.size(), [&](size_t f) { castFace(f, s, result[f]); }, 16);
  parallelFor(
      base.faces.size(),
      [&](size_t f) {
        if (!result[f].suspect) return;
        FaceResult fine;
        castFace(f, 4 * s, fine);
        FaceResult& r = result[f];
        r.rays += fine.rays;
        r.misses += fine.misses;
        r.back += fine.back;
        r.grazing += fine.grazing;
        r.deep += fine.deep;
        r.bad.insert(r.bad.end(), fine.bad.begin(), fine.bad.end());
      },
      4);
  RayCheck out;
  for (const FaceResult& r : result) {
    out.rays += r.rays;
    out.misses += r.misses;
    out.back_faces += r.back;
    out.grazing += r.grazing;
    out.deep += r.deep;
    for (const glm::dvec3& b : r.bad) out.violating_origins.push_back(toArray(b));
  }
  return out;
}

}  // namespace windworn
