// The windworn CLI (DESIGN.md §6) on CLI11. Exceptions are caught here only and mapped to exit
// codes: InputError and usage errors -> 2, everything else -> 1.
#include "windworn/cli.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <OpenImageIO/oiioversion.h>
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "windworn/bench.h"
#include "windworn/commands.h"
#include "windworn/error.h"
#ifdef WINDWORN_WITH_MESH_PIPELINE
#include "windworn/export.h"
#include "windworn/mesh_preprocess.h"
#endif
#include "windworn/opencl_context.h"
#include "windworn/parametric.h"
#include "windworn/simulation.h"
#ifdef WINDWORN_WITH_RENDER
#include "windworn/render_command.h"
#endif

namespace windworn {
namespace fs = std::filesystem;

namespace {

std::array<double, 3> parseVector(const std::string& text, const std::string& flag) {
  std::array<double, 3> v{};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3)
    throw InputError(flag + ": expected X,Y,Z (three comma-separated numbers), got '" + text + "'");
  for (double c : v)
    if (!std::isfinite(c)) throw InputError(flag + ": components must be finite");
  if (std::hypot(v[0], v[1], v[2]) < 1e-12) throw InputError(flag + ": must be a non-zero vector");
  return v;
}

void progress(bool quiet, const std::string& line) {
  if (!quiet) std::cerr << line << std::endl;
}

/// Everything that identifies a run for --resume: the model's checksums and the scene.
nlohmann::json runIdentity(const ModelBundle& model, const Scene& scene) {
  nlohmann::json scene_json = nlohmann::json::parse(sceneToJson(scene));
  scene_json["simulation"].erase("steps");
  scene_json.erase("resolution");
  scene_json.erase("model");
  return {{"model_checksums", model.manifest.value("checksums", nlohmann::json::object())},
          {"scene", scene_json}};
}

}  // namespace

bool haveRenderer() {
#ifdef WINDWORN_WITH_RENDER
  return true;
#else
  return false;
#endif
}

ModelBundle loadModelSource(const std::string& source, int resolution, const MeshSpec& mesh) {
  if (source.rfind("builtin:", 0) == 0) {
    ParametricOptions options;
    options.shape = source.substr(8);
    options.resolution = resolution;
    return makeParametricModel(options);
  }
  const fs::path path(source);
  if (fs::is_directory(path)) return readModelBundle(path);
  if (!fs::exists(path)) throw InputError(source, "no such file or bundle");
#ifdef WINDWORN_WITH_MESH_PIPELINE
  MeshPreprocessOptions options;
  options.resolution = resolution;
  applyMeshSpec(mesh, options);
  return preprocessMesh(path, options);
#else
  (void)mesh;
  throw InputError(source, "this build has no mesh pipeline; use builtin:NAME or a bundle");
#endif
}

std::string simulateCommand(const SimulateOptions& o) {
  const bool input_is_state = fs::is_directory(o.input) && isStateBundle(o.input);
  ModelBundle model = readModelBundle(o.input);
  std::optional<StateData> start;
  if (input_is_state) start = readState(o.input, model);

  Scene scene;
  if (o.scene_file) {
    scene = readScene(*o.scene_file);
  } else if (start && start->info.contains("scene")) {
    scene = sceneFromJson(start->info["scene"].dump(), o.input / "state.json");
  }
  if (o.steps) scene.simulation.steps = *o.steps;
  if (o.wind_from) scene.wind.from = *o.wind_from;
  scene.model = o.input.string();
  validateScene(scene);

  int start_step = start ? start->step : 0;
  int target = start_step + scene.simulation.steps;
  const nlohmann::json identity = runIdentity(model, scene);
  if (start && start->info.contains("run") && start->info["run"].contains("identity") &&
      start->info["run"]["identity"]["scene"] != identity["scene"])
    progress(o.quiet,
             "windworn: note: the scene differs from the one this state was made with; "
             "the result will differ from an uninterrupted run");

  if (o.resume && fs::is_directory(o.output) && isStateBundle(o.output)) {
    StateData previous = readState(o.output, model);
    const nlohmann::json& run = previous.info.value("run", nlohmann::json::object());
    if (run.value("identity", nlohmann::json()) != identity)
      throw InputError((o.output / "state.json").string(),
                       "cannot resume: it was made from another model or scene");
    target = run.value("target_step", previous.step);
    start_step = run.value("start_step", 0);
    progress(o.quiet, fmt::format("windworn: resuming {} at step {} of {}", o.output.string(),
                                  previous.step, target));
    start = std::move(previous);
  }

#ifdef WINDWORN_WITH_RENDER
  std::optional<FrameWriter> frames;
  if (o.frames) {
    RenderOptions ro;
    ro.width = o.frame_width;
    ro.height = o.frame_height;
    frames.emplace(model, *o.frames, ro);
  }
#else
  if (o.frames) throw InputError("--frames", "this build has no renderer (WINDWORN_BUILD_RENDER)");
#endif
  OpenClContext cl;
  Simulation sim(cl, model, scene, start ? &*start : nullptr);
  for (const std::string& w : sim.warnings()) progress(o.quiet, "windworn: warning: " + w);

  auto write_state = [&](bool final_write) {
    StateData s = sim.state();
    s.info["run"] = {{"identity", identity},
                     {"start_step", start_step},
                     {"target_step", target},
                     {"complete", sim.stepIndex() >= target}};
    s.info["device"] = cl.info().device;
    std::vector<NamedMap> extra;
    if (final_write && o.dump_maps) extra = sim.dumpMaps();
    writeStateBundle(o.output, model, s, extra);
  };

  const char* abort_env = std::getenv("WINDWORN_TEST_ABORT_AFTER_STEP");  // fault injection
  const int abort_after = abort_env ? std::atoi(abort_env) : -1;
  const auto t0 = std::chrono::steady_clock::now();
  const int first = sim.stepIndex();
  while (sim.stepIndex() < target) {
    sim.step();
    if (!o.quiet) {
      cl.queue().finish();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << fmt::format("\rwindworn: step {}/{}  {:.1f} s", sim.stepIndex(), target, s)
                << std::flush;
    }
#ifdef WINDWORN_WITH_RENDER
    if (frames) {
      const StateData now = sim.state();
      frames->write(sim.stepIndex(), now.displacement, scene.wind.from, &now.eroded_total,
                    &now.deposited_total);
    }
#endif
    if (o.checkpoint > 0 && sim.stepIndex() % o.checkpoint == 0 && sim.stepIndex() < target)
      write_state(false);
    if (sim.stepIndex() == abort_after) std::raise(SIGKILL);
  }
  cl.queue().finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.quiet && target > first) std::cerr << "\n";
  write_state(true);

  nlohmann::json profile = sim.profileJson();
  if (o.profile) writeFileAtomic(*o.profile, profile.dump(2) + "\n");
  if (o.trace) writeFileAtomic(*o.trace, sim.traceJson().dump() + "\n");
  nlohmann::json summary = {{"output", o.output.string()},
                            {"step", sim.stepIndex()},
                            {"steps_run", sim.stepIndex() - first},
                            {"seconds", seconds},
                            {"step_ms", profile["step_ms"]},
                            {"curvature_scale", sim.curvatureScale()},
                            {"warnings", sim.warnings()}};
  return summary.dump();
}

namespace {

int infoCommand(bool json) {
  nlohmann::json j;
  j["windworn"] = WINDWORN_VERSION;
  j["build"] = {
      {"compiler", fmt::format("GCC {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__)},
#ifdef NDEBUG
      {"assertions", false},
#else
      {"assertions", true},
#endif
      {"opencl_target", CL_HPP_TARGET_OPENCL_VERSION},
      {"kernel_dir_override", std::getenv("WINDWORN_KERNEL_DIR") != nullptr}};
  j["openimageio"] = OIIO_VERSION_STRING;
  nlohmann::json devices = nlohmann::json::array();
  for (const DeviceInfo& d : listOpenClDevices())
    devices.push_back({{"platform", d.platform},
                       {"platform_version", d.platform_version},
                       {"device", d.device},
                       {"device_version", d.device_version},
                       {"driver_version", d.driver_version},
                       {"global_memory_mib", d.global_memory >> 20},
                       {"compute_units", d.compute_units}});
  j["opencl"] = devices;
#ifdef WINDWORN_WITH_RENDER
  try {
    RenderOptions ro;
    ro.width = ro.height = 8;
    Renderer probe(ro);
    j["gl"] = probe.glDescription();
  } catch (const std::exception& e) {
    j["gl"] = std::string("unavailable: ") + e.what();
  }
#else
  j["gl"] = "not built (WINDWORN_BUILD_RENDER=OFF)";
#endif
  if (json) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << "windworn " << WINDWORN_VERSION << " (" << j["build"]["compiler"].get<std::string>()
            << ", OpenCL target " << CL_HPP_TARGET_OPENCL_VERSION << ")\n";
  std::cout << "OpenImageIO " << OIIO_VERSION_STRING << "\n";
  std::cout << "GL: " << j["gl"].get<std::string>() << "\n";
  if (devices.empty()) std::cout << "OpenCL: no platform (install pocl-opencl-icd)\n";
  for (const auto& d : devices)
    std::cout << "OpenCL: " << d["platform"].get<std::string>() << " / "
              << d["device"].get<std::string>() << " (" << d["device_version"].get<std::string>()
              << ", " << d["compute_units"] << " compute units)\n";
  return 0;
}

}  // namespace

int runCli(int argc, char** argv) {
  CLI::App app{"windworn: wind erosion simulation on meshes (OpenCL on PoCL)", "windworn"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(WINDWORN_VERSION));

  // run
  CLI::App* run = app.add_subcommand("run",
                                     "Preprocess, simulate and write the results of a "
                                     "scene (default: the seed's torus demo)");
  std::string run_scene;
  std::string run_out = "windworn-out";
  bool run_json = false;
  run->add_option("scene", run_scene, "Scene file (TOML); default: built-in torus demo");
  run->add_option("-o,--output", run_out, "Output directory")->capture_default_str();
  run->add_flag("--json", run_json, "Print a JSON summary on stdout");

  // preprocess
  CLI::App* pre = app.add_subcommand("preprocess", "Turn a shape into a model bundle");
  std::string pre_source;
  std::string pre_out;
  ParametricOptions popt;
  pre->add_option("source", pre_source,
                  "Mesh file (OBJ, PLY, OFF, STL) or builtin:NAME (torus, sphere, cylinder, "
                  "cggm-cylinder, relief-cylinder)")
      ->required();
  pre->add_option("-o,--output", pre_out, "Model bundle directory to write")->required();
  pre->add_option("--resolution", popt.resolution, "Atlas size in texels (N x N)")
      ->capture_default_str();
  pre->add_option("--base-vertices", popt.base_vertices, "Base mesh vertices (approx.)")
      ->capture_default_str();
  pre->add_option("--gutter", popt.gutter, "Gutter width in texels")->capture_default_str();
  pre->add_option("--major-radius", popt.major_radius, "Torus major radius")->capture_default_str();
  pre->add_option("--minor-radius", popt.minor_radius, "Torus tube radius")->capture_default_str();
  pre->add_option("--radius", popt.radius, "Sphere radius (cylinder: 2x its radius)")
      ->capture_default_str();
  pre->add_option("--height", popt.height, "Cylinder height")->capture_default_str();
#ifdef WINDWORN_WITH_MESH_PIPELINE
  MeshPreprocessOptions mopt;
  bool pre_quiet = false;
  pre->add_option("--base-faces", mopt.base_faces, "Mesh: target base faces")
      ->capture_default_str();
  pre->add_option("--alpha", mopt.alpha_rel, "Mesh: alpha_wrap_3 alpha / bbox diagonal")
      ->capture_default_str();
  pre->add_option("--offset", mopt.offset_rel, "Mesh: shell offset / bbox diagonal")
      ->capture_default_str();
  pre->add_option("--outer-bound", mopt.outer_rel, "Mesh: max base height / bbox diagonal")
      ->capture_default_str();
  pre->add_option("--heightfield-angle", mopt.heightfield_angle,
                  "Mesh: max input-to-base normal angle, degrees")
      ->capture_default_str();
  pre->add_option("--retries", mopt.retries, "Mesh: stricter re-simplifications")
      ->capture_default_str();
  pre->add_option("--shell-retries", mopt.shell_retries, "Mesh: finer re-wraps")
      ->capture_default_str();
  pre->add_option("--fill-holes", mopt.fill_holes_rel,
                  "Mesh: fill holes up to this size / bbox diagonal (0: none)")
      ->capture_default_str();
  pre->add_option("--threads", mopt.threads, "Mesh: worker threads (0: all cores)");
  pre->add_flag("-q,--quiet", pre_quiet, "No progress on stderr");

  // export
  CLI::App* exp = app.add_subcommand("export", "Write the (eroded) surface as a mesh");
  std::string exp_in, exp_out;
  ExportOptions eopt;
  exp->add_option("input", exp_in, "Model or state bundle")->required();
  exp->add_option("-o,--output", exp_out, "Output mesh (.ply or .obj)")->required();
  exp->add_option("--density", eopt.density, "Vertices per texel along base edges (0, 4]")
      ->capture_default_str();
#endif

  // simulate
  CLI::App* simc = app.add_subcommand("simulate", "Run erosion steps on a model or state");
  SimulateOptions sopt;
  std::string sim_scene, sim_wind, sim_profile, sim_trace;
  int sim_steps = -1;
  bool sim_json = false;
  simc->add_option("input", sopt.input, "Model or state bundle")->required();
  simc->add_option("-o,--output", sopt.output, "State bundle to write")->required();
  simc->add_option("--steps", sim_steps, "Steps to run (default: the scene's, 10)");
  simc->add_option("--scene", sim_scene, "Scene file (TOML)");
  simc->add_option("--wind-from", sim_wind, "Where the wind comes from, X,Y,Z");
  simc->add_flag("--dump-maps", sopt.dump_maps,
                 "Also write displacement, erosion, normal, "
                 "mean_curvature, curvature EXR maps");
  simc->add_option("--profile", sim_profile, "Write per-kernel timings (JSON)");
  simc->add_option("--trace", sim_trace, "Write a Chrome trace-event file (Perfetto)");
  simc->add_flag("--resume", sopt.resume, "Continue the run recorded in the output bundle");
  simc->add_option("--checkpoint", sopt.checkpoint, "Write the state every N steps");
  std::string sim_frames, sim_frame_size = "800x800";
  simc->add_option("--frames", sim_frames, "Render step.NNNN.png into DIR after every step");
  simc->add_option("--frame-size", sim_frame_size, "Frame size WxH")->capture_default_str();
  simc->add_flag("--json", sim_json, "Print a JSON summary on stdout");
  simc->add_flag("-q,--quiet", sopt.quiet, "No progress on stderr");

#ifdef WINDWORN_WITH_RENDER
  // render
  CLI::App* rend = app.add_subcommand("render", "Render frames of a model or state (OSMesa)");
  RenderCommandOptions ropt;
  std::string rend_size = "800x800", rend_wind;
  bool rend_no_marker = false, rend_no_sheet = false, rend_json = false;
  rend->add_option("input", ropt.input, "Model or state bundle")->required();
  rend->add_option("-o,--output", ropt.output, "Frame directory")->required();
  rend->add_option("--size", rend_size, "Frame size WxH")->capture_default_str();
  rend->add_option("--turntable", ropt.turntable, "Turntable frames (0: none)");
  rend->add_option("--mode", ropt.mode, "relief | mesh (tessellated reference)")
      ->capture_default_str();
  rend->add_option("--camera", ropt.camera, "azimuth=..,elevation=..,distance=..,fov=..");
  rend->add_option("--format", ropt.format, "png | exr (EXR adds Z and N channels)")
      ->capture_default_str();
  rend->add_option("--background", ropt.background, "gradient | transparent | R,G,B | #rrggbb")
      ->capture_default_str();
  rend->add_flag("--heatmap", ropt.heatmap, "Tint by cumulative erosion / deposition");
  rend->add_flag("--shadows", ropt.self_shadows, "Self-shadowing (relief mode)");
  rend->add_flag("--no-marker", rend_no_marker, "No wind-source ball");
  rend->add_option("--wind-from", rend_wind, "Wind-source direction X,Y,Z (default: the state's)");
  rend->add_option("--supersample", ropt.supersample, "Supersampling factor [1, 4]");
  rend->add_option("--linear-steps", ropt.linear_steps, "Relief linear search steps");
  rend->add_option("--binary-steps", ropt.binary_steps, "Relief binary refinement steps");
  rend->add_flag("--no-contact-sheet", rend_no_sheet, "No contact_sheet.png");
  rend->add_flag("--json", rend_json, "Print a JSON summary on stdout");
  rend->add_flag("-q,--quiet", ropt.quiet, "No progress on stderr");
#endif

  // info
  CLI::App* info = app.add_subcommand("info", "Versions, OpenCL platforms and devices");
  bool info_json = false;
  info->add_flag("--json", info_json, "JSON output");

  // bench
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks: one JSON object per line");
  BenchOptions bopt;
  bench->add_flag("--quick", bopt.quick, "Fewer repetitions, smaller sizes");
  bench->add_flag("--json", bopt.json, "JSON lines only (the default output is JSON too)");
#ifdef WINDWORN_WITH_MESH_PIPELINE
  bench->add_option("--mesh", bopt.meshes,
                    "Mesh to preprocess at 1024^2 (repeatable; default: the libcgal-demo bunny)");
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::cerr << "windworn: " << msg << " (see windworn --help)" << std::endl;
    return 2;
  }

  try {
    if (*pre) {
      const auto t0 = std::chrono::steady_clock::now();
      ModelBundle model;
      if (pre_source.rfind("builtin:", 0) == 0) {
        popt.shape = pre_source.substr(8);
        model = makeParametricModel(popt);
      } else {
        if (!fs::exists(pre_source)) throw InputError(pre_source, "no such file");
#ifndef WINDWORN_WITH_MESH_PIPELINE
        throw InputError(pre_source, "this build has no mesh pipeline (builtin:NAME only)");
#else
        mopt.resolution = popt.resolution;
        if (pre->count("--gutter")) mopt.gutter = popt.gutter;
        mopt.progress = !pre_quiet;
        validateOptions(mopt, pre_source);
        model = preprocessMesh(pre_source, mopt);
#endif
      }
      writeModelBundle(pre_out, model);
      std::cerr << fmt::format(
          "windworn: wrote {} ({}x{} atlas, {} charts) in {:.2f} s\n", pre_out, model.width,
          model.height, model.manifest.value("charts", 0),
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return 0;
    }
#ifdef WINDWORN_WITH_MESH_PIPELINE
    if (*exp) {
      exportSurface(fs::path(exp_in), fs::path(exp_out), eopt);
      std::cerr << "windworn: wrote " << exp_out << "\n";
      return 0;
    }
#endif
    if (*simc) {
      if (!sim_scene.empty()) sopt.scene_file = sim_scene;
      if (sim_steps >= 0)
        sopt.steps = sim_steps;
      else if (simc->count("--steps"))
        throw InputError("--steps: must be >= 0");
      if (!sim_wind.empty()) sopt.wind_from = parseVector(sim_wind, "--wind-from");
      if (!sim_profile.empty()) sopt.profile = sim_profile;
      if (!sim_trace.empty()) sopt.trace = sim_trace;
      if (!sim_frames.empty()) {
        sopt.frames = sim_frames;
#ifdef WINDWORN_WITH_RENDER
        std::tie(sopt.frame_width, sopt.frame_height) =
            parseFrameSize(sim_frame_size, "--frame-size");
#endif
      }
      const std::string summary = simulateCommand(sopt);
      if (sim_json) std::cout << summary << "\n";
      return 0;
    }
#ifdef WINDWORN_WITH_RENDER
    if (*rend) {
      std::tie(ropt.width, ropt.height) = parseFrameSize(rend_size, "--size");
      if (!rend_wind.empty()) ropt.wind_from = parseVector(rend_wind, "--wind-from");
      ropt.wind_marker = !rend_no_marker;
      ropt.contact_sheet = !rend_no_sheet;
      const nlohmann::json summary = renderCommand(ropt);
      if (rend_json) std::cout << summary.dump() << "\n";
      return 0;
    }
#endif
    if (*run) return runDemo(run_scene, run_out, run_json);
    if (*info) return infoCommand(info_json);
    if (*bench) return runBench(bopt);
  } catch (const InputError& e) {
    std::cerr << "windworn: " << e.what() << std::endl;
    return 2;
  } catch (const cl::Error& e) {
    std::cerr << "windworn: OpenCL: " << describeClError(e) << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "windworn: " << e.what() << std::endl;
    return 1;
  }
  return 1;
}

}  // namespace windworn
