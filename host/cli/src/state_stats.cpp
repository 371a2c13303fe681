// The figures of a state (state_stats.h): volumes from the maps, depths, wind exposure and
// roughness from the exported surfaces (export.h), in model units and relative to the diagonal.
#include "windworn/state_stats.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/export.h"

namespace windworn {
namespace {

using V3 = std::array<double, 3>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

V3 sub(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const V3& a) {
  return std::sqrt(dot(a, a));
}
/// a / max(|a|, 1e-30): a zero vector stays zero.
V3 normalized(const V3& a) {
  const double l = std::max(norm(a), 1e-30);
  return {a[0] / l, a[1] / l, a[2] / l};
}

/// The positions as the exported file holds them (float), in double.
std::vector<V3> filePositions(const SurfaceMesh& s) {
  std::vector<V3> p(s.positions.size());
  for (size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k) p[i][size_t(k)] = double(float(s.positions[i][size_t(k)]));
  return p;
}

/// Per-vertex normals: the normalized sum of the incident faces' unnormalized normals.
std::vector<V3> vertexNormals(const std::vector<V3>& p,
                              const std::vector<std::array<uint32_t, 3>>& f) {
  std::vector<V3> n(p.size(), V3{0, 0, 0});
  for (const auto& t : f) {
    const V3 c = cross(sub(p[t[1]], p[t[0]]), sub(p[t[2]], p[t[0]]));
    for (uint32_t v : t)
      for (int k = 0; k < 3; ++k) n[v][size_t(k)] += c[size_t(k)];
  }
  for (V3& v : n) v = normalized(v);
  return n;
}

/// The ordered corner pairs (a, b) of a face: b is a's neighbour through that face.
constexpr int kPairs[6][2] = {{0, 1}, {1, 2}, {2, 0}, {1, 0}, {2, 1}, {0, 2}};

/// numpy's default percentile (linear between order statistics) of `v`, q in [0, 100].
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double h = (double(v.size()) - 1) * q / 100.0;
  const size_t lo = size_t(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}

/// Normal one-ring deviation in degrees per vertex.
Spread ringDeviation(const std::vector<V3>& n, const std::vector<std::array<uint32_t, 3>>& f) {
  std::vector<V3> s(n.size(), V3{0, 0, 0});
  for (const auto& t : f)
    for (const auto& pr : kPairs)
      for (int k = 0; k < 3; ++k) s[t[size_t(pr[0])]][size_t(k)] += n[t[size_t(pr[1])]][size_t(k)];
  std::vector<double> deg(n.size());
  for (size_t i = 0; i < n.size(); ++i)
    deg[i] =
        std::acos(std::clamp(dot(n[i], normalized(s[i])), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  return {percentile(deg, 50), percentile(deg, 99)};
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

/// The recorded wind: resolved.wind_from_unit, else scene.wind.from normalized.
std::optional<V3> recordedWind(const nlohmann::json& info) {
  auto vector = [](const nlohmann::json& j) -> std::optional<V3> {
    if (!j.is_array() || j.size() != 3) return std::nullopt;
    V3 w{};
    for (size_t k = 0; k < 3; ++k) {
      if (!j[k].is_number()) return std::nullopt;
      w[k] = j[k].get<double>();
    }
    const double l = norm(w);
    if (!std::isfinite(l) || l <= 0) return std::nullopt;
    return V3{w[0] / l, w[1] / l, w[2] / l};
  };
  if (info.is_object() && info.contains("resolved") && info["resolved"].is_object() &&
      info["resolved"].contains("wind_from_unit"))
    if (auto w = vector(info["resolved"]["wind_from_unit"])) return w;
  if (info.is_object() && info.contains("scene") && info["scene"].is_object() &&
      info["scene"].contains("wind") && info["scene"]["wind"].is_object() &&
      info["scene"]["wind"].contains("from"))
    return vector(info["scene"]["wind"]["from"]);
  return std::nullopt;
}

void requireMap(const PlanarImage& image, const ModelBundle& model, int channels,
                const char* name) {
  if (image.width != model.width || image.height != model.height || image.channels < channels)
    throw InputError(
        "", fmt::format("state map {} is {}x{}x{}, the model's atlas {}x{}", name, image.width,
                        image.height, image.channels, model.width, model.height));
}

}  // namespace

StateStats computeStateStats(const ModelBundle& model, const StateData& state,
                             const StatsOptions& options) {
  requireMap(state.displacement, model, 1, "displacement");
  requireMap(state.eroded_total, model, 1, "eroded_total");
  requireMap(state.deposited_total, model, 1, "deposited_total");
  requireMap(model.surface_derivatives, model, 6, "surface_derivatives");
  const bool has_through = !state.eroded_through.data.empty();
  if (has_through) requireMap(state.eroded_through, model, 1, "eroded_through");

  StateStats r;
  r.model = model.manifest.is_object() && model.manifest.contains("source") &&
                    model.manifest["source"].is_string()
                ? model.manifest["source"].get<std::string>()
                : std::string("unknown");
  r.step = state.step;
  r.wind_from = recordedWind(state.info);
  r.diagonal = model.diagonal();
  if (state.info.is_object()) {
    if (state.info.contains("substeps")) r.substeps = state.info["substeps"];
    if (state.info.contains("substeps_per_step"))
      r.substeps_per_step = state.info["substeps_per_step"];
  }

  // Volumes: texel area |S_u × S_v| on the rest surface (docs/bundles.md).
  const size_t texels = size_t(model.width) * size_t(model.height);
  const PlanarImage& sd = model.surface_derivatives;
  for (size_t i = 0; i < texels; ++i) {
    if (i >= model.valid.size() || !model.valid[i]) continue;
    ++r.valid_texels;
    const V3 su{sd.plane(0)[i], sd.plane(1)[i], sd.plane(2)[i]};
    const V3 sv{sd.plane(3)[i], sd.plane(4)[i], sd.plane(5)[i]};
    const double area = norm(cross(su, sv));
    r.eroded_volume += double(state.eroded_total.plane(0)[i]) * area;
    r.deposited_volume += double(state.deposited_total.plane(0)[i]) * area;
    if (has_through && state.eroded_through.plane(0)[i] > 0.5f) {
      ++r.eroded_through_texels;
      if (state.eroded_through.plane(0)[i] > 1.5f) ++r.detached_texels;
    }
  }
  r.net_volume = r.deposited_volume - r.eroded_volume;

  // Surfaces: the whole exported surface, uneroded and eroded (same vertices, same faces; the
  // holes `windworn export` cuts where the state is eroded through are not cut here, so every
  // vertex has a depth and a one-ring).
  ExportOptions whole;
  whole.holes = false;
  whole.untangle = false;
  const SurfaceMesh base = displacedSurface(model, nullptr, whole);
  const SurfaceMesh eroded = displacedSurface(model, &state.displacement, whole);
  if (base.positions.size() != eroded.positions.size() || base.faces != eroded.faces)
    throw Error("the eroded surface's vertices differ from the uneroded one's");
  const std::vector<V3> B = filePositions(base), E = filePositions(eroded);
  const auto& F = base.faces;
  r.vertices = B.size();
  std::vector<double> depth(B.size());
  for (size_t i = 0; i < B.size(); ++i) depth[i] = norm(sub(E[i], B[i]));
  r.depth_mean = mean(depth);
  r.depth_p99 = percentile(depth, 99);
  r.depth_max = depth.empty() ? kNaN : *std::max_element(depth.begin(), depth.end());

  const std::vector<V3> NB = vertexNormals(B, F), NE = vertexNormals(E, F);
  r.windward_mean_depth = r.lee_mean_depth = r.windward_lee_ratio = kNaN;
  if (r.wind_from) {
    std::vector<double> windward, lee;
    for (size_t i = 0; i < B.size(); ++i) {
      const double c = dot(NB[i], *r.wind_from);
      if (c > 0.5) windward.push_back(depth[i]);
      if (c < -0.5) lee.push_back(depth[i]);
    }
    r.windward_vertices = windward.size();
    r.lee_vertices = lee.size();
    r.windward_mean_depth = mean(windward);
    r.lee_mean_depth = mean(lee);
    r.windward_lee_ratio = r.windward_mean_depth / r.lee_mean_depth;  // inf or NaN at lee 0
  }

  r.deviation_uneroded = ringDeviation(NB, F);
  r.deviation_eroded = ringDeviation(NE, F);
  {
    const SurfaceMesh written = displacedSurface(model, &state.displacement, {},
                                                 has_through ? &state.eroded_through : nullptr);
    r.deviation_export =
        ringDeviation(vertexNormals(filePositions(written), written.faces), written.faces);
    r.export_folds = written.folds;
  }

  r.faces = F.size();
  for (const auto& t : F) {
    const V3 nb = cross(sub(B[t[1]], B[t[0]]), sub(B[t[2]], B[t[0]]));
    const V3 ne = cross(sub(E[t[1]], E[t[0]]), sub(E[t[2]], E[t[0]]));
    if (dot(nb, ne) < 0) ++r.reversed_faces;
  }

  // Depth minus its one-ring mean (same neighbour counting), over RMS depth.
  std::vector<double> s(B.size(), 0.0), c(B.size(), 0.0);
  for (const auto& t : F)
    for (const auto& pr : kPairs) {
      s[t[size_t(pr[0])]] += depth[t[size_t(pr[1])]];
      c[t[size_t(pr[0])]] += 1;
    }
  double hf2 = 0, d2 = 0;
  size_t ringed = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    d2 += depth[i] * depth[i];
    if (c[i] > 0) {
      const double h = depth[i] - s[i] / c[i];
      hf2 += h * h;
      ++ringed;
    }
  }
  r.depth_roughness = ringed > 0 && d2 > 0
                          ? std::sqrt(hf2 / double(ringed)) / std::sqrt(d2 / double(depth.size()))
                          : kNaN;

  if (options.self_intersections) {
    const FoldRepair uneroded = displacedSurface(model).folds;
    r.self_intersections_uneroded = uneroded.pairs_found;
    r.self_intersections_left_uneroded = uneroded.pairs_left;
    r.self_intersections_eroded = r.export_folds.pairs_found;
    r.self_intersections_left_eroded = r.export_folds.pairs_left;
  }
  return r;
}

StateStats readStateStats(const std::filesystem::path& dir, const StatsOptions& options) {
  const ModelBundle model = readModelBundle(dir);  // InputError for a missing or bad directory
  if (!isStateBundle(dir))
    throw InputError(dir.string(),
                     "is a model bundle, not a state (stats reads the output of windworn "
                     "simulate)");
  const StateData state = readState(dir, model);
  return computeStateStats(model, state, options);
}

nlohmann::json stateStatsJson(const StateStats& r) {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  const double d = r.diagonal, d3 = d * d * d;
  nlohmann::json j;
  j["model"] = r.model;
  j["step"] = r.step;
  j["wind_from"] = r.wind_from ? nlohmann::json(*r.wind_from) : nlohmann::json();
  j["diagonal"] = r.diagonal;
  j["substeps"] = r.substeps;
  j["substeps_per_step"] = r.substeps_per_step;
  j["volume"] = {{"eroded", num(r.eroded_volume)},
                 {"deposited", num(r.deposited_volume)},
                 {"net", num(r.net_volume)},
                 {"eroded_rel", num(r.eroded_volume / d3)},
                 {"deposited_rel", num(r.deposited_volume / d3)},
                 {"net_rel", num(r.net_volume / d3)}};
  j["depth"] = {{"vertices", r.vertices},
                {"mean", num(r.depth_mean)},
                {"p99", num(r.depth_p99)},
                {"max", num(r.depth_max)},
                {"mean_rel", num(r.depth_mean / d)},
                {"p99_rel", num(r.depth_p99 / d)},
                {"max_rel", num(r.depth_max / d)}};
  j["windward"] = {{"vertices", r.windward_vertices},
                   {"mean_depth", num(r.windward_mean_depth)},
                   {"mean_depth_rel", num(r.windward_mean_depth / d)}};
  j["lee"] = {{"vertices", r.lee_vertices},
              {"mean_depth", num(r.lee_mean_depth)},
              {"mean_depth_rel", num(r.lee_mean_depth / d)}};
  j["windward_lee_ratio"] = num(r.windward_lee_ratio);
  j["normal_deviation_deg"] = {
      {"uneroded",
       {{"median", num(r.deviation_uneroded.median)}, {"p99", num(r.deviation_uneroded.p99)}}},
      {"eroded",
       {{"median", num(r.deviation_eroded.median)}, {"p99", num(r.deviation_eroded.p99)}}},
      {"export",
       {{"median", num(r.deviation_export.median)}, {"p99", num(r.deviation_export.p99)}}}};
  j["export_folds"] = {
      {"pairs_found", r.export_folds.pairs_found},        {"pairs_left", r.export_folds.pairs_left},
      {"vertices_moved", r.export_folds.vertices_moved},  {"max_move", r.export_folds.max_move},
      {"max_move_rel", num(r.export_folds.max_move / d)}, {"rounds", r.export_folds.rounds}};
  j["depth_roughness"] = num(r.depth_roughness);
  j["faces"] = r.faces;
  j["reversed_faces"] = r.reversed_faces;
  j["valid_texels"] = r.valid_texels;
  j["eroded_through_texels"] = r.eroded_through_texels;
  j["detached_texels"] = r.detached_texels;
  if (r.self_intersections_eroded)
    j["self_intersections"] = {{"uneroded", *r.self_intersections_uneroded},
                               {"eroded", *r.self_intersections_eroded},
                               {"uneroded_left", *r.self_intersections_left_uneroded},
                               {"eroded_left", *r.self_intersections_left_eroded}};
  return j;
}

std::string stateStatsText(const StateStats& r) {
  const double d = r.diagonal, d3 = d * d * d;
  auto g = [](double x, const char* spec = "{:.4g}") {
    return std::isfinite(x) ? fmt::format(fmt::runtime(spec), x)
                            : std::string(std::isinf(x) ? (x > 0 ? "inf" : "-inf") : "n/a");
  };
  auto count = [](const nlohmann::json& j) {
    if (j.is_null()) return std::string("n/a");
    return j.dump();
  };
  std::string out;
  auto line = [&](const std::string& label, const std::string& value) {
    out += fmt::format("{:<34} {}\n", label, value);
  };
  auto length = [&](double x) {
    return fmt::format("{} model units ({} x diagonal)", g(x, "{:.4e}"), g(x / d, "{:.3e}"));
  };
  auto volume = [&](double x) {
    return fmt::format("{} model units³ ({} x diagonal³)", g(x, "{:.4e}"), g(x / d3, "{:.3e}"));
  };
  line("model", r.model);
  line("step", std::to_string(r.step));
  line("wind from", r.wind_from ? fmt::format("({:.4g}, {:.4g}, {:.4g})", (*r.wind_from)[0],
                                              (*r.wind_from)[1], (*r.wind_from)[2])
                                : std::string("n/a (not recorded)"));
  line("sub-steps", count(r.substeps));
  line("sub-steps per step", count(r.substeps_per_step));
  line("diagonal", fmt::format("{} model units", g(d)));
  line("eroded volume", volume(r.eroded_volume));
  line("deposited volume", volume(r.deposited_volume));
  line("net volume change", volume(r.net_volume) + ", deposited - eroded");
  line("depth mean", length(r.depth_mean));
  line("depth p99", length(r.depth_p99));
  line("depth max", length(r.depth_max));
  line("windward mean depth (N.W > 0.5)",
       length(r.windward_mean_depth) + fmt::format(", {} vertices", r.windward_vertices));
  line("lee mean depth (N.W < -0.5)",
       length(r.lee_mean_depth) + fmt::format(", {} vertices", r.lee_vertices));
  line("windward/lee depth ratio", g(r.windward_lee_ratio, "{:.3f}"));
  line("normal deviation median, uneroded", g(r.deviation_uneroded.median, "{:.3f}") + " deg");
  line("normal deviation p99, uneroded", g(r.deviation_uneroded.p99, "{:.3f}") + " deg");
  line("normal deviation median, eroded", g(r.deviation_eroded.median, "{:.3f}") + " deg");
  line("normal deviation p99, eroded", g(r.deviation_eroded.p99, "{:.3f}") + " deg");
  line("normal deviation median, export", g(r.deviation_export.median, "{:.3f}") + " deg");
  line("normal deviation p99, export",
       g(r.deviation_export.p99, "{:.3f}") + " deg (holes cut, folds untangled)");
  const FoldRepair& folds = r.export_folds;
  line("folds untangled by the export",
       folds.pairs_found == 0
           ? std::string("none")
           : fmt::format("{} crossing face pairs, {} left, {} faces cut; {} vertices moved, at "
                         "most {}",
                         folds.pairs_found, folds.pairs_left, folds.faces_cut, folds.vertices_moved,
                         length(folds.max_move)));
  line("depth roughness",
       g(r.depth_roughness, "{:.4f}") + " (RMS of depth minus its one-ring mean / RMS depth)");
  line("faces turned over",
       fmt::format(
           "{} of {} ({} %)", r.reversed_faces, r.faces,
           g(r.faces ? 100.0 * double(r.reversed_faces) / double(r.faces) : kNaN, "{:.3f}")));
  line("texels eroded through",
       fmt::format("{} of {} valid texels ({} fell away)", r.eroded_through_texels, r.valid_texels,
                   r.detached_texels));
  if (r.self_intersections_eroded)
    line("self-intersecting face pairs",
         fmt::format("{} uneroded, {} eroded; {} and {} after the export untangles them",
                     *r.self_intersections_uneroded, *r.self_intersections_eroded,
                     *r.self_intersections_left_uneroded, *r.self_intersections_left_eroded));
  line("surface vertices", std::to_string(r.vertices));
  return out;
}

}  // namespace windworn
