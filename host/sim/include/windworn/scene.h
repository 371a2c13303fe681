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
};

struct SimulationSpec {
  int steps = 10;                         // erosion steps, [0, 100000]
  std::optional<double> erosion_scale;    // model units per soil unit; empty = "auto":
                                          //   kAutoErosionScale * bbox diagonal
  double deposition_rate = 0.5;           // concave texels: H = -rate*|kappa|*Wt/R(0), [0, 10]
  std::optional<double> curvature_scale;  // 1/model units; empty = "auto": the
                                          //   curvature_percentile of |H| on the initial model
  double curvature_percentile = 0.95;     // for the auto curvature scale, (0, 1]
  double smoothing = 1.0;                 // low-pass blend, [0, 1]
};

inline constexpr double kAutoErosionScale = 2.0e-5;  // of the bbox diagonal per soil unit

/// How a mesh-file model is preprocessed: the `windworn preprocess MESH` flags of the same
/// names (ranges there; empty = that flag's default). Ignored for built-ins and bundles.
struct MeshSpec {
  std::optional<int> base_faces;            // --base-faces
  std::optional<double> alpha;              // --alpha, of the bbox diagonal
  std::optional<double> offset;             // --offset, of the bbox diagonal
  std::optional<double> outer_bound;        // --outer-bound, of the bbox diagonal
  std::optional<double> heightfield_angle;  // --heightfield-angle, degrees
  std::optional<double> fill_holes;         // --fill-holes, of the bbox diagonal (0: none)
  bool any() const {
    return base_faces || alpha || offset || outer_bound || heightfield_angle || fill_holes;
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
