// buildBase (mesh_preprocess.h): the shell and base stages of the mesh pipeline. The outer shell
// (re-wrapped finer when the bake would see bridged gaps), the outward orientation of the input,
// the constrained simplification to the base and its validation, with stricter retries.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "mesh/mesh_topology.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Fraction of bake rays from a shell of a closed input that cross a gap the shell bridged.
double gapFraction(const RayCheck& r) {
  return r.rays ? double(r.misses + r.back_faces + r.deep) / double(r.rays) : 0.0;
}

constexpr double kGapFractionLimit = 1e-3;

/// Barycentric grid steps per face edge so that `faces` faces cast about `rays` rays.
int raySteps(size_t faces, size_t rays) {
  const double per_face = double(rays) / double(std::max<size_t>(1, faces));
  return std::clamp(int(std::lround(std::sqrt(2.0 * per_face))) - 1, 2, 32);
}

/// Points and a radius: is a point near any of them (uniform hash grid).
class PointGrid {
 public:
  PointGrid(const std::vector<std::array<double, 3>>& points, double radius)
      : points_(points), r_(radius) {
    if (r_ <= 0) return;
    for (uint32_t i = 0; i < points_.size(); ++i) cells_[key(points_[i], 0, 0, 0)].push_back(i);
  }
  bool near(const std::array<double, 3>& p) const {
    if (r_ <= 0 || points_.empty()) return false;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(key(p, dx, dy, dz));
          if (it == cells_.end()) continue;
          for (const uint32_t i : it->second)
            if (glm::length(toDvec3(points_[i]) - toDvec3(p)) <= r_) return true;
        }
    return false;
  }

 private:
  uint64_t key(const std::array<double, 3>& p, int dx, int dy, int dz) const {
    const int64_t x = int64_t(std::floor(p[0] / r_)) + dx;
    const int64_t y = int64_t(std::floor(p[1] / r_)) + dy;
    const int64_t z = int64_t(std::floor(p[2] / r_)) + dz;
    return (uint64_t(x & 0x1fffff) << 42) | (uint64_t(y & 0x1fffff) << 21) | uint64_t(z & 0x1fffff);
  }
  const std::vector<std::array<double, 3>>& points_;
  double r_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

}  // namespace

BaseResult buildBase(TriMesh& original, const MeshPreprocessOptions& options,
                     const std::string& src, PreprocessReport* report) {
  BaseResult res;
  const double diag = boundingBox(original).diagonal();
  const double outer = options.outer_rel * diag;
  const double dir_length = options.direction_smoothing_rel * diag;

  // Outer shell; finer when the bake rays of the shell cross bridged gaps. Only for closed
  // inputs: on open ones most such rays pass a rim (the shell wraps both sides of the sheet),
  // which no finer wrap changes.
  const detail::EdgeCounts edges = detail::countEdges(detail::edgeUses(original));
  const bool closed = edges.boundary == 0 && edges.non_manifold == 0;
  auto t0 = Clock::now();
  double alpha = options.alpha_rel * diag, offset = options.offset_rel * diag;
  double best_gap = 2;
  for (int wrap = 0; wrap <= options.shell_retries; ++wrap) {
    TriMesh shell = outerShell(original, alpha, offset);
    RayCheck rays = castBaseRays(original, shell, outer, 2.0, raySteps(shell.faces.size(), 300000),
                                 true, dir_length);
    const double gap = gapFraction(rays);
    if (options.progress)
      std::fprintf(stderr,
                   "windworn:   shell alpha %.4g offset %.4g: %zu faces, %.3f%% of bake rays "
                   "cross bridged gaps\n",
                   alpha / diag, offset / diag, shell.faces.size(), 100 * gap);
    if (gap < best_gap) {
      best_gap = gap;
      res.shell = std::move(shell);
      res.shell_rays = std::move(rays);
      res.alpha = alpha;
      res.offset = offset;
    }
    if (gap <= kGapFractionLimit || !closed) break;
    alpha *= 0.5;
    offset = std::max(0.5 * offset, 0.0002 * diag);
  }
  const size_t flipped = orientTowardShell(original, res.shell);
  res.shell_heightfield_violations =
      countHeightfieldViolations(original, res.shell, 88.0, dir_length);
  res.seconds.emplace_back("shell", secondsSince(t0));
  if (report) {
    report->shell_faces = res.shell.faces.size();
    report->flipped_faces += flipped;
  }

  // Simplify and validate. A base passes when it is a valid closed shell of the input, has no
  // more height-field samples over 88 degrees than the shell (those are gaps narrower than the
  // wrap can enter), and its bake rays violate nowhere the shell's do not. Retries: around
  // violating rays the shell's edges are protected from collapsing; for height-field samples,
  // more faces and a tighter angle.
  const PointGrid intrinsic(res.shell_rays.violating_origins, 2.0 * res.alpha);
  SimplifyOptions so;
  so.target_faces = size_t(options.base_faces);
  so.outer_bound = outer;
  so.max_normal_angle = options.heightfield_angle;
  so.method = options.simplifier == "decimater" ? Simplifier::Decimater : Simplifier::Cgal;
  so.threads = options.threads;
  double simplify_seconds = 0, validate_seconds = 0;
  bool have = false;
  size_t best_score = SIZE_MAX;
  std::string last_problem;
  for (int attempt = 0; attempt <= options.retries; ++attempt) {
    t0 = Clock::now();
    SimplifyStats stats;
    TriMesh base = simplifyShell(original, res.shell, so, &stats);
    const auto t1 = Clock::now();
    simplify_seconds += std::chrono::duration<double>(t1 - t0).count();
    const ClosedMeshCheck check = checkClosedMesh(base, original);
    size_t hf = 0, ray_bad = 0;
    RayCheck rays;
    std::vector<std::array<double, 3>> new_bad;
    if (check.ok()) {
      hf = countHeightfieldViolations(original, base, 88.0, dir_length);
      rays = castBaseRays(original, base, outer, 2.0, raySteps(base.faces.size(), 400000), true,
                          dir_length);
      for (const auto& p : rays.violating_origins)
        if (!intrinsic.near(p)) new_bad.push_back(p);
      ray_bad = new_bad.size();
    }
    validate_seconds += secondsSince(t1);
    ++res.attempts;
    const size_t hf_excess =
        hf > res.shell_heightfield_violations ? hf - res.shell_heightfield_violations : 0;
    if (options.progress)
      std::fprintf(stderr,
                   "windworn:   base attempt %d: %zu faces, %s, %zu height-field samples "
                   "(shell %zu), %zu violating bake rays of %zu (shell-intrinsic %zu)\n",
                   attempt + 1, base.faces.size(), check.ok() ? "valid" : check.problem().c_str(),
                   hf, res.shell_heightfield_violations, ray_bad, rays.rays,
                   rays.violating_origins.size() - ray_bad);
    if (!check.ok()) {
      last_problem = check.problem();
      so.target_faces = size_t(double(so.target_faces) * 1.6);
      continue;
    }
    const size_t score = 1000 * hf_excess + ray_bad;
    if (!have || score < best_score) {
      best_score = score;
      res.base = std::move(base);
      res.check = check;
      res.heightfield_violations = hf;
      res.stats = stats;
      res.rays = rays;
      res.ray_violations = ray_bad;
      have = true;
    }
    if (score == 0) break;
    if (hf_excess > 0) {
      so.target_faces = size_t(double(so.target_faces) * 1.6);
      so.max_normal_angle = std::max(30.0, so.max_normal_angle - 10.0);
    }
    if (ray_bad > 0) {
      double edge = 0;
      for (const auto& f : res.base.faces)
        for (int k = 0; k < 3; ++k)
          edge += glm::length(toDvec3(res.base.positions[f[size_t(k)]]) -
                              toDvec3(res.base.positions[f[size_t((k + 1) % 3)]]));
      edge /= double(3 * std::max<size_t>(1, res.base.faces.size()));
      // Each retry widens the protected balls: a violation that survives one is caused by a
      // collapse farther from its ray than the last radius.
      so.protect.insert(so.protect.end(), new_bad.begin(), new_bad.end());
      so.protect_radius = std::max(1.5 * edge, 2.0 * so.protect_radius);
    }
  }
  if (!have) {
    // The shell itself is a base by construction (alpha_wrap_3's guarantees); check it.
    t0 = Clock::now();
    const ClosedMeshCheck sc = checkClosedMesh(res.shell, original);
    validate_seconds += secondsSince(t0);
    if (!sc.ok())
      throw InputError(src, fmt::format("no valid base mesh: the simplified bases were {} and "
                                        "the outer shell is {} (try a smaller --alpha or "
                                        "--offset)",
                                        last_problem, sc.problem()));
    res.base = res.shell;
    res.check = sc;
    res.heightfield_violations = res.shell_heightfield_violations;
    res.stats = SimplifyStats{};
    res.rays = res.shell_rays;
    res.used_shell = true;
  }
  res.seconds.emplace_back("simplify", simplify_seconds);
  res.seconds.emplace_back("validate", validate_seconds);
  if (report) {
    report->base_attempts = size_t(res.attempts);
    report->base_watertight = res.check.watertight;
    report->base_self_intersects = res.check.self_intersects;
  }
  return res;
}

}  // namespace windworn
