// Scene files: TOML through toml++, mapped one to one onto the structs of scene.h (see
// scene_file.h and docs/scene.md).
#include "windworn/scene_file.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "scene_reporter.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

void checkKeys(const toml::table& table, const std::set<std::string>& allowed,
               const std::string& prefix, const SceneReporter& r) {
  for (const auto& [key, value] : table) {
    (void)value;
    if (!allowed.count(std::string(key.str())))
      r.fail(prefix + std::string(key.str()), "unknown key");
  }
}

double number(const toml::node& node, const std::string& field, const SceneReporter& r) {
  std::optional<double> v = node.value<double>();
  if (!v || !(node.is_floating_point() || node.is_integer())) r.fail(field, "must be a number");
  if (!std::isfinite(*v)) r.fail(field, "must be finite");
  return *v;
}

std::optional<double> numberOrAuto(const toml::node& node, const std::string& field,
                                   const SceneReporter& r) {
  if (node.is_string()) {
    if (node.value<std::string>() == "auto") return std::nullopt;
    r.fail(field, "must be a number or \"auto\"");
  }
  return number(node, field, r);
}

int integer(const toml::node& node, const std::string& field, const SceneReporter& r) {
  if (!node.is_integer()) r.fail(field, "must be an integer");
  const int64_t v = *node.value<int64_t>();
  if (v < INT32_MIN || v > INT32_MAX) r.fail(field, "out of range");
  return int(v);
}

}  // namespace

Scene readScene(const fs::path& file) {
  const SceneReporter r{file.string()};
  if (!fs::is_regular_file(file)) r.fail("", "no such scene file");
  std::ifstream in(file, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), {}};
  if (!in && !in.eof()) r.fail("", "cannot read the scene file");
  return parseScene(text, file, file.parent_path());
}

Scene parseScene(const std::string& text, const fs::path& origin, const fs::path& base_dir) {
  const SceneReporter r{origin.string()};
  toml::table root;
  try {
    root = toml::parse(text, origin.string());
  } catch (const toml::parse_error& e) {
    r.fail("", fmt::format("line {}: {}", e.source().begin.line, e.description()));
  }
  Scene s;
  s.file = origin;
  checkKeys(root, {"model", "resolution", "wind", "simulation", "mesh", "material", "render"}, "",
            r);
  if (auto n = root.get("model")) {
    if (!n->is_string()) r.fail("model", "must be a string");
    s.model = *n->value<std::string>();
    if (s.model.rfind("builtin:", 0) != 0 && fs::path(s.model).is_relative())
      s.model = (base_dir / s.model).lexically_normal().string();
  }
  if (auto n = root.get("resolution")) s.resolution = integer(*n, "resolution", r);
  if (auto n = root.get("wind")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("wind", "must be a table");
    checkKeys(*t,
              {"from", "basic", "strength", "weathering", "shelter_distance", "shelter_interval"},
              "wind.", r);
    if (auto f = t->get("from")) {
      const toml::array* a = f->as_array();
      if (!a || a->size() != 3) r.fail("wind.from", "must be an array of 3 numbers");
      for (size_t k = 0; k < 3; ++k) s.wind.from[k] = number(*a->get(k), "wind.from", r);
    }
    if (auto b = t->get("basic")) s.wind.basic = numberOrAuto(*b, "wind.basic", r);
    if (auto v = t->get("strength")) s.wind.strength = number(*v, "wind.strength", r);
    if (auto v = t->get("weathering")) s.wind.weathering = number(*v, "wind.weathering", r);
    if (auto v = t->get("shelter_distance"))
      s.wind.shelter_distance = numberOrAuto(*v, "wind.shelter_distance", r);
    if (auto v = t->get("shelter_interval"))
      s.wind.shelter_interval = integer(*v, "wind.shelter_interval", r);
  }
  if (auto n = root.get("simulation")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("simulation", "must be a table");
    checkKeys(*t,
              {"steps", "model", "dt", "feature_size", "transition", "thin_parts", "erosion_scale",
               "deposition_rate", "curvature_scale", "curvature_percentile", "smoothing",
               "curvature_every_substep"},
              "simulation.", r);
    SimulationSpec& sim = s.simulation;
    if (auto v = t->get("steps")) sim.steps = integer(*v, "simulation.steps", r);
    if (auto v = t->get("model")) {
      const std::optional<std::string> m = v->value<std::string>();
      if (m == "seed")
        sim.model = ErosionModel::Seed;
      else if (m == "aeolian")
        sim.model = ErosionModel::Aeolian;
      else if (m != "auto")
        r.fail("simulation.model", "must be \"seed\", \"aeolian\" or \"auto\"");
    }
    if (auto v = t->get("dt")) sim.dt = number(*v, "simulation.dt", r);
    if (auto v = t->get("feature_size"))
      sim.feature_size = numberOrAuto(*v, "simulation.feature_size", r);
    if (auto v = t->get("transition")) sim.transition = number(*v, "simulation.transition", r);
    if (auto v = t->get("thin_parts")) {
      if (!v->is_boolean()) r.fail("simulation.thin_parts", "must be true or false");
      sim.thin_parts = *v->value<bool>();
    }
    if (auto v = t->get("erosion_scale"))
      sim.erosion_scale = numberOrAuto(*v, "simulation.erosion_scale", r);
    if (auto v = t->get("deposition_rate"))
      sim.deposition_rate = number(*v, "simulation.deposition_rate", r);
    if (auto v = t->get("curvature_scale"))
      sim.curvature_scale = numberOrAuto(*v, "simulation.curvature_scale", r);
    if (auto v = t->get("curvature_percentile"))
      sim.curvature_percentile = number(*v, "simulation.curvature_percentile", r);
    if (auto v = t->get("smoothing")) sim.smoothing = number(*v, "simulation.smoothing", r);
    if (auto v = t->get("curvature_every_substep")) {
      if (!v->is_boolean()) r.fail("simulation.curvature_every_substep", "must be true or false");
      sim.curvature_every_substep = *v->value<bool>();
    }
  }
  if (auto n = root.get("mesh")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("mesh", "must be a table");
    checkKeys(
        *t,
        {"base_faces", "alpha", "offset", "outer_bound", "heightfield_angle", "direction_smoothing",
         "fill_holes", "simplifier", "max_hausdorff", "min_hit_fraction", "max_violations",
         "quality_budget", "quality_retries", "accept_quality"},
        "mesh.", r);
    MeshSpec& m = s.mesh;
    if (auto v = t->get("base_faces")) m.base_faces = integer(*v, "mesh.base_faces", r);
    if (auto v = t->get("alpha")) m.alpha = number(*v, "mesh.alpha", r);
    if (auto v = t->get("offset")) m.offset = number(*v, "mesh.offset", r);
    if (auto v = t->get("outer_bound")) m.outer_bound = number(*v, "mesh.outer_bound", r);
    if (auto v = t->get("heightfield_angle"))
      m.heightfield_angle = number(*v, "mesh.heightfield_angle", r);
    if (auto v = t->get("direction_smoothing"))
      m.direction_smoothing = number(*v, "mesh.direction_smoothing", r);
    if (auto v = t->get("fill_holes")) m.fill_holes = number(*v, "mesh.fill_holes", r);
    if (auto v = t->get("simplifier")) {
      if (!v->is_string()) r.fail("mesh.simplifier", "must be \"cgal\" or \"decimater\"");
      m.simplifier = *v->value<std::string>();
    }
    if (auto v = t->get("max_hausdorff")) m.max_hausdorff = number(*v, "mesh.max_hausdorff", r);
    if (auto v = t->get("min_hit_fraction"))
      m.min_hit_fraction = number(*v, "mesh.min_hit_fraction", r);
    if (auto v = t->get("max_violations")) m.max_violations = integer(*v, "mesh.max_violations", r);
    if (auto v = t->get("quality_budget")) m.quality_budget = number(*v, "mesh.quality_budget", r);
    if (auto v = t->get("quality_retries"))
      m.quality_retries = integer(*v, "mesh.quality_retries", r);
    if (auto v = t->get("accept_quality")) {
      if (!v->is_boolean()) r.fail("mesh.accept_quality", "must be true or false");
      m.accept_quality = *v->value<bool>();
    }
  }
  if (auto n = root.get("material")) {
    const toml::array* a = n->as_array();
    if (!a) r.fail("material", "must be an array of tables ([[material]])");
    s.materials.clear();
    for (size_t i = 0; i < a->size(); ++i) {
      const std::string f = fmt::format("material[{}]", i);
      const toml::table* t = a->get(i)->as_table();
      if (!t) r.fail(f, "must be a table");
      checkKeys(*t, {"id", "name", "e_min", "e_medium", "e_max"}, f + ".", r);
      MaterialSpec m;
      m.id = int(i);
      if (auto v = t->get("id")) m.id = integer(*v, f + ".id", r);
      if (auto v = t->get("name")) {
        if (!v->is_string()) r.fail(f + ".name", "must be a string");
        m.name = *v->value<std::string>();
      }
      if (auto v = t->get("e_min")) m.e_min = number(*v, f + ".e_min", r);
      if (auto v = t->get("e_max")) m.e_max = number(*v, f + ".e_max", r);
      if (auto v = t->get("e_medium")) m.e_medium = numberOrAuto(*v, f + ".e_medium", r);
      s.materials.push_back(m);
    }
  }
  // [render] belongs to the renderer; accepted here so one scene file drives `windworn run`.
  validateScene(s);
  return s;
}

}  // namespace windworn
