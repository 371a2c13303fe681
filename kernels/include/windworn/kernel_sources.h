// The OpenCL C sources of kernels/, embedded at build time (cmake/embed_kernels.cmake), and the
// development switch that loads them from disk instead: set WINDWORN_KERNEL_DIR to a directory
// holding the .cl/.h files (e.g. the source tree's kernels/) to edit kernels without rebuilding.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace windworn {

struct EmbeddedSource {
  std::string_view name;    // file name, e.g. "lowpass.cl"
  std::string_view source;  // file contents
};

/// All embedded files (kernels, common.cl, windworn_shared.h), in CMake's order.
const std::vector<EmbeddedSource>& embeddedKernelSources();

/// The names of the stage files that hold one kernel each (entry point = file stem).
std::vector<std::string> kernelStageNames();

/// The source of `name` with its `#include "..."` lines resolved (each file once), from
/// WINDWORN_KERNEL_DIR when set, else from the embedded copies. Throws std::runtime_error when a
/// file is missing.
std::string resolvedKernelSource(const std::string& name);

}  // namespace windworn
