// The subcommands of the command line, one source file each: every add*Command declares its
// flags on `app` and returns the subcommand with the action that runs it once the line is
// parsed. Actions return the exit code and throw on errors (cli.cpp maps them to exit codes).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

#include "windworn/cli.h"

namespace windworn {

struct Subcommand {
  CLI::App* app;
  std::function<int()> run;
};

Subcommand addRunCommand(CLI::App& app);
Subcommand addPreprocessCommand(CLI::App& app);
Subcommand addExportCommand(CLI::App& app);
Subcommand addStatsCommand(CLI::App& app);
Subcommand addSimulateCommand(CLI::App& app, const CliHooks& hooks);
Subcommand addRenderCommand(CLI::App& app);
Subcommand addSweepCommand(CLI::App& app);
Subcommand addInfoCommand(CLI::App& app);
Subcommand addBenchCommand(CLI::App& app);

}  // namespace windworn
