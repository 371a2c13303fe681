// Model and state bundles: the data contract between preprocess, simulation and rendering
// (docs/bundles.md). A bundle is a directory; this header is its in-memory form and its reader
// and writer. Maps are stored on disk as float EXR (interleaved channels) and held in memory as
// planar float images (one plane per channel, row-major, row 0 = v texel row 0), the layout the
// OpenCL kernels use.
//
// Coordinates: texel (x, y) has its centre at atlas uv ((x + 0.5) / W, (y + 0.5) / H).
// Displaced position P = B - d * N_B (the base is an outer shell; d >= 0 points inward).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "windworn/atomic_file.h"
#include "windworn/checksum.h"
#include "windworn/map_io.h"
#include "windworn/planar_image.h"

namespace windworn {

/// One gutter texel and where its value comes from: map[dst] = sum_k weight[k] * map[src[k]].
/// Indices are linear texel indices (y * width + x). The taps are the bilinear neighbours of the
/// partner location across the seam (found by unfolding across the shared 3D edge), restricted
/// to valid texels with the weights renormalized, so a refresh never reads another gutter texel
/// and is order independent. Unused taps have weight 0 (and any valid index).
struct SeamEntry {
  uint32_t dst = 0;
  uint32_t src[4] = {0, 0, 0, 0};
  float weight[4] = {0, 0, 0, 0};
};

/// The coarse base mesh with atlas UVs. Positions and UVs are indexed separately per corner
/// (as OBJ does), so UV seams need no duplicated positions.
struct BaseMesh {
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<float, 3>> normals;  // per position (the interpolated base normal N_B)
  std::vector<std::array<float, 2>> uvs;      // atlas uv in [0,1]^2, v = 0 at texel row 0
  std::vector<std::array<uint32_t, 3>> position_indices;  // per triangle
  std::vector<std::array<uint32_t, 3>> uv_indices;        // per triangle
};

/// The model's axis-aligned bounding box in model units (manifest field `bbox`). Every bundle
/// has one: the simulation's and the renderer's length scales derive from its diagonal.
struct Bounds {
  std::array<double, 3> min{0, 0, 0};
  std::array<double, 3> max{0, 0, 0};
  bool empty() const { return !(max[0] > min[0] || max[1] > min[1] || max[2] > min[2]); }
  double diagonal() const;
};

/// The thickness of texels whose inward ray never leaves the solid (an open part) or of models
/// without a thickness map: no limit (finite, so that maps stay finite as readers require).
inline constexpr float kUnknownThickness = std::numeric_limits<float>::max();

/// Everything a model bundle holds. The maps all have the atlas size.
struct ModelBundle {
  nlohmann::json manifest;  // see docs/bundles.md; typed copies below

  Bounds bbox;                 // manifest `bbox`; required by readers (see diagonal())
  int width = 0, height = 0;   // atlas size in texels
  int gutter = 0;              // gutter width in texels (>= stencil radius + 1)
  float max_displacement = 0;  // shell depth: d is clamped to [0, max_displacement] (model units)

  PlanarImage base_position;    // 3 ch: B, model units
  PlanarImage base_normal;      // 3 ch: N_B, unit
  PlanarImage displacement;     // 1 ch: d0 >= 0, model units, along -N_B
  PlanarImage original_normal;  // 3 ch: normal of the original surface at P
  PlanarImage
      surface_derivatives;        // 15 ch: S_u, S_v, S_uu, S_uv, S_vv of S = B - d0*N_B, per texel
                                  //   step (central differences computed in double)
  PlanarImage thickness;          // 1 ch: how thick the solid is under each texel: the distance
                                  //   from S along -N_B to where that ray leaves the solid;
                                  //   kUnknownThickness where no exit was found (open parts) or
                                  //   for bundles written before the map existed
  std::vector<uint8_t> material;  // per texel material id
  std::vector<uint8_t> valid;     // per texel: 1 = simulated chart texel, 0 = gutter/empty
  std::vector<SeamEntry> seams;   // gutter texels and their partners
  BaseMesh base_mesh;
  std::filesystem::path source_dir;  // set by readModelBundle: state writes copy the model's
                                     //   files from here instead of encoding them again

  /// The bbox diagonal, the model's length scale. Throws InputError when the model has no bbox
  /// (an in-memory model must set `bbox`; a bundle on disk must carry it in its manifest).
  double diagonal() const;
};

/// A model of a width x height atlas with the given gutter: every map allocated and zero, every
/// texel material 0 and not valid, no seams, no base mesh. The producers fill it in.
ModelBundle allocateModel(int width, int height, int gutter);

/// The simulation's state on top of a model: written by `windworn simulate`.
struct StateData {
  nlohmann::json info;  // state.json: step, scene parameters, curvature scale, ...
  int step = 0;
  PlanarImage displacement;     // 1 ch: current d = d0 + offset (for renderers and users)
  PlanarImage offset;           // 1 ch: d - d0, the simulation's own variable (kept exactly so
                                //   --resume is bit-identical)
  PlanarImage eroded_total;     // 1 ch: cumulative material removed (model units, >= 0)
  PlanarImage deposited_total;  // 1 ch: cumulative material deposited (model units, >= 0)
  PlanarImage eroded_through;   // 1 ch: 1 where the part under the texel is eroded through
                                //   (its two sides met), else 0; all 0 for older states
  PlanarImage exposure;         // 1 ch: the aeolian model's wind exposure in use at this step
                                //   (so --resume goes on with it); empty for the seed model
                                //   and older states
};

/// Extra maps `--dump-maps` writes into a state bundle's maps/ folder (name -> image).
struct NamedMap {
  std::string name;
  PlanarImage image;
};

/// The format version written. Version 2: standard FNV-1a 64 file checksums (version 1 used a
/// wrong offset basis) and a `checksum` of the manifest's (and state.json's) own canonical form.
/// Readers accept versions 1 and 2.
inline constexpr int kBundleFormatVersion = 2;
inline constexpr int kOldestReadableBundleVersion = 1;

/// Parses and validates a manifest's `bbox` {min: [x,y,z], max: [x,y,z]}; InputError naming
/// `file` when it is missing, malformed or empty.
Bounds parseBounds(const nlohmann::json& manifest, const std::string& file);

/// True when `dir` holds a state bundle (state.json present), false for a model bundle.
bool isStateBundle(const std::filesystem::path& dir);

/// Reads a model bundle (also the model part of a state bundle). Verifies presence, sizes and
/// checksums; throws InputError naming the file and the problem.
ModelBundle readModelBundle(const std::filesystem::path& dir);

/// Reads the state part of a state bundle. Throws InputError on any problem.
StateData readState(const std::filesystem::path& dir, const ModelBundle& model);

/// Writes a model bundle atomically: into a temporary sibling directory, then put at `dir` in one
/// step (commitDirectory; an existing bundle is exchanged and removed). Fills the manifest's
/// checksums, seal, format, bbox and atlas fields.
void writeModelBundle(const std::filesystem::path& dir, const ModelBundle& model);

/// Writes a state bundle (model files + state.json + state/*.exr + maps/*.exr) atomically.
/// InputError when `dir` is the model bundle `model` was read from.
void writeStateBundle(const std::filesystem::path& dir, const ModelBundle& model,
                      const StateData& state, const std::vector<NamedMap>& extra_maps);

}  // namespace windworn
