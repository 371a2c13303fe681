// The windworn command line (docs/design.md §6): subcommands run, preprocess, simulate, render,
// export, info and bench, one source file each in host/cli/src.
#pragma once

#include <functional>

namespace windworn {

/// Points where a test build can step into a run; the shipped `windworn` sets none.
struct CliHooks {
  std::function<void(int step)> after_step;  // simulate: after every step (and its checkpoint)
};

/// Parses and runs one command line. Returns the exit code: 0 success, 2 bad input or usage
/// (a one-line message on stderr naming the file and the problem), 1 internal failure.
int runCli(int argc, char** argv, const CliHooks& hooks = {});

}  // namespace windworn
