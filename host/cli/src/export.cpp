// `windworn export MODEL|STATE -o MESH`: the (eroded) surface as a PLY or OBJ mesh.
#include <filesystem>
#include <iostream>
#include <memory>

#include "subcommands.h"
#include "windworn/export.h"

namespace windworn {
namespace fs = std::filesystem;

Subcommand addExportCommand(CLI::App& app) {
  struct Flags {
    std::string input, output;
    ExportOptions options;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Write the (eroded) surface as a mesh, with holes where eroded through");
  cmd->add_option("input", f->input, "Model or state bundle")->required();
  cmd->add_option("-o,--output", f->output, "Output mesh (.ply or .obj)")->required();
  cmd->add_option("--density", f->options.density, "Vertices per texel along base edges (0, 4]")
      ->capture_default_str();
  cmd->add_flag(
      "--no-holes", [f](int64_t) { f->options.holes = false; },
      "Keep the faces over eroded-through texels (the model's faces, for comparisons)");
  return {cmd, [f] {
            exportSurface(fs::path(f->input), fs::path(f->output), f->options);
            std::cerr << "windworn: wrote " << f->output << "\n";
            return 0;
          }};
}

}  // namespace windworn
