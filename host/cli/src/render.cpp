// `windworn render MODEL|STATE -o DIR`: its flags and the command (see render_command.h).
#include "windworn/render_command.h"

#include <cmath>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "arguments.h"
#include "subcommands.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/renderer.h"
#include "windworn/slurm.h"
#include "windworn/step_frames.h"
#include "windworn/turntable_video.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

/// The wind a state was simulated with (unit vector from state.json), if recorded.
std::optional<std::array<double, 3>> stateWind(const StateData& state) {
  try {
    const nlohmann::json& info = state.info;
    const nlohmann::json* w = nullptr;
    if (info.contains("resolved") && info["resolved"].contains("wind_from_unit"))
      w = &info["resolved"]["wind_from_unit"];
    else if (info.contains("scene") && info["scene"].contains("wind") &&
             info["scene"]["wind"].contains("from"))
      w = &info["scene"]["wind"]["from"];
    if (w && w->is_array() && w->size() == 3)
      return std::array<double, 3>{(*w)[0].get<double>(), (*w)[1].get<double>(),
                                   (*w)[2].get<double>()};
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

/// The JSON summary of a render.
nlohmann::json renderSummary(const RenderCommandOptions& o, bool is_state, int step,
                             RenderMode mode, const Camera& camera, int frames, double total_ms,
                             const Renderer& renderer, const nlohmann::json& files) {
  return {{"input", o.input.string()},
          {"kind", is_state ? "state" : "model"},
          {"step", step},
          {"mode", renderModeName(mode)},
          {"size", fmt::format("{}x{}", o.width, o.height)},
          {"camera", cameraToString(camera)},
          {"frames", frames},
          {"ms_per_frame", frames ? total_ms / frames : 0.0},
          {"renderer", renderer.glDescription()},
          {"files", files}};
}

}  // namespace

void validateRenderCommand(const RenderCommandOptions& o) {
  if (o.input.empty()) throw InputError("MODEL", "no model or state bundle given");
  if (o.output.empty()) throw InputError("-o", "no output directory given");
  if (o.width < 1 || o.height < 1)
    throw InputError("--size", fmt::format("size {}x{} must be at least 1x1", o.width, o.height));
  if (o.width > 8192 || o.height > 8192)
    throw InputError("--size",
                     fmt::format("size {}x{} exceeds 8192 pixels per side", o.width, o.height));
  if (o.turntable < 0 || o.turntable > 3600)
    throw InputError("--turntable", fmt::format("{} frames outside [0, 3600]", o.turntable));
  parseRenderMode(o.mode, "--mode");
  parseCamera(o.camera, "--camera");
  parseFrameFormat(o.format, "--format");
  parseBackground(o.background, "--background");
  if (o.supersample < 1 || o.supersample > 4)
    throw InputError("--supersample", fmt::format("{} outside [1, 4]", o.supersample));
  if (int64_t(o.width) * o.supersample > 16384 || int64_t(o.height) * o.supersample > 16384)
    throw InputError("--supersample", "size times supersample exceeds 16384 pixels per side");
  if (o.linear_steps < 2 || o.linear_steps > 512)
    throw InputError("--linear-steps", fmt::format("{} outside [2, 512]", o.linear_steps));
  if (o.binary_steps < 0 || o.binary_steps > 32)
    throw InputError("--binary-steps", fmt::format("{} outside [0, 32]", o.binary_steps));
  if (o.frames) checkFrameRange(*o.frames, 1, o.turntable, "turntable frames", "--frames");
  if (o.assemble && o.frames) throw InputError("--assemble", "cannot be combined with --frames");
  if (o.assemble && o.turntable == 0) throw InputError("--assemble", "needs --turntable N");
  if (o.wind_from) {
    const auto& w = *o.wind_from;
    if (!std::isfinite(w[0]) || !std::isfinite(w[1]) || !std::isfinite(w[2]) ||
        std::hypot(w[0], w[1], w[2]) < 1e-12)
      throw InputError("--wind-from", "must be a finite non-zero vector");
  }
}

nlohmann::json renderCommand(const RenderCommandOptions& o) {
  validateRenderCommand(o);
  const RenderMode mode = parseRenderMode(o.mode, "--mode");
  const Camera camera = parseCamera(o.camera, "--camera");
  const FrameFormat format = parseFrameFormat(o.format, "--format");

  const bool is_state = fs::is_directory(o.input) && isStateBundle(o.input);
  const ModelBundle model = readModelBundle(o.input);
  std::optional<StateData> state;
  if (is_state) state = readState(o.input, model);
  prepareOutputDirectory(o.output);

  RenderOptions ro;
  ro.width = o.width;
  ro.height = o.height;
  ro.mode = mode;
  ro.linear_steps = o.linear_steps;
  ro.binary_steps = o.binary_steps;
  ro.self_shadows = o.self_shadows;
  ro.heatmap = o.heatmap;
  ro.wind_marker = o.wind_marker;
  ro.supersample = o.supersample;
  ro.background = parseBackground(o.background, "--background");
  Renderer renderer(ro);
  renderer.setModel(model);
  if (state) {
    const bool has_e = state->eroded_total.width == model.width;
    const bool has_p = state->deposited_total.width == model.width;
    const bool has_holes = state->eroded_through.width == model.width;
    renderer.setDisplacement(state->displacement, has_e ? &state->eroded_total : nullptr,
                             has_p ? &state->deposited_total : nullptr,
                             has_holes ? &state->eroded_through : nullptr);
  }
  std::optional<std::array<double, 3>> wind = o.wind_from;
  if (!wind && state) wind = stateWind(*state);

  const int step = state ? state->step : 0;
  nlohmann::json files = nlohmann::json::array();
  ContactSheet sheet;
  double total_ms = 0;
  int frames = 0;
  auto progress = [&](const std::string& line) {
    if (!o.quiet) std::cerr << line << std::endl;
  };

  // Assembling starts from the frames of the ranges: all of them, or nothing is written.
  std::vector<fs::path> turntable_files;
  for (int i = 1; o.assemble && i <= o.turntable; ++i) {
    turntable_files.push_back(o.output / turntableFrameName(i, format));
    if (!fs::is_regular_file(turntable_files.back()))
      throw InputError(turntable_files.back().string(),
                       "missing: render its frame range before --assemble");
  }
  // A frame range renders only its turntable frames; the still frame, the contact sheet and
  // the video are the assembling run's, so that the pieces of a split render add up to one.
  if (!o.frames) {
    const RenderResult frame = renderer.render(camera, wind, frameOutputs(format));
    const fs::path file = o.output / stepFrameName(step, format);
    writeFrame(file, frame, format);
    files.push_back(file.string());
    total_ms += frame.render_ms;
    ++frames;
    if (o.turntable == 0) sheet.add(frame);
    progress(fmt::format("windworn: wrote {} ({:.0f} ms)", file.string(), frame.render_ms));
  }
  AsyncFrameWriter writer;  // PNG/EXR encoding overlaps the next frame's rendering
  for (int i = 1; i <= o.turntable; ++i) {
    const fs::path file = o.output / turntableFrameName(i, format);
    if (o.assemble) continue;
    if (o.frames && !o.frames->contains(i)) continue;
    Camera c = camera;
    c.azimuth = camera.azimuth + 360.0 * double(i - 1) / double(o.turntable);
    RenderResult frame = renderer.render(c, wind, frameOutputs(format));
    total_ms += frame.render_ms;
    ++frames;
    // The thumbnail is made on the writer thread too (the sheet is only touched there now).
    writer.write(file, std::move(frame), format, [&sheet](const RenderResult& f) { sheet.add(f); });
    files.push_back(file.string());
    if (!o.quiet && (i == o.turntable || i % 6 == 0))
      progress(fmt::format("windworn: turntable {}/{}", i, o.turntable));
  }
  writer.finish();
  if (o.frames)
    return renderSummary(o, is_state, step, mode, camera, frames, total_ms, renderer, files);
  if (o.contact_sheet && (sheet.size() > 0 || !turntable_files.empty())) {
    const fs::path file = o.output / "contact_sheet.png";
    // An assembled sheet is made from the frames on disk: PNG keeps their pixels, so it is
    // the sheet one run makes from the same frames in memory.
    if (o.assemble)
      writeContactSheet(turntable_files, file);
    else
      sheet.write(file);
    files.push_back(file.string());
  }
  if (o.video && o.turntable > 0 && format == FrameFormat::kPng &&
      encodeTurntableVideo(o.output, o.turntable)) {
    files.push_back((o.output / "turntable.mp4").string());
  }
  return renderSummary(o, is_state, step, mode, camera, frames, total_ms, renderer, files);
}

namespace {

/// The flags that make `windworn render` render what `o` describes, for the Slurm scripts
/// (input and output absolute: the tasks run in the job's working directory).
std::string renderArguments(const RenderCommandOptions& o) {
  std::string a = fmt::format(
      "render {} -o {} --size {}x{} --turntable {} --mode {} --format {} "
      "--background {} --supersample {} --linear-steps {} "
      "--binary-steps {} -q",
      shellQuote(fs::absolute(o.input).string()), shellQuote(fs::absolute(o.output).string()),
      o.width, o.height, o.turntable, shellQuote(o.mode), shellQuote(o.format),
      shellQuote(o.background), o.supersample, o.linear_steps, o.binary_steps);
  if (!o.camera.empty()) a += " --camera " + shellQuote(o.camera);
  if (o.heatmap) a += " --heatmap";
  if (o.self_shadows) a += " --shadows";
  if (!o.wind_marker) a += " --no-marker";
  if (!o.contact_sheet) a += " --no-contact-sheet";
  if (o.wind_from)
    a += fmt::format(" --wind-from {:.17g},{:.17g},{:.17g}", (*o.wind_from)[0], (*o.wind_from)[1],
                     (*o.wind_from)[2]);
  return a;
}

/// `--slurm`: the turntable split into frame ranges, one per array task, and an assembling
/// gather job (the still frame, the contact sheet, the video).
int writeRenderJob(RenderCommandOptions o, SlurmOptions slurm, bool json) {
  validateRenderCommand(o);
  if (o.turntable == 0) throw InputError("--slurm", "needs --turntable N (the frames to split)");
  if (!fs::is_directory(o.input)) throw InputError(o.input.string(), "no such bundle");
  if (o.frames || o.assemble)
    throw InputError("--slurm", "splits the turntable itself; drop --frames and --assemble");
  prepareOutputDirectory(o.output);
  const std::vector<FrameRange> ranges = splitFrames(o.turntable, slurm.tasks);
  slurm.tasks = int(ranges.size());  // never more tasks than frames
  std::string list;
  for (const FrameRange& r : ranges) list += (list.empty() ? "" : " ") + r.toString();
  const std::string exe = shellQuote(currentExecutable().string());
  SlurmJob job;
  job.name = "windworn-render";
  job.directory = o.output / "slurm";
  job.task_body =
      fmt::format("ranges=({})\nexec {} {} --frames \"${{ranges[$SLURM_ARRAY_TASK_ID]}}\"", list,
                  exe, renderArguments(o));
  job.gather_body = fmt::format("exec {} {} --assemble", exe, renderArguments(o));
  return finishSlurmJob(job, slurm, json);
}

}  // namespace

Subcommand addRenderCommand(CLI::App& app) {
  struct Flags {
    RenderCommandOptions options;
    SlurmOptions slurm;
    std::string size = "800x800", wind, frames;
    bool no_marker = false, no_sheet = false, json = false;
  };
  auto f = std::make_shared<Flags>();
  RenderCommandOptions& o = f->options;
  CLI::App* cmd = app.add_subcommand("render", "Render frames of a model or state (OSMesa)");
  cmd->add_option("input", o.input, "Model or state bundle")->required();
  cmd->add_option("-o,--output", o.output, "Frame directory")->required();
  cmd->add_option("--size", f->size, "Frame size WxH")->capture_default_str();
  cmd->add_option("--turntable", o.turntable, "Turntable frames (0: none)");
  cmd->add_option("--mode", o.mode, "relief | mesh (tessellated reference)")->capture_default_str();
  cmd->add_option("--camera", o.camera, "azimuth=..,elevation=..,distance=..,fov=..");
  cmd->add_option("--format", o.format, "png | exr (EXR adds Z and N channels)")
      ->capture_default_str();
  cmd->add_option("--background", o.background, "gradient | transparent | R,G,B | #rrggbb")
      ->capture_default_str();
  cmd->add_flag("--heatmap", o.heatmap, "Tint by cumulative erosion / deposition");
  cmd->add_flag("--shadows", o.self_shadows, "Self-shadowing (relief mode)");
  cmd->add_flag("--no-marker", f->no_marker, "No wind-source ball");
  cmd->add_option("--wind-from", f->wind, "Wind-source direction X,Y,Z (default: the state's)");
  cmd->add_option("--supersample", o.supersample, "Supersampling factor [1, 4]");
  cmd->add_option("--linear-steps", o.linear_steps, "Relief linear search steps");
  cmd->add_option("--binary-steps", o.binary_steps, "Relief binary refinement steps");
  cmd->add_flag("--no-contact-sheet", f->no_sheet, "No contact_sheet.png");
  cmd->add_option("--frames", f->frames,
                  "Only turntable frames A-B[:STEP] (1-based, inclusive; no still frame, sheet "
                  "or video)");
  cmd->add_flag("--assemble", o.assemble,
                "After split renders: the still frame, contact sheet and video of the "
                "turntable frames in the output");
  addSlurmFlags(*cmd, f->slurm);
  cmd->add_flag("--json", f->json, "Print a JSON summary on stdout");
  cmd->add_flag("-q,--quiet", o.quiet, "No progress on stderr");
  return {cmd, [f] {
            RenderCommandOptions& ro = f->options;
            std::tie(ro.width, ro.height) = parseFrameSize(f->size, "--size");
            if (!f->wind.empty()) ro.wind_from = parseVector(f->wind, "--wind-from");
            ro.wind_marker = !f->no_marker;
            ro.contact_sheet = !f->no_sheet;
            if (!f->frames.empty()) ro.frames = parseFrameRange(f->frames, "--frames");
            validateSlurmOptions(f->slurm);
            if (f->slurm.enabled) return writeRenderJob(ro, f->slurm, f->json);
            const nlohmann::json summary = renderCommand(ro);
            if (f->json) std::cout << summary.dump() << "\n";
            return 0;
          }};
}

}  // namespace windworn
