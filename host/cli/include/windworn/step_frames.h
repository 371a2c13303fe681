// Per-step frames of a simulation (`windworn simulate --frames DIR`, `windworn run`): a renderer
// for the model that writes step.NNNN.png (or .exr) after every step.
#pragma once

#include <array>
#include <filesystem>
#include <optional>

#include "windworn/bundle.h"
#include "windworn/image_output.h"
#include "windworn/renderer.h"

namespace windworn {

/// What a frame of `format` carries: EXR adds depth, normals and linear colour.
RenderOutputs frameOutputs(FrameFormat format);

/// Renders one step's frame into `dir` (step.NNNN.png or .exr) and returns its path.
std::filesystem::path renderStepFrame(
    Renderer& renderer, int step, const std::filesystem::path& dir, const Camera& camera = {},
    const std::optional<std::array<double, 3>>& wind_from = std::nullopt,
    FrameFormat format = FrameFormat::kPng);

/// Per-step frames for the simulation loop (`windworn simulate --frames DIR`): owns a renderer
/// for the model; write() uploads the step's maps and writes step.NNNN.
class FrameWriter {
 public:
  /// Prepares `dir` (InputError when unwritable) and creates the renderer.
  FrameWriter(const ModelBundle& model, const std::filesystem::path& dir,
              const RenderOptions& options = {}, const Camera& camera = {},
              FrameFormat format = FrameFormat::kPng);
  /// Renders and writes the frame of `step`; returns its path.
  std::filesystem::path write(int step, const PlanarImage& displacement,
                              const std::optional<std::array<double, 3>>& wind_from,
                              const PlanarImage* eroded_total = nullptr,
                              const PlanarImage* deposited_total = nullptr,
                              const PlanarImage* holes = nullptr);
  Renderer& renderer() { return renderer_; }

 private:
  std::filesystem::path dir_;
  Camera camera_;
  FrameFormat format_;
  Renderer renderer_;
};

}  // namespace windworn
