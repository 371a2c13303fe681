// `windworn preprocess SOURCE -o MODEL`: a built-in shape through the parametric producer or a
// mesh file through the mesh pipeline into a model bundle. Flags of the other kind of source
// are refused, not ignored; the output path is checked before the work starts; a mesh whose
// bundle misses a quality bar is an error unless --accept-quality (preprocessMesh).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "arguments.h"
#include "subcommands.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/parametric.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

// The flags of each kind of source (--resolution, --gutter and --quiet apply to both).
const std::vector<std::string> kParametricFlags = {"--base-vertices", "--major-radius",
                                                   "--minor-radius", "--radius", "--height"};
const std::vector<std::string> kMeshFlags = {"--base-faces",
                                             "--alpha",
                                             "--offset",
                                             "--outer-bound",
                                             "--heightfield-angle",
                                             "--direction-smoothing",
                                             "--retries",
                                             "--shell-retries",
                                             "--fill-holes",
                                             "--threads",
                                             "--max-hausdorff",
                                             "--min-hit-fraction",
                                             "--max-violations",
                                             "--quality-budget",
                                             "--quality-retries",
                                             "--accept-quality",
                                             "--simplifier"};

/// The output checks before any work (so a bad path fails in milliseconds, not after the whole
/// pipeline): the parent is a writable directory, and the output is not the input, not a file
/// and not a non-empty directory other than a model bundle (writeModelBundle replaces it).
void checkModelOutput(const fs::path& output, const std::string& source) {
  std::error_code ec;
  const fs::path parent = output.parent_path().empty() ? fs::path(".") : output.parent_path();
  if (!fs::is_directory(parent, ec))
    throw InputError(output.string(), "output directory's parent does not exist");
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw InputError(output.string(),
                     "cannot write output: " + parent.string() + " is not writable");
  if (fs::exists(source, ec) && fs::exists(output, ec) && fs::equivalent(source, output, ec))
    throw InputError(output.string(), "is the input; write the model bundle elsewhere");
  if (!fs::exists(output, ec)) return;
  if (!fs::is_directory(output, ec))
    throw InputError(output.string(), "exists and is not a bundle directory");
  if (!fs::is_empty(output, ec) && !fs::exists(output / "manifest.json", ec))
    throw InputError(output.string(),
                     "exists and is not a model bundle (a non-empty directory without "
                     "manifest.json would be replaced)");
}

}  // namespace

Subcommand addPreprocessCommand(CLI::App& app) {
  struct Flags {
    std::string source, output;
    ParametricOptions parametric;
    MeshPreprocessOptions mesh;
    bool quiet = false;
  };
  auto f = std::make_shared<Flags>();
  ParametricOptions& p = f->parametric;
  MeshPreprocessOptions& m = f->mesh;
  CLI::App* cmd = app.add_subcommand("preprocess", "Turn a shape into a model bundle");
  cmd->add_option("source", f->source,
                  "Mesh file (OBJ, PLY, OFF, STL) or builtin:NAME (torus, sphere, cylinder, "
                  "cggm-cylinder, relief-cylinder)")
      ->required();
  cmd->add_option("-o,--output", f->output, "Model bundle directory to write")->required();
  cmd->add_option("--resolution", p.resolution, "Atlas size in texels (N x N)")
      ->capture_default_str();
  cmd->add_option("--gutter", p.gutter, "Gutter width in texels")->capture_default_str();
  cmd->add_option("--base-vertices", p.base_vertices, "Built-in: base mesh vertices (approx.)")
      ->capture_default_str();
  cmd->add_option("--major-radius", p.major_radius, "Built-in: torus major radius")
      ->capture_default_str();
  cmd->add_option("--minor-radius", p.minor_radius, "Built-in: torus tube radius")
      ->capture_default_str();
  cmd->add_option("--radius", p.radius, "Built-in: sphere radius (cylinder: 2x its radius)")
      ->capture_default_str();
  cmd->add_option("--height", p.height, "Built-in: cylinder height")->capture_default_str();
  cmd->add_option("--base-faces", m.base_faces, "Mesh: target base faces")->capture_default_str();
  cmd->add_option("--alpha", m.alpha_rel, "Mesh: alpha_wrap_3 alpha / bbox diagonal")
      ->capture_default_str();
  cmd->add_option("--offset", m.offset_rel, "Mesh: shell offset / bbox diagonal")
      ->capture_default_str();
  cmd->add_option("--outer-bound", m.outer_rel, "Mesh: max base height / bbox diagonal")
      ->capture_default_str();
  cmd->add_option("--direction-smoothing", m.direction_smoothing_rel,
                  "Mesh: bake direction field smoothing length / bbox diagonal (0 = none)")
      ->capture_default_str();
  cmd->add_option("--heightfield-angle", m.heightfield_angle,
                  "Mesh: max input-to-base normal angle, degrees")
      ->capture_default_str();
  cmd->add_option("--retries", m.retries, "Mesh: stricter re-simplifications")
      ->capture_default_str();
  cmd->add_option("--shell-retries", m.shell_retries, "Mesh: finer re-wraps")
      ->capture_default_str();
  cmd->add_option("--fill-holes", m.fill_holes_rel,
                  "Mesh: fill holes up to this size / bbox diagonal (0: none)")
      ->capture_default_str();
  cmd->add_option("--threads", m.threads, "Mesh: worker threads (0: all cores)");
  cmd->add_option("--simplifier", m.simplifier,
                  "Mesh: base edge collapses, cgal (Garland-Heckbert) or decimater (OpenMesh)")
      ->check(CLI::IsMember({"cgal", "decimater"}))
      ->capture_default_str();
  cmd->add_option("--max-hausdorff", m.max_hausdorff, "Mesh: quality bar, max hausdorff_rel")
      ->capture_default_str();
  cmd->add_option("--min-hit-fraction", m.min_hit_fraction,
                  "Mesh: quality bar, min ray_hit_fraction")
      ->capture_default_str();
  cmd->add_option("--max-violations", m.max_violations,
                  "Mesh: quality bar, max heightfield_violations")
      ->capture_default_str();
  cmd->add_option("--quality-budget", m.quality_budget,
                  "Mesh: seconds for the run with its retries (0: 3x the first attempt, >= 20 s)")
      ->capture_default_str();
  cmd->add_option("--quality-retries", m.quality_retries,
                  "Mesh: at most this many retries for missed quality bars")
      ->capture_default_str();
  cmd->add_flag("--accept-quality", m.accept_quality,
                "Mesh: write the bundle even when a quality bar is missed "
                "(manifest quality_targets_met: false)");
  cmd->add_flag("-q,--quiet", f->quiet, "No progress on stderr");
  return {cmd, [f, cmd] {
            const auto t0 = std::chrono::steady_clock::now();
            ModelBundle model;
            checkModelOutput(f->output, f->source);
            if (f->source.rfind("builtin:", 0) == 0) {
              rejectFlags(*cmd, kMeshFlags, "applies to mesh files only, not to " + f->source);
              f->parametric.shape = f->source.substr(8);
              model = makeParametricModel(f->parametric);
            } else {
              if (!fs::exists(f->source)) throw InputError(f->source, "no such file");
              rejectFlags(*cmd, kParametricFlags,
                          "applies to builtin:NAME only, not to the mesh file " + f->source);
              MeshPreprocessOptions& mo = f->mesh;
              mo.resolution = f->parametric.resolution;
              if (cmd->count("--gutter")) mo.gutter = f->parametric.gutter;
              mo.progress = !f->quiet;
              validateOptions(mo, f->source);
              model = preprocessMesh(f->source, mo);
            }
            writeModelBundle(f->output, model);
            std::cerr << fmt::format(
                "windworn: wrote {} ({}x{} atlas, {} charts) in {:.2f} s\n", f->output, model.width,
                model.height, model.manifest.value("charts", 0),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            return 0;
          }};
}

}  // namespace windworn
