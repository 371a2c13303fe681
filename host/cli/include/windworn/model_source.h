// The model a scene or command names: "builtin:NAME" (the parametric producer), a model or
// state bundle directory, or a mesh file (the mesh pipeline).
#pragma once

#include <string>

#include "windworn/bundle.h"
#include "windworn/scene.h"

namespace windworn {

/// The model of `source`; a mesh file is preprocessed at `resolution` with `mesh`'s settings
/// over the pipeline's defaults. InputError when the source does not exist.
ModelBundle loadModelSource(const std::string& source, int resolution, const MeshSpec& mesh = {});

}  // namespace windworn
