// Shared helpers of the renderer tests: cached built-in models, one renderer per process, and
// frame dumps under the build tree (WINDWORN_RENDER_OUTPUT_DIR) for looking at the results.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "windworn/image_output.h"
#include "windworn/parametric.h"
#include "windworn/render_bench.h"
#include "windworn/renderer.h"

namespace windworn::testing {

/// A built-in model at `resolution`, built once per process.
inline const ModelBundle& builtinModel(const std::string& shape, int resolution) {
  static std::map<std::pair<std::string, int>, ModelBundle> cache;
  auto key = std::make_pair(shape, resolution);
  auto it = cache.find(key);
  if (it == cache.end()) {
    ParametricOptions o;
    o.shape = shape;
    o.resolution = resolution;
    it = cache.emplace(key, makeParametricModel(o)).first;
  }
  return it->second;
}

inline std::filesystem::path outputDir() {
  const std::filesystem::path dir = WINDWORN_RENDER_OUTPUT_DIR;
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes a frame as PNG under the test output directory (for inspection) and returns the path.
inline std::filesystem::path dumpFrame(const RenderResult& frame, const std::string& name) {
  const std::filesystem::path file = outputDir() / (name + ".png");
  writeFrame(file, frame, FrameFormat::kPng);
  return file;
}

}  // namespace windworn::testing
