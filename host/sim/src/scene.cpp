// Scene validation and the JSON copy of a scene that state bundles keep (see scene.h).
#include "windworn/scene.h"

#include <cmath>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "scene_reporter.h"
#include "windworn/error.h"
#include "windworn_shared.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

void validate(const Scene& s, const SceneReporter& r) {
  if (s.resolution < 64 || s.resolution > 8192) r.fail("resolution", "must be in [64, 8192]");
  if (s.model.empty()) r.fail("model", "must not be empty");
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(s.wind.from[size_t(k)])) r.fail("wind.from", "must be finite");
  const double len = std::hypot(s.wind.from[0], s.wind.from[1], s.wind.from[2]);
  if (!(len > 1e-12)) r.fail("wind.from", "must be a non-zero vector");
  if (s.wind.basic && (!std::isfinite(*s.wind.basic) || *s.wind.basic <= 0))
    r.fail("wind.basic", "must be a positive number or \"auto\"");
  const SimulationSpec& sim = s.simulation;
  if (sim.steps < 0 || sim.steps > 100000) r.fail("simulation.steps", "must be in [0, 100000]");
  if (sim.erosion_scale && !(std::isfinite(*sim.erosion_scale) && *sim.erosion_scale >= 0))
    r.fail("simulation.erosion_scale", "must be >= 0 or \"auto\"");
  if (!(sim.deposition_rate >= 0 && sim.deposition_rate <= 10))
    r.fail("simulation.deposition_rate", "must be in [0, 10]");
  if (sim.curvature_scale && !(std::isfinite(*sim.curvature_scale) && *sim.curvature_scale > 0))
    r.fail("simulation.curvature_scale", "must be > 0 or \"auto\"");
  if (!(sim.curvature_percentile > 0 && sim.curvature_percentile <= 1))
    r.fail("simulation.curvature_percentile", "must be in (0, 1]");
  if (!(sim.smoothing >= 0 && sim.smoothing <= 1))
    r.fail("simulation.smoothing", "must be in [0, 1]");
  if (!(sim.dt > 0 && sim.dt <= 100)) r.fail("simulation.dt", "must be in (0, 100]");
  if (sim.feature_size && !(std::isfinite(*sim.feature_size) && *sim.feature_size > 0))
    r.fail("simulation.feature_size", "must be > 0 or \"auto\"");
  if (!(sim.transition > 0 && sim.transition <= 1))
    r.fail("simulation.transition", "must be in (0, 1]");
  if (!(s.wind.strength >= 0 && s.wind.strength <= 10))
    r.fail("wind.strength", "must be in [0, 10]");
  if (!(s.wind.weathering > 0 && s.wind.weathering <= 10))
    r.fail("wind.weathering", "must be in (0, 10]");
  if (s.wind.shelter_distance &&
      !(std::isfinite(*s.wind.shelter_distance) && *s.wind.shelter_distance > 0))
    r.fail("wind.shelter_distance", "must be > 0 or \"auto\"");
  if (s.wind.shelter_interval < 1 || s.wind.shelter_interval > 1000)
    r.fail("wind.shelter_interval", "must be in [1, 1000]");
  if (s.mesh.any()) {
    MeshPreprocessOptions o;
    applyMeshSpec(s.mesh, o);
    try {
      validateOptions(o, "");
    } catch (const InputError& e) {
      r.fail("mesh", e.what());
    }
  }
  if (s.materials.empty()) r.fail("material", "at least one material is needed");
  if (s.materials.size() > WW_MAX_MATERIALS) r.fail("material", "at most 16 materials");
  std::set<int> ids;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const MaterialSpec& m = s.materials[i];
    const std::string f = fmt::format("material[{}]", i);
    if (m.id < 0 || m.id >= WW_MAX_MATERIALS) r.fail(f + ".id", "must be in [0, 15]");
    if (!ids.insert(m.id).second) r.fail(f + ".id", "duplicate material id");
    if (!(std::isfinite(m.e_min) && m.e_min > 0)) r.fail(f + ".e_min", "must be > 0");
    if (!(std::isfinite(m.e_max) && m.e_max > 0)) r.fail(f + ".e_max", "must be > 0");
    if (m.e_min >= m.e_max) r.fail(f + ".e_min", "must be smaller than e_max");
    if (m.e_medium && !(std::isfinite(*m.e_medium) && *m.e_medium > 0))
      r.fail(f + ".e_medium", "must be > 0 or \"auto\"");
  }
}

}  // namespace

ErosionModel resolvedModel(const Scene& scene, bool builtin_shape) {
  if (scene.simulation.model) return *scene.simulation.model;
  return builtin_shape ? ErosionModel::Seed : ErosionModel::Aeolian;
}

const char* modelName(ErosionModel model) {
  return model == ErosionModel::Seed ? "seed" : "aeolian";
}

void applyMeshSpec(const MeshSpec& mesh, MeshPreprocessOptions& o) {
  if (mesh.base_faces) o.base_faces = *mesh.base_faces;
  if (mesh.alpha) o.alpha_rel = *mesh.alpha;
  if (mesh.offset) o.offset_rel = *mesh.offset;
  if (mesh.outer_bound) o.outer_rel = *mesh.outer_bound;
  if (mesh.heightfield_angle) o.heightfield_angle = *mesh.heightfield_angle;
  if (mesh.direction_smoothing) o.direction_smoothing_rel = *mesh.direction_smoothing;
  if (mesh.fill_holes) o.fill_holes_rel = *mesh.fill_holes;
  if (mesh.simplifier) o.simplifier = *mesh.simplifier;
  if (mesh.max_hausdorff) o.max_hausdorff = *mesh.max_hausdorff;
  if (mesh.min_hit_fraction) o.min_hit_fraction = *mesh.min_hit_fraction;
  if (mesh.max_violations) o.max_violations = *mesh.max_violations;
  if (mesh.quality_budget) o.quality_budget = *mesh.quality_budget;
  if (mesh.quality_retries) o.quality_retries = *mesh.quality_retries;
  if (mesh.accept_quality) o.accept_quality = *mesh.accept_quality;
}

void validateScene(const Scene& scene) {
  validate(scene, SceneReporter{scene.file.string()});
}

std::string sceneToJson(const Scene& s) {
  nlohmann::json j;
  j["model"] = s.model;
  j["resolution"] = s.resolution;
  j["wind"]["from"] = s.wind.from;
  j["wind"]["basic"] = s.wind.basic ? nlohmann::json(*s.wind.basic) : nlohmann::json("auto");
  j["wind"]["strength"] = s.wind.strength;
  j["wind"]["weathering"] = s.wind.weathering;
  j["wind"]["shelter_distance"] =
      s.wind.shelter_distance ? nlohmann::json(*s.wind.shelter_distance) : "auto";
  j["wind"]["shelter_interval"] = s.wind.shelter_interval;
  const SimulationSpec& sim = s.simulation;
  j["simulation"] = {
      {"steps", sim.steps},
      {"model", sim.model ? modelName(*sim.model) : "auto"},
      {"dt", sim.dt},
      {"feature_size", sim.feature_size ? nlohmann::json(*sim.feature_size) : "auto"},
      {"transition", sim.transition},
      {"thin_parts", sim.thin_parts},
      {"erosion_scale", sim.erosion_scale ? nlohmann::json(*sim.erosion_scale) : "auto"},
      {"deposition_rate", sim.deposition_rate},
      {"curvature_scale", sim.curvature_scale ? nlohmann::json(*sim.curvature_scale) : "auto"},
      {"curvature_percentile", sim.curvature_percentile},
      {"smoothing", sim.smoothing},
      {"curvature_every_substep", sim.curvature_every_substep}};
  const MeshSpec& mesh = s.mesh;
  auto put = [&](const char* key, const auto& v) {
    if (v) j["mesh"][key] = *v;
  };
  put("base_faces", mesh.base_faces);
  put("alpha", mesh.alpha);
  put("offset", mesh.offset);
  put("outer_bound", mesh.outer_bound);
  put("heightfield_angle", mesh.heightfield_angle);
  put("direction_smoothing", mesh.direction_smoothing);
  put("fill_holes", mesh.fill_holes);
  put("simplifier", mesh.simplifier);
  put("max_hausdorff", mesh.max_hausdorff);
  put("min_hit_fraction", mesh.min_hit_fraction);
  put("max_violations", mesh.max_violations);
  put("quality_budget", mesh.quality_budget);
  put("quality_retries", mesh.quality_retries);
  put("accept_quality", mesh.accept_quality);
  for (const MaterialSpec& m : s.materials)
    j["material"].push_back({{"id", m.id},
                             {"name", m.name},
                             {"e_min", m.e_min},
                             {"e_max", m.e_max},
                             {"e_medium", m.e_medium ? nlohmann::json(*m.e_medium) : "auto"}});
  return j.dump();
}

Scene sceneFromJson(const std::string& text, const fs::path& origin) {
  const SceneReporter r{origin.string()};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
    Scene s;
    s.file = origin;
    s.model = j.at("model").get<std::string>();
    s.resolution = j.at("resolution").get<int>();
    s.wind.from = j.at("wind").at("from").get<std::array<double, 3>>();
    auto opt = [](const nlohmann::json& v) -> std::optional<double> {
      if (v.is_string()) return std::nullopt;
      return v.get<double>();
    };
    s.wind.basic = opt(j.at("wind").at("basic"));
    // Scenes stored before a field existed take its default.
    const nlohmann::json& wind = j.at("wind");
    if (wind.contains("strength")) s.wind.strength = wind.at("strength").get<double>();
    if (wind.contains("weathering")) s.wind.weathering = wind.at("weathering").get<double>();
    if (wind.contains("shelter_distance"))
      s.wind.shelter_distance = opt(wind.at("shelter_distance"));
    if (wind.contains("shelter_interval"))
      s.wind.shelter_interval = wind.at("shelter_interval").get<int>();
    const nlohmann::json& sim = j.at("simulation");
    if (sim.contains("model")) {
      const std::string m = sim.at("model").get<std::string>();
      if (m == "seed")
        s.simulation.model = ErosionModel::Seed;
      else if (m == "aeolian")
        s.simulation.model = ErosionModel::Aeolian;
      else if (m != "auto")
        r.fail("simulation.model", "must be \"seed\", \"aeolian\" or \"auto\"");
    } else {
      s.simulation.model = ErosionModel::Seed;  // stored before the aeolian model existed
    }
    if (sim.contains("dt")) s.simulation.dt = sim.at("dt").get<double>();
    if (sim.contains("feature_size")) s.simulation.feature_size = opt(sim.at("feature_size"));
    if (sim.contains("transition")) s.simulation.transition = sim.at("transition").get<double>();
    if (sim.contains("thin_parts")) s.simulation.thin_parts = sim.at("thin_parts").get<bool>();
    s.simulation.steps = sim.at("steps").get<int>();
    s.simulation.erosion_scale = opt(sim.at("erosion_scale"));
    s.simulation.deposition_rate = sim.at("deposition_rate").get<double>();
    s.simulation.curvature_scale = opt(sim.at("curvature_scale"));
    s.simulation.curvature_percentile = sim.at("curvature_percentile").get<double>();
    s.simulation.smoothing = sim.at("smoothing").get<double>();
    if (sim.contains("curvature_every_substep"))
      s.simulation.curvature_every_substep = sim.at("curvature_every_substep").get<bool>();
    if (j.contains("mesh")) {
      const nlohmann::json& m = j.at("mesh");
      if (m.contains("base_faces")) s.mesh.base_faces = m.at("base_faces").get<int>();
      auto get = [&](const char* key, std::optional<double>& out) {
        if (m.contains(key)) out = m.at(key).get<double>();
      };
      get("alpha", s.mesh.alpha);
      get("offset", s.mesh.offset);
      get("outer_bound", s.mesh.outer_bound);
      get("heightfield_angle", s.mesh.heightfield_angle);
      get("direction_smoothing", s.mesh.direction_smoothing);
      get("fill_holes", s.mesh.fill_holes);
      get("max_hausdorff", s.mesh.max_hausdorff);
      get("min_hit_fraction", s.mesh.min_hit_fraction);
      get("quality_budget", s.mesh.quality_budget);
      if (m.contains("simplifier")) s.mesh.simplifier = m.at("simplifier").get<std::string>();
      if (m.contains("max_violations")) s.mesh.max_violations = m.at("max_violations").get<int>();
      if (m.contains("quality_retries"))
        s.mesh.quality_retries = m.at("quality_retries").get<int>();
      if (m.contains("accept_quality")) s.mesh.accept_quality = m.at("accept_quality").get<bool>();
    }
    s.materials.clear();
    for (const nlohmann::json& m : j.at("material")) {
      MaterialSpec spec;
      spec.id = m.at("id").get<int>();
      spec.name = m.at("name").get<std::string>();
      spec.e_min = m.at("e_min").get<double>();
      spec.e_max = m.at("e_max").get<double>();
      spec.e_medium = opt(m.at("e_medium"));
      s.materials.push_back(spec);
    }
    validate(s, r);
    return s;
  } catch (const nlohmann::json::exception& e) {
    r.fail("scene", std::string("malformed stored scene: ") + e.what());
  }
}

}  // namespace windworn
