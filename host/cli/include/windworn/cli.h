// The windworn command line (DESIGN.md §6): subcommands run, preprocess, simulate, render,
// export, info and bench, one source file each in host/cli/src.
#pragma once

namespace windworn {

/// Parses and runs one command line. Returns the exit code: 0 success, 2 bad input or usage
/// (a one-line message on stderr naming the file and the problem), 1 internal failure.
int runCli(int argc, char** argv);

}  // namespace windworn
