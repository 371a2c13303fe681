// `windworn bench`: fixed inputs, kernel times from OpenCL profiling events after warm-up, one
// JSON object per result line (after clpeak's run_kernel). Figures, not pass/fail.
#pragma once

#include <string>
#include <vector>

namespace windworn {

struct BenchOptions {
  bool quick = false;  // fewer steps and repetitions
  bool json = true;    // output is JSON lines either way
  // Meshes for the preprocess benchmark (--mesh); empty: the bunny of the libcgal-demo corpus
  // when it is installed.
  std::vector<std::string> meshes;
};

/// Runs the benchmarks and prints one JSON object per line on stdout. Returns the exit code.
int runBench(const BenchOptions& options);

/// `windworn run`: the whole pipeline for a scene (empty: the built-in torus demo) into `out`.
int runDemo(const std::string& scene_file, const std::string& out, bool json);

}  // namespace windworn
