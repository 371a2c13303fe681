// `windworn export MODEL|STATE -o MESH`: the (eroded) surface as a PLY or OBJ mesh.
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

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
  cmd->add_flag(
      "--keep-folds", [f](int64_t) { f->options.untangle = false; },
      "Write the displaced surface as it is where it folds through itself (no untangling)");
  return {cmd, [f] {
            const FoldRepair folds =
                exportSurface(fs::path(f->input), fs::path(f->output), f->options);
            if (folds.pairs_found > 0)
              std::cerr << fmt::format(
                  "windworn: untangled {} crossing face pairs: {} vertices moved, at most {:.3g} "
                  "model units; {}\n",
                  folds.pairs_found, folds.vertices_moved, folds.max_move,
                  folds.faces_cut > 0
                      ? fmt::format("{} faces where sheets crossed cut out as eroded through",
                                    folds.faces_cut)
                      : fmt::format("{} pairs left", folds.pairs_left));
            std::cerr << "windworn: wrote " << f->output << "\n";
            return 0;
          }};
}

}  // namespace windworn
