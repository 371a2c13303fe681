// `windworn render MODEL|STATE -o DIR` and the pieces the simulation loop and `windworn run`
// reuse: frame files (PNG or EXR, written atomically: temporary sibling, then rename), per-step
// frames, turntables, contact sheets and the optional ffmpeg video.
//
// File names (1-based, 4 digits, as render farms and ffmpeg expect):
//   step.NNNN.png     the frame of simulation step N (a state at step k writes step.000k.png;
//                     a model bundle, step 0, writes step.0000.png)
//   turntable.NNNN.png  N = 1..frames, the camera orbiting the up (+y) axis by 360/frames
//   contact_sheet.png   thumbnails of every frame the command wrote, in order
//   turntable.mp4       when `ffmpeg` is on the PATH (skipped silently otherwise)
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "windworn/bundle.h"
#include "windworn/renderer.h"

namespace windworn {

enum class FrameFormat { kPng, kExr };

/// "png" | "exr"; InputError naming `origin` otherwise.
FrameFormat parseFrameFormat(const std::string& name, const std::string& origin);
std::string frameExtension(FrameFormat format);  // ".png" | ".exr"

/// "WxH" or "N" (square). InputError naming `origin` for 0, > 8192 or malformed sizes.
std::pair<int, int> parseFrameSize(const std::string& text, const std::string& origin);

/// "step.0007.png" for step 7.
std::string stepFrameName(int step, FrameFormat format = FrameFormat::kPng);
/// "turntable.0001.png" for index 1.
std::string turntableFrameName(int index, FrameFormat format = FrameFormat::kPng);

/// Creates `dir` (and missing parents) and checks that files can be created in it. InputError
/// "DIR: ..." when it exists as a file or is not writable.
void prepareOutputDirectory(const std::filesystem::path& dir);

/// Writes a frame atomically. PNG: 8-bit sRGB RGBA. EXR: RGBA half (linear when the frame was
/// rendered with RenderOutputs::linear, else the sRGB values decoded), plus Z (float, eye depth)
/// and N.X N.Y N.Z (half, world normals) when the frame carries them.
void writeFrame(const std::filesystem::path& file, const RenderResult& frame, FrameFormat format);

/// Writes frames on a background thread (PNG encoding overlaps the next frame's rendering), at
/// most `max_pending` queued; each file is written atomically as by writeFrame. An error of a
/// write is rethrown by the next write() or by finish().
class AsyncFrameWriter {
 public:
  explicit AsyncFrameWriter(size_t max_pending = 2);
  ~AsyncFrameWriter();  // waits; errors are dropped here (call finish() to see them)
  AsyncFrameWriter(const AsyncFrameWriter&) = delete;
  AsyncFrameWriter& operator=(const AsyncFrameWriter&) = delete;
  /// Queues a frame; `then`, when given, runs on the writer thread after the file is written
  /// (e.g. adding the frame to a contact sheet), in queue order.
  void write(const std::filesystem::path& file, RenderResult frame, FrameFormat format,
             std::function<void(const RenderResult&)> then = {});
  /// Waits until everything queued is on disk; rethrows the first error.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// A grid of thumbnails (OIIO ImageBufAlgo::resize + paste), columns = ceil(sqrt(count)).
class ContactSheet {
 public:
  explicit ContactSheet(int thumb_width = 200) : thumb_width_(thumb_width) {}
  void add(const RenderResult& frame);
  size_t size() const { return thumbs_.size(); }
  /// Writes the sheet as PNG, atomically. Nothing is written when no frame was added.
  void write(const std::filesystem::path& file) const;

 private:
  int thumb_width_;
  int thumb_height_ = 0;
  std::vector<std::vector<uint8_t>> thumbs_;  // RGBA8 thumb_width_ x thumb_height_
};

/// Contact sheet from frame files already on disk (e.g. the step frames of `windworn run`).
void writeContactSheet(const std::vector<std::filesystem::path>& frames,
                       const std::filesystem::path& file, int thumb_width = 200);

/// Encodes DIR/turntable.%04d.png into DIR/turntable.mp4 with ffmpeg when it is on the PATH.
/// Returns false (and does nothing) without ffmpeg; a failing ffmpeg prints a warning on stderr
/// and returns false. Never leaves a partial turntable.mp4.
bool encodeTurntableVideo(const std::filesystem::path& dir, int frames, double fps = 24.0);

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
                              const PlanarImage* deposited_total = nullptr);
  Renderer& renderer() { return renderer_; }

 private:
  std::filesystem::path dir_;
  Camera camera_;
  FrameFormat format_;
  Renderer renderer_;
};

/// Options of `windworn render`; the CLI maps its flags onto these one to one.
struct RenderCommandOptions {
  std::filesystem::path input;   // model or state bundle directory
  std::filesystem::path output;  // frame directory (created; its parent need not exist)
  int width = 800;               // --size WxH, [1, 8192]
  int height = 800;
  int turntable = 0;                    // --turntable N: frames, [0, 3600]; 0 = none
  std::string mode = "relief";          // --mode relief|mesh
  std::string camera;                   // --camera "azimuth=..,elevation=..,distance=..,fov=.."
  std::string format = "png";           // --format png|exr
  std::string background = "gradient";  // --background gradient|transparent|R,G,B|#rrggbb
  bool heatmap = false;                 // --heatmap
  bool self_shadows = false;            // --shadows
  bool wind_marker = true;              // --no-marker clears it
  std::optional<std::array<double, 3>> wind_from;  // --wind-from X,Y,Z; default: the state's
                                                   //   wind (state.json), none for a model
  int supersample = 1;                             // --supersample K, [1, 4]
  int linear_steps = 32;                           // --linear-steps
  int binary_steps = 4;                            // --binary-steps
  bool contact_sheet = true;                       // contact_sheet.png
  bool video = true;                               // turntable.mp4 when ffmpeg is on the PATH
  bool quiet = false;                              // no progress on stderr
};

/// Checks every option (InputError naming the flag) without touching the disk.
void validateRenderCommand(const RenderCommandOptions& options);

/// `windworn render`. Returns a JSON summary: input, step, files, mode, ms per frame, renderer.
/// InputError on bad options, a bundle that cannot be read, or an unwritable output.
nlohmann::json renderCommand(const RenderCommandOptions& options);

}  // namespace windworn
