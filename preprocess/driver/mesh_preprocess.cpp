// preprocessMesh: the whole mesh pipeline (docs/design.md §2) from a file to a model bundle. Load
// and clean, fill the holes up to --fill-holes, outer shell (re-wrapped finer when the bake would
// see bridged gaps), outward orientation of the input, constrained simplification to the base and
// its validation (with stricter retries), then the atlas and bake stage (atlas.h), and the
// manifest: input statistics, bbox and scale, every option, per-stage seconds, quality. Then the
// quality bars (docs/design.md §2): a missed bar reruns everything after loading with what it
// points at, within the time budget; the best attempt is kept, and an InputError names what it
// still misses unless accept_quality. Before any of it, the coordinates must fit float32.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "windworn/atlas.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// One run of the pipeline after loading: fill, shell and base, atlas and bake, the bars.
struct Attempt {
  MeshPreprocessOptions options;  // as run
  PreprocessReport report;
  BaseResult base;
  ModelBundle model;
  std::vector<QualityMiss> misses;
  std::vector<std::pair<std::string, double>> seconds;  // fill, shell, simplify, validate
};

Attempt runAttempt(const TriMesh& loaded, const PreprocessReport& loaded_report,
                   const MeshPreprocessOptions& options, const std::string& src) {
  Attempt a;
  a.options = options;
  a.report = loaded_report;
  a.report.seconds.clear();
  PreprocessReport& r = a.report;
  const double diag = loaded_report.diagonal;
  auto stage = [&](const char* name, double seconds, const std::string& detail) {
    a.seconds.emplace_back(name, seconds);
    if (options.progress)
      std::fprintf(stderr, "windworn: %-13s %6.2f s  %s\n", name, seconds, detail.c_str());
  };

  TriMesh original = loaded;
  const auto t0 = Clock::now();
  r.holes = fillHoles(original, options.fill_holes_rel * diag);
  const HoleFillStats& fill = r.holes;
  if (fill.holes > 0 || fill.non_manifold)
    stage("fill", secondsSince(t0),
          fill.non_manifold
              ? std::string("non-manifold input: holes left open")
              : fmt::format("{} of {} boundary loops filled ({} faces, {:.2f}% of the input's "
                            "area{}), {} larger than {} of the diagonal left open{}",
                            fill.filled, fill.holes, fill.faces_added, 100 * fill.area_fraction,
                            fill.unfaired ? fmt::format(", {} unfaired", fill.unfaired) : "",
                            fill.open, options.fill_holes_rel,
                            fill.failed ? fmt::format(", {} failed", fill.failed) : ""));

  a.base = buildBase(original, options, src, &r);
  const BaseResult& b = a.base;
  for (const auto& [name, s] : b.seconds) {
    std::string detail;
    if (name == "shell")
      detail = fmt::format("alpha_wrap_3: {} faces (alpha {:.4g}, offset {:.4g} of the diagonal)",
                           b.shell.faces.size(), b.alpha / diag, b.offset / diag);
    else if (name == "simplify")
      detail = fmt::format("{} base faces, {} collapses, {} attempt{}", b.base.faces.size(),
                           b.stats.collapses, b.attempts, b.attempts == 1 ? "" : "s");
    else
      detail = fmt::format(
          "watertight, no self-intersection, encloses the input, {} "
          "height-field samples over 88 degrees",
          b.heightfield_violations);
    stage(name.c_str(), s, detail);
  }

  AtlasOptions ao;
  ao.source = src;
  ao.resolution = options.resolution;
  ao.gutter = options.gutter;
  ao.threads = options.threads;
  ao.progress = options.progress;
  ao.base_directions = vertexNormals(
      original, b.base, options.direction_smoothing_rel * boundingBox(original).diagonal());
  a.model = buildDisplacedModel(original, b.base, ao, &r);
  a.misses = qualityMisses(r, options);
  return a;
}

/// How far an attempt is from the bars: 0 when it meets them, else the sum of the relative
/// excesses (a missing base counts as a large miss).
double missScore(const std::vector<QualityMiss>& misses) {
  double score = 0;
  for (const QualityMiss& m : misses) {
    if (m.bar == "hausdorff_rel")
      score += m.value / m.limit - 1.0;
    else if (m.bar == "ray_hit_fraction")
      score += (m.limit - m.value) / std::max(1e-6, 1.0 - m.limit);
    else if (m.bar == "heightfield_violations")
      score += (m.value - m.limit) / (m.limit + 1.0);
    else
      score += 1e6;
  }
  return score;
}

std::string describeMisses(const std::vector<QualityMiss>& misses) {
  std::string s;
  for (const QualityMiss& m : misses) s += (s.empty() ? "" : ", ") + m.describe();
  return s;
}

bool missed(const std::vector<QualityMiss>& misses, const char* bar) {
  return std::any_of(misses.begin(), misses.end(),
                     [&](const QualityMiss& m) { return m.bar == bar; });
}

/// The atlas's texel spacing over the bbox diagonal: the texel quads of the displaced surface cut
/// sharp corners by up to about that much.
double texelSpacingRel(const Attempt& a) {
  const double density =
      a.model.manifest.value("quality", nlohmann::json::object()).value("texel_density", 0.0);
  return density > 0 ? 1.0 / (density * a.report.diagonal) : 0.0;
}

/// True when a finer wrap did not lower a missed Hausdorff distance: the last finer wrap lowered
/// it by less than 10% (it is to parts no ray from outside sees, inner surfaces of
/// self-intersecting input and cavities, or the atlas's texels cut sharp corners by it).
bool finerWrapUseless(const nlohmann::json& history) {
  const nlohmann::json* prev = nullptr;
  const nlohmann::json* cur = nullptr;
  for (const nlohmann::json& h : history)
    if (h.contains("hausdorff_rel")) {
      prev = cur;
      cur = &h;
    }
  return prev && (*cur)["alpha_rel"].get<double>() < (*prev)["alpha_rel"].get<double>() &&
         (*cur)["hausdorff_rel"].get<double>() >= 0.9 * (*prev)["hausdorff_rel"].get<double>();
}

/// The settings of the next attempt from what the missed bars point at: hausdorff (parts the
/// wrap bridged) and no base at all -> a finer wrap (half alpha and offset; not when it cannot
/// help, finerWrapUseless); height-field violations -> twice the base faces and a 15 degrees
/// tighter height-field angle, and from the second such retry on (or when the shell itself has
/// violations) a finer wrap too; hit fraction -> a finer wrap, and larger hole fills while holes
/// are left open. False when nothing is left to change.
bool retrySettings(const std::vector<QualityMiss>& misses, const Attempt* last,
                   const nlohmann::json& history, MeshPreprocessOptions& o,
                   const MeshPreprocessOptions& given, std::string& change) {
  bool finer =
      missed(misses, "base") || (missed(misses, "hausdorff_rel") && !finerWrapUseless(history));
  bool faces = false, fill = false;
  if (missed(misses, "heightfield_violations")) {
    faces = o.base_faces < 500000;
    if (o.base_faces > given.base_faces || !faces ||
        (last && (last->base.used_shell || last->base.shell_heightfield_violations > 0)))
      finer = true;
  }
  if (missed(misses, "ray_hit_fraction")) {
    // Rays miss through holes left open and through gaps the wrap bridged (between parts
    // that nearly touch): both at once, as a retry costs as much as the first attempt or more.
    fill = last && last->report.holes.open > 0 && o.fill_holes_rel < 2.0;
    finer = true;
  }
  std::vector<std::string> what;
  if (finer && o.alpha_rel > 0.002) {
    o.alpha_rel = std::max(0.002, 0.5 * o.alpha_rel);
    o.offset_rel = std::max(0.0002, 0.5 * o.offset_rel);
    what.push_back(fmt::format("alpha {:.4g}, offset {:.4g}", o.alpha_rel, o.offset_rel));
  }
  if (faces) {
    o.base_faces = std::min(500000, 2 * o.base_faces);
    o.heightfield_angle = std::max(30.0, o.heightfield_angle - 15.0);
    what.push_back(
        fmt::format("{} base faces, height-field angle {}", o.base_faces, o.heightfield_angle));
  }
  if (fill) {
    o.fill_holes_rel = std::min(2.0, std::max(0.5, 4.0 * o.fill_holes_rel));
    what.push_back(fmt::format("fill holes up to {} of the diagonal", o.fill_holes_rel));
  }
  for (const std::string& w : what) change += (change.empty() ? "" : ", ") + w;
  return !what.empty();
}

/// True when the missed Hausdorff distance of `last` is to parts of the input the displaced
/// surface cannot reach: above the texel spacing, and a finer wrap lowered it by less than 10%.
bool hiddenParts(const std::vector<QualityMiss>& misses, const Attempt& last,
                 const nlohmann::json& history) {
  return missed(misses, "hausdorff_rel") && last.report.hausdorff_rel > texelSpacingRel(last) &&
         finerWrapUseless(history);
}

/// Why a finer wrap cannot meet the Hausdorff bar (hiddenParts), with the distances it gave.
std::string hiddenPartsReason(const nlohmann::json& history) {
  std::string trail;
  for (const nlohmann::json& h : history)
    if (h.contains("hausdorff_rel"))
      trail += fmt::format("{}{:.3g} at alpha {:.4g}", trail.empty() ? "" : ", ",
                           h["hausdorff_rel"].get<double>(), h["alpha_rel"].get<double>());
  return fmt::format(
      "; a finer wrap lowered hausdorff_rel by less than 10% ({}): the distance is to parts of the "
      "input no ray from outside reaches (cavities, pits, inner surfaces), which a displacement "
      "map over the base cannot hold",
      trail);
}

/// What the user can try for the bars an attempt missed, with the settings last tried (nothing
/// for a Hausdorff distance to hidden parts).
std::string suggestion(const std::vector<QualityMiss>& misses, const Attempt& last,
                       const MeshPreprocessOptions& o, bool hidden) {
  std::vector<std::string> s;
  const double texel = texelSpacingRel(last);
  if (missed(misses, "hausdorff_rel") && last.report.hausdorff_rel <= texel)
    s.push_back(fmt::format("a larger --resolution (a texel spans {:.2g} of the diagonal)", texel));
  else if ((missed(misses, "hausdorff_rel") && !hidden) || missed(misses, "base"))
    s.push_back(fmt::format("a smaller --alpha (tried down to {:.4g})", o.alpha_rel));
  if (missed(misses, "heightfield_violations"))
    s.push_back(fmt::format("more --base-faces (tried up to {})", o.base_faces));
  if (missed(misses, "ray_hit_fraction"))
    s.push_back(fmt::format("a larger --fill-holes (tried up to {:.4g})", o.fill_holes_rel));
  if (!hidden &&
      (s.empty() || !missed(misses, "hausdorff_rel") || last.report.hausdorff_rel > texel))
    s.push_back("a larger --resolution");
  std::string out;
  for (const std::string& w : s) out += w + ", ";
  return out;
}

}  // namespace

std::string QualityMiss::describe() const {
  if (bar == "hausdorff_rel")
    return fmt::format("hausdorff_rel {:.3g} > {} ({:.1f}x the bar)", value, limit, value / limit);
  if (bar == "ray_hit_fraction")
    return fmt::format("ray_hit_fraction {:.4f} < {} ({:.2g}% of the texels short)", value, limit,
                       100 * (limit - value));
  if (bar == "heightfield_violations")
    return fmt::format("heightfield_violations {} > {}", value, limit);
  return "no valid base mesh";
}

std::vector<QualityMiss> qualityMisses(const PreprocessReport& r, const MeshPreprocessOptions& o) {
  std::vector<QualityMiss> m;
  if (!(r.hausdorff_rel <= o.max_hausdorff))
    m.push_back({"hausdorff_rel", r.hausdorff_rel, o.max_hausdorff});
  if (!(r.ray_hit_fraction >= o.min_hit_fraction))
    m.push_back({"ray_hit_fraction", r.ray_hit_fraction, o.min_hit_fraction});
  if (r.heightfield_violations > size_t(o.max_violations))
    m.push_back(
        {"heightfield_violations", double(r.heightfield_violations), double(o.max_violations)});
  if (!r.base_watertight || r.base_self_intersects) m.push_back({"base", 1, 0});
  return m;
}

void checkFloatRange(const Bbox& bb, const std::string& src) {
  double reach = 0;
  for (int k = 0; k < 3; ++k)
    reach = std::max({reach, std::abs(bb.min[size_t(k)]), std::abs(bb.max[size_t(k)])});
  const double diag = bb.diagonal();
  if (!(reach <= 1e18) || !std::isfinite(diag))
    throw InputError(src, fmt::format("coordinates up to {:.3g}: float32 (the bundle's maps) "
                                      "cannot hold the shape beyond 1e18; scale the mesh down",
                                      reach));
  if (!(diag >= 1e-18))
    throw InputError(src, fmt::format("extent (bbox diagonal) {:.3g}: too small for float32 (the "
                                      "bundle's maps) below 1e-18; scale the mesh up",
                                      diag));
  // float32's spacing near `reach` is at most reach * 2^-23.
  const double spacing = reach * 0x1p-23;
  if (spacing > 1e-4 * diag)
    throw InputError(src, fmt::format("coordinates up to {:.3g} for an extent of {:.3g}: float32 "
                                      "(the bundle's maps) is {:.2g} of the diagonal coarse there "
                                      "(at most 1e-4); move the mesh near the origin",
                                      reach, diag, spacing / diag));
}

void validateOptions(const MeshPreprocessOptions& o, const std::string& src) {
  auto range = [&](double v, double lo, double hi, const char* name) {
    if (!(v >= lo && v <= hi))
      throw InputError(src, fmt::format("{} = {} outside [{}, {}]", name, v, lo, hi));
  };
  range(o.resolution, 64, 8192, "resolution");
  range(double(o.base_faces), 200, 500000, "base_faces");
  range(o.alpha_rel, 0.002, 0.2, "alpha");
  range(o.offset_rel, 0.0002, 0.05, "offset");
  range(o.outer_rel, o.offset_rel, 0.2, "outer_bound");
  range(o.heightfield_angle, 30, 88, "heightfield_angle");
  range(o.direction_smoothing_rel, 0, 0.5, "direction_smoothing");
  if (o.simplifier != "cgal" && o.simplifier != "decimater")
    throw InputError(src, fmt::format("simplifier '{}' is not cgal or decimater", o.simplifier));
  range(o.retries, 0, 5, "retries");
  range(o.shell_retries, 0, 3, "shell_retries");
  range(o.fill_holes_rel, 0, 2, "fill_holes");
  range(o.gutter, 2, 64, "gutter");
  range(o.threads, 0, 256, "threads");
  range(o.max_hausdorff, 1e-6, 1, "max_hausdorff");
  range(o.min_hit_fraction, 0, 1, "min_hit_fraction");
  range(o.max_violations, 0, 1e9, "max_violations");
  range(o.quality_budget, 0, 86400, "quality_budget");
  range(o.quality_retries, 0, 8, "quality_retries");
}
ModelBundle preprocessMesh(const std::filesystem::path& file, const MeshPreprocessOptions& options,
                           PreprocessReport* report_out) {
  const std::string src = file.string();
  validateOptions(options, src);
  std::unique_ptr<tbb::global_control> limit;
  if (options.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  size_t(options.threads));
  const auto t_begin = Clock::now();

  auto t0 = Clock::now();
  PreprocessReport loaded_report;
  const TriMesh loaded = loadMesh(file, &loaded_report);
  const Bbox bb = boundingBox(loaded);
  checkFloatRange(bb, src);
  const double diag = bb.diagonal();
  loaded_report.diagonal = diag;
  const double load_seconds = secondsSince(t0);
  if (options.progress)
    std::fprintf(stderr, "windworn: %-13s %6.2f s  %s\n", "load", load_seconds,
                 fmt::format("{} vertices, {} faces ({} merged vertices, {} degenerate, {} "
                             "boundary edges, {} non-manifold edges)",
                             loaded.positions.size(), loaded.faces.size(),
                             loaded_report.merged_vertices, loaded_report.degenerate_faces,
                             loaded_report.boundary_edges, loaded_report.non_manifold_edges)
                     .c_str());

  // Attempts: the options as given, then retries with what the missed bars point at, while
  // the budget allows. The best attempt (all bars met, else the smallest miss) is kept.
  MeshPreprocessOptions tried = options;
  std::optional<Attempt> best, latest;  // latest: the last attempt run, when not the best
  std::optional<InputError> first_error;
  nlohmann::json history = nlohmann::json::array();
  double budget = options.quality_budget;
  for (int attempt = 0; attempt <= options.quality_retries; ++attempt) {
    const auto t_attempt = Clock::now();
    std::optional<Attempt> a;
    try {
      a = runAttempt(loaded, loaded_report, tried, src);
    } catch (const InputError& e) {
      // No valid base with these settings (buildBase): a finer wrap may still give one.
      if (!first_error) first_error = e;
      if (options.progress)
        std::fprintf(stderr, "windworn: attempt %d: %s\n", attempt + 1, e.what());
    }
    const double attempt_seconds = secondsSince(t_attempt);
    if (budget <= 0 && attempt == 0) budget = std::max(20.0, 3.0 * secondsSince(t_begin));
    nlohmann::json h = {
        {"alpha_rel", tried.alpha_rel},           {"offset_rel", tried.offset_rel},
        {"base_faces", tried.base_faces},         {"heightfield_angle", tried.heightfield_angle},
        {"fill_holes_rel", tried.fill_holes_rel}, {"seconds", attempt_seconds}};
    if (a) {
      h["hausdorff_rel"] = a->report.hausdorff_rel;
      h["ray_hit_fraction"] = a->report.ray_hit_fraction;
      h["heightfield_violations"] = a->report.heightfield_violations;
      h["bars_met"] = a->misses.empty();
    } else {
      h["error"] = first_error ? first_error->what() : "";
    }
    history.push_back(h);
    const bool ran = a.has_value();
    if (a && (!best || missScore(a->misses) < missScore(best->misses))) {
      best = std::move(a);
      latest.reset();
    } else if (a) {
      latest = std::move(a);
    }
    if (best && best->misses.empty()) break;
    if (attempt == options.quality_retries) break;
    if (secondsSince(t_begin) + attempt_seconds > budget) {
      if (options.progress)
        std::fprintf(stderr, "windworn: quality budget of %.0f s spent: no more retries\n", budget);
      break;
    }
    // What the attempt just run points at (no base at all when it threw).
    const Attempt* last_ok = latest ? &*latest : best ? &*best : nullptr;
    const std::vector<QualityMiss> misses =
        ran ? last_ok->misses : std::vector<QualityMiss>{{"base", 1, 0}};
    std::string change;
    if (!retrySettings(misses, last_ok, history, tried, options, change)) break;
    if (options.progress)
      std::fprintf(stderr, "windworn: retry %d (%s): %s\n", attempt + 1,
                   describeMisses(misses).c_str(), change.c_str());
  }
  if (!best) throw *first_error;
  Attempt& a = *best;
  const bool met = a.misses.empty();
  if (!met && !options.accept_quality) {
    const bool hidden = hiddenParts(a.misses, a, history);
    const std::string tries = suggestion(a.misses, a, tried, hidden);
    throw InputError(
        src, fmt::format("quality bars missed after {} attempt{} ({:.0f} s): {}{}; try {}{}"
                         "--accept-quality to write the bundle anyway",
                         history.size(), history.size() == 1 ? "" : "s", secondsSince(t_begin),
                         describeMisses(a.misses), hidden ? hiddenPartsReason(history) : "", tries,
                         tries.empty() ? "" : "a larger --quality-budget, or "));
  }
  if (!met && options.progress)
    std::fprintf(stderr, "windworn: quality bars missed (%s): written anyway (--accept-quality)\n",
                 describeMisses(a.misses).c_str());

  PreprocessReport& r = a.report;
  const BaseResult& b = a.base;
  const HoleFillStats& fill = r.holes;
  ModelBundle model = std::move(a.model);

  // Manifest: merge into what buildDisplacedModel wrote.
  const double total = secondsSince(t_begin);
  nlohmann::json& j = model.manifest;
  j["source"] = src;
  j["bbox"] = {{"min", bb.min}, {"max", bb.max}};
  j["scale"] = {{"diagonal", diag}, {"normalized", false}};
  j["input"] = {{"vertices", r.input_vertices},
                {"faces", r.input_faces},
                {"clean_vertices", loaded.positions.size()},
                {"clean_faces", loaded.faces.size()},
                {"merged_vertices", r.merged_vertices},
                {"degenerate_faces", r.degenerate_faces},
                {"duplicate_faces", r.duplicate_faces},
                {"triangulated_polygons", r.triangulated_polygons},
                {"unreferenced_vertices", r.unreferenced_vertices},
                {"flipped_faces", r.flipped_faces},
                {"boundary_edges", r.boundary_edges},
                {"non_manifold_edges", r.non_manifold_edges},
                {"notes", r.input_notes},
                {"holes",
                 {{"loops", fill.holes},
                  {"filled", fill.filled},
                  {"unfaired", fill.unfaired},
                  {"open", fill.open},
                  {"failed", fill.failed},
                  {"non_manifold", fill.non_manifold},
                  {"largest_extent_rel", fill.largest_extent / diag},
                  {"fill_faces", fill.faces_added},
                  {"fill_vertices", fill.vertices_added},
                  {"fill_area_fraction", fill.area_fraction}}},
                {"materials", r.material_names}};
  nlohmann::json& p = j["preprocess"];
  p["mesh"] = {{"resolution", options.resolution},
               {"base_faces", options.base_faces},
               {"alpha_rel", options.alpha_rel},
               {"offset_rel", options.offset_rel},
               {"outer_rel", options.outer_rel},
               {"heightfield_angle", options.heightfield_angle},
               {"direction_smoothing_rel", options.direction_smoothing_rel},
               {"retries", options.retries},
               {"shell_retries", options.shell_retries},
               {"fill_holes_rel", options.fill_holes_rel},
               {"gutter", options.gutter},
               {"threads", options.threads},
               {"simplifier", options.simplifier},
               {"max_hausdorff", options.max_hausdorff},
               {"min_hit_fraction", options.min_hit_fraction},
               {"max_violations", options.max_violations},
               {"quality_budget", options.quality_budget},
               {"quality_retries", options.quality_retries},
               {"accept_quality", options.accept_quality}};
  // The settings of the attempt kept (the options above, or a retry's), and every attempt.
  p["used"] = {{"base_faces", a.options.base_faces},
               {"alpha_rel", a.options.alpha_rel},
               {"offset_rel", a.options.offset_rel},
               {"heightfield_angle", a.options.heightfield_angle},
               {"fill_holes_rel", a.options.fill_holes_rel}};
  p["attempts"] = history;
  p["quality_budget_s"] = budget;
  j["quality_targets_met"] = met;
  j["quality_targets"] = {{"max_hausdorff", options.max_hausdorff},
                          {"min_hit_fraction", options.min_hit_fraction},
                          {"max_violations", options.max_violations}};
  if (!met) {
    nlohmann::json missed = nlohmann::json::array();
    for (const QualityMiss& m : a.misses) missed.push_back(m.describe());
    j["quality_missed"] = missed;
  }
  j["base"] = {
      {"shell_faces", b.shell.faces.size()},
      {"shell_alpha_rel", b.alpha / diag},
      {"shell_offset_rel", b.offset / diag},
      {"faces", b.base.faces.size()},
      {"attempts", b.attempts},
      {"used_shell", b.used_shell},
      {"watertight", b.check.watertight},
      {"self_intersects", b.check.self_intersects},
      {"encloses_input", b.check.points_outside == 0 && b.check.surface_intersections == 0},
      {"heightfield_samples_over_88deg", b.heightfield_violations},
      {"bake_rays_checked", b.rays.rays},
      {"bake_rays_violating", b.rays.violating_origins.size()},
      {"bake_rays_violating_beyond_shell", b.ray_violations},
      {"shell_heightfield_samples_over_88deg", b.shell_heightfield_violations},
      {"collapses", b.stats.collapses},
      {"vetoed",
       {{"intersection", b.stats.vetoed_intersection},
        {"heightfield", b.stats.vetoed_heightfield},
        {"outer_bound", b.stats.vetoed_outer},
        {"shape", b.stats.vetoed_shape},
        {"rays", b.stats.vetoed_rays}}}};
  nlohmann::json& sec = j["seconds"];
  if (!sec.is_object()) sec = nlohmann::json::object();
  sec["load"] = load_seconds;
  for (const auto& [name, s] : a.seconds) sec[name] = s;
  sec["total"] = total;
  j["quality"]["base_watertight"] = b.check.watertight;
  j["quality"]["base_self_intersects"] = b.check.self_intersects;

  // Report: my stages first, then the atlas stages buildDisplacedModel appended.
  std::vector<std::pair<std::string, double>> all = {{"load", load_seconds}};
  for (const auto& s : a.seconds) all.push_back(s);
  for (const auto& s : r.seconds) all.push_back(s);
  all.emplace_back("total", total);
  r.seconds = all;
  if (options.progress) std::fprintf(stderr, "windworn: %-13s %6.2f s\n", "total", total);
  if (report_out) *report_out = r;
  return model;
}

}  // namespace windworn
