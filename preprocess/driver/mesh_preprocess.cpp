// preprocessMesh: the whole mesh pipeline (docs/design.md §2) from a file to a model bundle. Load
// and clean, fill the holes up to --fill-holes, outer shell (re-wrapped finer when the bake would
// see bridged gaps), outward orientation of the input, constrained simplification to the base and
// its validation (with stricter retries), then the atlas and bake stage (atlas.h), and the
// manifest: input statistics, bbox and scale, every option, per-stage seconds, quality.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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

}  // namespace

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
  range(o.retries, 0, 5, "retries");
  range(o.shell_retries, 0, 3, "shell_retries");
  range(o.fill_holes_rel, 0, 2, "fill_holes");
  range(o.gutter, 2, 64, "gutter");
  range(o.threads, 0, 256, "threads");
}
ModelBundle preprocessMesh(const std::filesystem::path& file, const MeshPreprocessOptions& options,
                           PreprocessReport* report_out) {
  const std::string src = file.string();
  validateOptions(options, src);
  std::unique_ptr<tbb::global_control> limit;
  if (options.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  size_t(options.threads));
  PreprocessReport r;
  const auto t_begin = Clock::now();
  std::vector<std::pair<std::string, double>> mine;
  auto stage = [&](const char* name, double seconds, const std::string& detail) {
    mine.emplace_back(name, seconds);
    if (options.progress)
      std::fprintf(stderr, "windworn: %-13s %6.2f s  %s\n", name, seconds, detail.c_str());
  };

  auto t0 = Clock::now();
  TriMesh original = loadMesh(file, &r);
  const Bbox bb = boundingBox(original);
  const double diag = bb.diagonal();
  r.diagonal = diag;
  stage("load", secondsSince(t0),
        fmt::format("{} vertices, {} faces ({} merged vertices, {} degenerate, {} boundary "
                    "edges, {} non-manifold edges)",
                    original.positions.size(), original.faces.size(), r.merged_vertices,
                    r.degenerate_faces, r.boundary_edges, r.non_manifold_edges));

  t0 = Clock::now();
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

  const BaseResult b = buildBase(original, options, src, &r);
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
  ModelBundle model = buildDisplacedModel(original, b.base, ao, &r);

  // Manifest: merge into what buildDisplacedModel wrote.
  const double total = secondsSince(t_begin);
  nlohmann::json& j = model.manifest;
  j["source"] = src;
  j["bbox"] = {{"min", bb.min}, {"max", bb.max}};
  j["scale"] = {{"diagonal", diag}, {"normalized", false}};
  j["input"] = {{"vertices", r.input_vertices},
                {"faces", r.input_faces},
                {"clean_vertices", original.positions.size()},
                {"clean_faces", original.faces.size()},
                {"merged_vertices", r.merged_vertices},
                {"degenerate_faces", r.degenerate_faces},
                {"duplicate_faces", r.duplicate_faces},
                {"triangulated_polygons", r.triangulated_polygons},
                {"unreferenced_vertices", r.unreferenced_vertices},
                {"flipped_faces", r.flipped_faces},
                {"boundary_edges", r.boundary_edges},
                {"non_manifold_edges", r.non_manifold_edges},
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
               {"retries", options.retries},
               {"shell_retries", options.shell_retries},
               {"fill_holes_rel", options.fill_holes_rel},
               {"gutter", options.gutter},
               {"threads", options.threads}};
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
  for (const auto& [name, s] : mine) sec[name] = s;
  sec["total"] = total;
  j["quality"]["base_watertight"] = b.check.watertight;
  j["quality"]["base_self_intersects"] = b.check.self_intersects;

  // Report: my stages first, then the atlas stages buildDisplacedModel appended.
  std::vector<std::pair<std::string, double>> all = mine;
  for (const auto& s : r.seconds) all.push_back(s);
  all.emplace_back("total", total);
  r.seconds = all;
  if (options.progress) std::fprintf(stderr, "windworn: %-13s %6.2f s\n", "total", total);
  if (report_out) *report_out = r;
  return model;
}

}  // namespace windworn
