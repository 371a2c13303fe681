// A test-only front end of the windworn CLI: `windworn_abort_after_step N ARGS...` runs
// `windworn ARGS...` and kills itself with SIGKILL right after step N (and its checkpoint), as a
// crash or an out-of-memory kill would, for the resume tests.
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <vector>

#include "windworn/cli.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: windworn_abort_after_step N ARGS...\n";
    return 2;
  }
  const int abort_after = std::atoi(argv[1]);
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  windworn::CliHooks hooks;
  hooks.after_step = [abort_after](int step) {
    if (step == abort_after) std::raise(SIGKILL);
  };
  return windworn::runCli(int(args.size()), args.data(), hooks);
}
