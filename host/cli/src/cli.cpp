// The windworn CLI (docs/design.md §6) on CLI11: the subcommands in help order, then the one place
// exceptions are caught and mapped to exit codes: InputError and usage errors -> 2, everything
// else -> 1.
#include "windworn/cli.h"

#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "subcommands.h"
#include "windworn/error.h"
#include "windworn/opencl_context.h"

namespace windworn {

int runCli(int argc, char** argv, const CliHooks& hooks) {
  CLI::App app{"windworn: wind erosion simulation on meshes (OpenCL on PoCL)", "windworn"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(WINDWORN_VERSION));
  const std::vector<Subcommand> subcommands = {addRunCommand(app),
                                               addPreprocessCommand(app),
                                               addExportCommand(app),
                                               addStatsCommand(app),
                                               addSimulateCommand(app, hooks),
                                               addRenderCommand(app),
                                               addSweepCommand(app),
                                               addInfoCommand(app),
                                               addBenchCommand(app)};

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "windworn: " << e.what() << " (see windworn --help)" << std::endl;
    return 2;
  }

  try {
    for (const Subcommand& s : subcommands)
      if (s.app->parsed()) return s.run();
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
