// Scene files (TOML, through toml++) and the resolution of scene values into kernel parameters,
// with the seed's bounds correction and the documented "auto" rules (docs/simulation.md).
#include "windworn/scene.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

/// Reports problems as "FILE: field: problem".
struct Reporter {
  std::string file;
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(file, field.empty() ? problem : field + ": " + problem);
  }
};

void checkKeys(const toml::table& table, const std::set<std::string>& allowed,
               const std::string& prefix, const Reporter& r) {
  for (const auto& [key, value] : table) {
    (void)value;
    if (!allowed.count(std::string(key.str())))
      r.fail(prefix + std::string(key.str()), "unknown key");
  }
}

double number(const toml::node& node, const std::string& field, const Reporter& r) {
  std::optional<double> v = node.value<double>();
  if (!v || !(node.is_floating_point() || node.is_integer())) r.fail(field, "must be a number");
  if (!std::isfinite(*v)) r.fail(field, "must be finite");
  return *v;
}

std::optional<double> numberOrAuto(const toml::node& node, const std::string& field,
                                   const Reporter& r) {
  if (node.is_string()) {
    if (node.value<std::string>() == "auto") return std::nullopt;
    r.fail(field, "must be a number or \"auto\"");
  }
  return number(node, field, r);
}

int integer(const toml::node& node, const std::string& field, const Reporter& r) {
  if (!node.is_integer()) r.fail(field, "must be an integer");
  const int64_t v = *node.value<int64_t>();
  if (v < INT32_MIN || v > INT32_MAX) r.fail(field, "out of range");
  return int(v);
}

void validate(const Scene& s, const Reporter& r) {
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
#ifdef WINDWORN_WITH_MESH_PIPELINE
  if (s.mesh.any()) {
    MeshPreprocessOptions o;
    applyMeshSpec(s.mesh, o);
    try {
      validateOptions(o, "");
    } catch (const InputError& e) {
      r.fail("mesh", e.what());
    }
  }
#endif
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

#ifdef WINDWORN_WITH_MESH_PIPELINE
void applyMeshSpec(const MeshSpec& mesh, MeshPreprocessOptions& o) {
  if (mesh.base_faces) o.base_faces = *mesh.base_faces;
  if (mesh.alpha) o.alpha_rel = *mesh.alpha;
  if (mesh.offset) o.offset_rel = *mesh.offset;
  if (mesh.outer_bound) o.outer_rel = *mesh.outer_bound;
  if (mesh.heightfield_angle) o.heightfield_angle = *mesh.heightfield_angle;
  if (mesh.fill_holes) o.fill_holes_rel = *mesh.fill_holes;
}
#endif

void validateScene(const Scene& scene) {
  validate(scene, Reporter{scene.file.string()});
}

Scene readScene(const fs::path& file) {
  const Reporter r{file.string()};
  if (!fs::is_regular_file(file)) r.fail("", "no such scene file");
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    r.fail("", fmt::format("line {}: {}", e.source().begin.line, e.description()));
  }
  Scene s;
  s.file = file;
  checkKeys(root, {"model", "resolution", "wind", "simulation", "mesh", "material", "render"}, "",
            r);
  if (auto n = root.get("model")) {
    if (!n->is_string()) r.fail("model", "must be a string");
    s.model = *n->value<std::string>();
    if (s.model.rfind("builtin:", 0) != 0 && fs::path(s.model).is_relative())
      s.model = (file.parent_path() / s.model).lexically_normal().string();
  }
  if (auto n = root.get("resolution")) s.resolution = integer(*n, "resolution", r);
  if (auto n = root.get("wind")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("wind", "must be a table");
    checkKeys(*t, {"from", "basic"}, "wind.", r);
    if (auto f = t->get("from")) {
      const toml::array* a = f->as_array();
      if (!a || a->size() != 3) r.fail("wind.from", "must be an array of 3 numbers");
      for (size_t k = 0; k < 3; ++k) s.wind.from[k] = number(*a->get(k), "wind.from", r);
    }
    if (auto b = t->get("basic")) s.wind.basic = numberOrAuto(*b, "wind.basic", r);
  }
  if (auto n = root.get("simulation")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("simulation", "must be a table");
    checkKeys(*t,
              {"steps", "erosion_scale", "deposition_rate", "curvature_scale",
               "curvature_percentile", "smoothing"},
              "simulation.", r);
    SimulationSpec& sim = s.simulation;
    if (auto v = t->get("steps")) sim.steps = integer(*v, "simulation.steps", r);
    if (auto v = t->get("erosion_scale"))
      sim.erosion_scale = numberOrAuto(*v, "simulation.erosion_scale", r);
    if (auto v = t->get("deposition_rate"))
      sim.deposition_rate = number(*v, "simulation.deposition_rate", r);
    if (auto v = t->get("curvature_scale"))
      sim.curvature_scale = numberOrAuto(*v, "simulation.curvature_scale", r);
    if (auto v = t->get("curvature_percentile"))
      sim.curvature_percentile = number(*v, "simulation.curvature_percentile", r);
    if (auto v = t->get("smoothing")) sim.smoothing = number(*v, "simulation.smoothing", r);
  }
  if (auto n = root.get("mesh")) {
    const toml::table* t = n->as_table();
    if (!t) r.fail("mesh", "must be a table");
    checkKeys(*t,
              {"base_faces", "alpha", "offset", "outer_bound", "heightfield_angle", "fill_holes"},
              "mesh.", r);
    MeshSpec& m = s.mesh;
    if (auto v = t->get("base_faces")) m.base_faces = integer(*v, "mesh.base_faces", r);
    if (auto v = t->get("alpha")) m.alpha = number(*v, "mesh.alpha", r);
    if (auto v = t->get("offset")) m.offset = number(*v, "mesh.offset", r);
    if (auto v = t->get("outer_bound")) m.outer_bound = number(*v, "mesh.outer_bound", r);
    if (auto v = t->get("heightfield_angle"))
      m.heightfield_angle = number(*v, "mesh.heightfield_angle", r);
    if (auto v = t->get("fill_holes")) m.fill_holes = number(*v, "mesh.fill_holes", r);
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
  validate(s, r);
  return s;
}

std::string sceneToJson(const Scene& s) {
  nlohmann::json j;
  j["model"] = s.model;
  j["resolution"] = s.resolution;
  j["wind"]["from"] = s.wind.from;
  j["wind"]["basic"] = s.wind.basic ? nlohmann::json(*s.wind.basic) : nlohmann::json("auto");
  const SimulationSpec& sim = s.simulation;
  j["simulation"] = {
      {"steps", sim.steps},
      {"erosion_scale", sim.erosion_scale ? nlohmann::json(*sim.erosion_scale) : "auto"},
      {"deposition_rate", sim.deposition_rate},
      {"curvature_scale", sim.curvature_scale ? nlohmann::json(*sim.curvature_scale) : "auto"},
      {"curvature_percentile", sim.curvature_percentile},
      {"smoothing", sim.smoothing}};
  const MeshSpec& mesh = s.mesh;
  auto put = [&](const char* key, const auto& v) {
    if (v) j["mesh"][key] = *v;
  };
  put("base_faces", mesh.base_faces);
  put("alpha", mesh.alpha);
  put("offset", mesh.offset);
  put("outer_bound", mesh.outer_bound);
  put("heightfield_angle", mesh.heightfield_angle);
  put("fill_holes", mesh.fill_holes);
  for (const MaterialSpec& m : s.materials)
    j["material"].push_back({{"id", m.id},
                             {"name", m.name},
                             {"e_min", m.e_min},
                             {"e_max", m.e_max},
                             {"e_medium", m.e_medium ? nlohmann::json(*m.e_medium) : "auto"}});
  return j.dump();
}

Scene sceneFromJson(const std::string& text, const fs::path& origin) {
  const Reporter r{origin.string()};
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
    const nlohmann::json& sim = j.at("simulation");
    s.simulation.steps = sim.at("steps").get<int>();
    s.simulation.erosion_scale = opt(sim.at("erosion_scale"));
    s.simulation.deposition_rate = sim.at("deposition_rate").get<double>();
    s.simulation.curvature_scale = opt(sim.at("curvature_scale"));
    s.simulation.curvature_percentile = sim.at("curvature_percentile").get<double>();
    s.simulation.smoothing = sim.at("smoothing").get<double>();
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
      get("fill_holes", s.mesh.fill_holes);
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

double basicWindLowerBound(double e_min, double e_max) {
  return e_min / (e_max - e_min);
}

std::array<double, 2> emediumBounds(double e_min, double e_max, double basic_wind) {
  const double y0 = basic_wind / e_min;
  const double y2 = (1.0 + basic_wind) / e_max;
  return {(y0 + 3.0 * y2) / 4.0, (3.0 * y0 + y2) / 4.0};
}

ResolvedParams resolveParams(const Scene& scene, int width, int height, double diagonal,
                             double max_displacement, double curvature_scale) {
  ResolvedParams out;
  WwSimParams& p = out.params;
  p.width = width;
  p.height = height;
  p.texel_count = width * height;
  const double len = std::hypot(scene.wind.from[0], scene.wind.from[1], scene.wind.from[2]);
  for (int k = 0; k < 3; ++k) p.wind[k] = float(scene.wind.from[size_t(k)] / len);
  p.wind[3] = 0.0f;

  // basicW must exceed Emin/(Emax-Emin) for every material. "auto": 5x the largest bound (the
  // seed's figure values are 5.5x and 6.7x their bounds).
  double bound = 0.0;
  for (const MaterialSpec& m : scene.materials)
    bound = std::max(bound, basicWindLowerBound(m.e_min, m.e_max));
  double basic = scene.wind.basic ? *scene.wind.basic : 5.0 * bound;
  if (basic <= bound) {
    const double corrected = bound * 1.05;
    out.warnings.push_back(fmt::format(
        "wind.basic = {:g} makes R(kappa) increase (needs > Emin/(Emax-Emin) = {:g}); corrected "
        "to {:g}",
        basic, bound, corrected));
    basic = corrected;
  }
  out.basic_wind = basic;
  p.basic_wind = float(basic);

  // Materials: a table indexed by id; ids without an entry use the first material.
  p.material_count = 0;
  for (const MaterialSpec& m : scene.materials)
    p.material_count = std::max(p.material_count, m.id + 1);
  for (int id = 0; id < p.material_count; ++id) {
    auto it = std::find_if(scene.materials.begin(), scene.materials.end(),
                           [&](const MaterialSpec& m) { return m.id == id; });
    const MaterialSpec& m = it != scene.materials.end() ? *it : scene.materials.front();
    const double y0 = basic / m.e_min;
    const double y2 = (1.0 + basic) / m.e_max;
    const auto [lo, hi] = emediumBounds(m.e_min, m.e_max, basic);
    // "auto": the harmonic mean of y0 and y2, which makes H(0.5) the mean of H(0) and H(1).
    double y1 = m.e_medium ? *m.e_medium : 2.0 * y0 * y2 / (y0 + y2);
    if (y1 < lo || y1 > hi) {
      const double corrected = std::clamp(y1, lo, hi);
      if (m.e_medium && id == m.id)
        out.warnings.push_back(fmt::format(
            "material {} ('{}'): e_medium = {:g} makes R(kappa) non-monotonic (needs [{:g}, "
            "{:g}]); corrected to {:g}",
            m.id, m.name, y1, lo, hi, corrected));
      y1 = corrected;
    }
    if (id == m.id) out.e_medium.push_back(y1);
    // Quadratic through (0, y0), (0.5, y1), (1, y2): R = y0 + b k + c k^2.
    const double c = 2.0 * (y0 - 2.0 * y1 + y2);
    const double b = y2 - y0 - c;
    p.materials[id].r[0] = float(y0);
    p.materials[id].r[1] = float(b);
    p.materials[id].r[2] = float(c);
    p.materials[id].r[3] = float(1.0 / y0);
  }
  p.material_count = std::max(p.material_count, 1);

  const SimulationSpec& sim = scene.simulation;
  out.erosion_scale = sim.erosion_scale ? *sim.erosion_scale : kAutoErosionScale * diagonal;
  p.erosion_scale = float(out.erosion_scale);
  p.deposition_rate = float(sim.deposition_rate);
  p.inv_curvature_scale = float(1.0 / curvature_scale);
  p.max_displacement = float(max_displacement);
  p.smoothing = float(sim.smoothing);
  return out;
}

}  // namespace windworn
