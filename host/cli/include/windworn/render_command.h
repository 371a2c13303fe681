// `windworn render MODEL|STATE -o DIR` as a function `windworn run` and tests can call: a frame
// of the model or state, an optional turntable, a contact sheet and, when ffmpeg is on the
// PATH, turntable.mp4 (file names in image_output.h).
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "windworn/frame_range.h"

namespace windworn {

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
  std::optional<FrameRange> frames;  // --frames A-B[:STEP]: only these turntable frames (no
                                     //   still frame, contact sheet or video: --assemble's)
  bool assemble = false;  // --assemble: the still frame, then the contact sheet and video of
                          //   the turntable frames already in `output` (after a split render)
};

/// Checks every option (InputError naming the flag) without touching the disk.
void validateRenderCommand(const RenderCommandOptions& options);

/// `windworn render`. Returns a JSON summary: input, step, files, mode, ms per frame, renderer.
/// InputError on bad options, a bundle that cannot be read, or an unwritable output.
nlohmann::json renderCommand(const RenderCommandOptions& options);

}  // namespace windworn
