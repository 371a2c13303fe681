// Model and state bundles: the data contract between preprocess, simulation and rendering
// (DESIGN.md §3). A bundle is a directory; this header is its in-memory form and its reader and
// writer. Maps are stored on disk as float EXR (interleaved channels) and held in memory as
// planar float images (one plane per channel, row-major, row 0 = v texel row 0), the layout the
// OpenCL kernels use.
//
// Coordinates: texel (x, y) has its centre at atlas uv ((x + 0.5) / W, (y + 0.5) / H).
// Displaced position P = B - d * N_B (the base is an outer shell; d >= 0 points inward).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace windworn {

/// A planar float image: `channels` planes of width*height floats.
struct PlanarImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;  // size channels*width*height, plane c at offset c*width*height

  PlanarImage() = default;
  PlanarImage(int w, int h, int c, float fill = 0.0f)
      : width(w), height(h), channels(c), data(size_t(w) * size_t(h) * size_t(c), fill) {}
  size_t pixels() const { return size_t(width) * size_t(height); }
  float& at(int c, int x, int y) { return data[size_t(c) * pixels() + size_t(y) * width + x]; }
  float at(int c, int x, int y) const { return data[size_t(c) * pixels() + size_t(y) * width + x]; }
  float* plane(int c) { return data.data() + size_t(c) * pixels(); }
  const float* plane(int c) const { return data.data() + size_t(c) * pixels(); }
};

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

/// Everything a model bundle holds. The maps all have the atlas size.
struct ModelBundle {
  nlohmann::json manifest;  // see docs/bundles.md; typed copies below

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
  std::vector<uint8_t> material;  // per texel material id
  std::vector<uint8_t> valid;     // per texel: 1 = simulated chart texel, 0 = gutter/empty
  std::vector<SeamEntry> seams;   // gutter texels and their partners
  BaseMesh base_mesh;
  std::filesystem::path source_dir;  // set by readModelBundle: state writes copy the model's
                                     //   files from here instead of encoding them again
};

/// The simulation's state on top of a model: written by `windworn simulate`.
struct StateData {
  nlohmann::json info;  // state.json: step, scene parameters, curvature scale, ...
  int step = 0;
  PlanarImage displacement;     // 1 ch: current d = d0 + offset (for renderers and users)
  PlanarImage offset;           // 1 ch: d - d0, the simulation's own variable (kept exactly so
                                //   --resume is bit-identical)
  PlanarImage eroded_total;     // 1 ch: cumulative material removed (model units, >= 0)
  PlanarImage deposited_total;  // 1 ch: cumulative material deposited (model units, >= 0)
};

/// Extra maps `--dump-maps` writes into a state bundle's maps/ folder (name -> image).
struct NamedMap {
  std::string name;
  PlanarImage image;
};

inline constexpr int kBundleFormatVersion = 1;

/// True when `dir` holds a state bundle (state.json present), false for a model bundle.
bool isStateBundle(const std::filesystem::path& dir);

/// Reads a model bundle (also the model part of a state bundle). Verifies presence, sizes and
/// checksums; throws InputError naming the file and the problem.
ModelBundle readModelBundle(const std::filesystem::path& dir);

/// Reads the state part of a state bundle. Throws InputError on any problem.
StateData readState(const std::filesystem::path& dir, const ModelBundle& model);

/// Writes a model bundle atomically: into a temporary sibling directory, then renamed onto `dir`
/// (replacing an existing bundle). Fills manifest checksums, format and atlas fields.
void writeModelBundle(const std::filesystem::path& dir, const ModelBundle& model);

/// Writes a state bundle (model files + state.json + state/*.exr + maps/*.exr) atomically.
void writeStateBundle(const std::filesystem::path& dir, const ModelBundle& model,
                      const StateData& state, const std::vector<NamedMap>& extra_maps);

// Low-level helpers shared by the stages (also used by tests).
void writeExr(const std::filesystem::path& file, const PlanarImage& image,
              const std::vector<std::string>& channel_names);
PlanarImage readExr(const std::filesystem::path& file, int expected_channels);
void writeMask(const std::filesystem::path& file, const std::vector<uint8_t>& mask, int width,
               int height, bool scale_to_255);
std::vector<uint8_t> readMask(const std::filesystem::path& file, int width, int height,
                              bool scaled_from_255);
std::string fileChecksum(const std::filesystem::path& file);  // "fnv1a64:<16 hex>"

/// Writes a text file atomically (temporary sibling, then rename). InputError when the
/// directory is missing or not writable.
void writeFileAtomic(const std::filesystem::path& file, const std::string& text);

/// Removes `dir` if it exists and renames `tmp` onto it; the final step of every atomic write.
void commitDirectory(const std::filesystem::path& tmp, const std::filesystem::path& dir);
/// A fresh temporary sibling path for `final_path` (same directory, so rename is atomic).
std::filesystem::path temporarySibling(const std::filesystem::path& final_path);

}  // namespace windworn
