// Per-step frames of a simulation (see step_frames.h).
#include "windworn/step_frames.h"

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

RenderOutputs frameOutputs(FrameFormat format) {
  RenderOutputs o;
  if (format == FrameFormat::kExr) o.depth = o.normal = o.linear = true;
  return o;
}

fs::path renderStepFrame(Renderer& renderer, int step, const fs::path& dir, const Camera& camera,
                         const std::optional<std::array<double, 3>>& wind_from,
                         FrameFormat format) {
  if (step < 0 || step > 9999999)
    throw InputError("step", fmt::format("step {} out of range", step));
  const RenderResult frame = renderer.render(camera, wind_from, frameOutputs(format));
  const fs::path file = dir / stepFrameName(step, format);
  writeFrame(file, frame, format);
  return file;
}

FrameWriter::FrameWriter(const ModelBundle& model, const fs::path& dir,
                         const RenderOptions& options, const Camera& camera, FrameFormat format)
    : dir_(dir),
      camera_(camera),
      format_(format),
      renderer_((prepareOutputDirectory(dir), options)) {
  renderer_.setModel(model);
}

fs::path FrameWriter::write(int step, const PlanarImage& displacement,
                            const std::optional<std::array<double, 3>>& wind_from,
                            const PlanarImage* eroded_total, const PlanarImage* deposited_total,
                            const PlanarImage* holes) {
  renderer_.setDisplacement(displacement, eroded_total, deposited_total, holes);
  return renderStepFrame(renderer_, step, dir_, camera_, wind_from, format_);
}

}  // namespace windworn
