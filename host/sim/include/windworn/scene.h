// Scene description: one plain parameter struct per stage, defaults in the struct, each field
// with unit, range and default (after pbrt-v4's options.h); their validation and the JSON copy
// state bundles keep. The scene TOML file (scene_file.h) maps onto these structs one to one
// (docs/scene.md); command-line flags override single fields.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "windworn/mesh_preprocess.h"

namespace windworn {

/// A soil material: R(kappa) through (0, basicW/Emin), (0.5, Emedium), (1, (1+basicW)/Emax).
struct MaterialSpec {
  int id = 0;                      // material id in the model's material map, [0, 15]
  std::string name = "sandstone";  // label for reports
  double e_min = 42.0;             // Emin: soil loss at curvature 0 under basic wind, > 0
  double e_max = 100.0;            // Emax: soil loss at curvature 1 facing the wind, > e_min
  std::optional<double> e_medium;  // Emedium = R(0.5); empty = "auto" (see docs/simulation.md)
};

struct WindSpec {
  std::array<double, 3> from = {-1.0, 0.0, 0.0};  // direction the wind comes FROM (the wind
                                                  // source ball), any non-zero length
  std::optional<double> basic = 3.95;             // basicW, > Emin/(Emax-Emin); empty = "auto";
                                                  //   default: the seed's figure 3.2 value
  double strength = 1.0;     // weight of the directional part of the erosion, [0, 10]: 1 =
                             //   the model's own, 0 = no wind (curvature-driven erosion only)
  double weathering = 0.15;  // aeolian model: the isotropic part of the erosion, in units of
                             //   the full wind facing a texel, (0, 10]
  std::optional<double> shelter_distance;  // aeolian model: model units over which shelter
                                           //   grows behind a surface, > 0; empty = "auto":
                                           //   kAutoShelterDistance * bbox diagonal
  int shelter_interval = 1;  // aeolian model: simulated time between sheltering passes (in
                             //   steps at dt = 1), [1, 1000]
};

/// The simulation's physics: "seed" (the thesis's equations) or "aeolian" (sheltered wind and
/// weathering), docs/simulation.md "Two models".
enum class ErosionModel { Seed, Aeolian };

struct SimulationSpec {
  int steps = 10;                         // erosion steps, [0, 100000]
  std::optional<ErosionModel> model;      // empty = "auto": seed for built-in shapes, aeolian
                                          //   for mesh files and model bundles
  double dt = 1.0;                        // time per step in seed steps of erosion, (0, 100]
  std::optional<double> feature_size;     // model units: the length scale of the curvature
                                          //   that drives erosion, > 0; empty = "auto":
                                          //   kAutoFeatureSize * bbox diagonal
  double transition = 0.25;               // kappa band of the erosion/deposition blend, (0, 1]
  bool thin_parts = true;                 // stop at half the model's thickness and mark texels
                                          //   eroded through; false: ignore the thickness map
  std::optional<double> erosion_scale;    // model units per soil unit; empty = "auto":
                                          //   kAutoErosionScale * bbox diagonal
  double deposition_rate = 0.5;           // concave texels: H = -rate*|kappa|*Wt/R(0), [0, 10]
  std::optional<double> curvature_scale;  // 1/model units; empty = "auto": the
                                          //   curvature_percentile of |H| on the initial model
  double curvature_percentile = 0.95;     // for the auto curvature scale, (0, 1]
  double smoothing = 1.0;                 // low-pass blend, [0, 1]
  bool curvature_every_substep = false;   // true: the curvature follows the surface at every
                                          //   sub-step (closer in resolution, ~1.35x the step
                                          //   time); false: on the simulated clock, as often as
                                          //   its bound asks and at least twice per unit of dt
};

inline constexpr double kAutoErosionScale = 2.0e-5;   // of the bbox diagonal per soil unit
inline constexpr double kAutoFeatureSize = 0.04;      // of the bbox diagonal
inline constexpr double kAutoShelterDistance = 0.05;  // of the bbox diagonal

/// How a mesh-file model is preprocessed: the `windworn preprocess MESH` flags of the same
/// names (ranges there; empty = that flag's default). Ignored for built-ins and bundles.
struct MeshSpec {
  std::optional<int> base_faces;              // --base-faces
  std::optional<double> alpha;                // --alpha, of the bbox diagonal
  std::optional<double> offset;               // --offset, of the bbox diagonal
  std::optional<double> outer_bound;          // --outer-bound, of the bbox diagonal
  std::optional<double> heightfield_angle;    // --heightfield-angle, degrees
  std::optional<double> direction_smoothing;  // --direction-smoothing, of the bbox diagonal
  std::optional<double> fill_holes;           // --fill-holes, of the bbox diagonal (0: none)
  std::optional<std::string> simplifier;      // --simplifier, "cgal" or "decimater"
  std::optional<double> max_hausdorff;        // --max-hausdorff (quality bar)
  std::optional<double> min_hit_fraction;     // --min-hit-fraction (quality bar)
  std::optional<int> max_violations;          // --max-violations (quality bar)
  std::optional<double> quality_budget;       // --quality-budget, seconds (0: automatic)
  std::optional<int> quality_retries;         // --quality-retries
  std::optional<bool> accept_quality;         // --accept-quality
  bool any() const {
    return base_faces || alpha || offset || outer_bound || heightfield_angle ||
           direction_smoothing || fill_holes || simplifier || max_hausdorff || min_hit_fraction ||
           max_violations || quality_budget || quality_retries || accept_quality;
  }
};

/// Everything `windworn run` / `simulate` take; the TOML file holds all of it.
struct Scene {
  std::filesystem::path file;           // where it was read from (empty = defaults/flags)
  std::string model = "builtin:torus";  // mesh file, builtin:NAME or a model bundle directory
  int resolution = 1024;                // atlas size when the model is preprocessed, [64, 8192]
  WindSpec wind;
  SimulationSpec simulation;
  MeshSpec mesh;                           // [mesh]: preprocessing of a mesh-file model
  std::vector<MaterialSpec> materials = {  // default: the seed's figure 3.2 material
      MaterialSpec{0, "sandstone", 42.0, 100.0, 0.08}};
};

/// The model a scene runs: its own, or the "auto" choice: seed for a built-in shape's model
/// (`builtin_shape`), aeolian for models of mesh files.
ErosionModel resolvedModel(const Scene& scene, bool builtin_shape);
const char* modelName(ErosionModel model);

/// Sets the fields of `options` that `mesh` sets.
void applyMeshSpec(const MeshSpec& mesh, MeshPreprocessOptions& options);

/// Checks every field; the first problem throws InputError("FILE: field: problem"), FILE being
/// `scene.file` (empty for a scene built from defaults and flags).
void validateScene(const Scene& scene);

/// The scene as JSON (stored in state bundles and profiles), and back; sceneFromJson validates
/// and names `origin` in its errors.
std::string sceneToJson(const Scene& scene);
Scene sceneFromJson(const std::string& json, const std::filesystem::path& origin);

}  // namespace windworn
