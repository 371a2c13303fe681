// windworn: wind erosion simulation on meshes. A thin main() over the CLI in windworn::cli.
#include "windworn/cli.h"

int main(int argc, char** argv) {
  return windworn::runCli(argc, argv);
}
