// Models from source strings (see model_source.h).
#include "windworn/model_source.h"

#include <filesystem>

#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/parametric.h"

namespace windworn {
namespace fs = std::filesystem;

ModelBundle loadModelSource(const std::string& source, int resolution, const MeshSpec& mesh) {
  if (source.rfind("builtin:", 0) == 0) {
    ParametricOptions options;
    options.shape = source.substr(8);
    options.resolution = resolution;
    return makeParametricModel(options);
  }
  const fs::path path(source);
  if (fs::is_directory(path)) return readModelBundle(path);
  if (!fs::exists(path)) throw InputError(source, "no such file or bundle");
  MeshPreprocessOptions options;
  options.resolution = resolution;
  applyMeshSpec(mesh, options);
  return preprocessMesh(path, options);
}

}  // namespace windworn
