// Scene files: the TOML form of a Scene (docs/scene.md). One table per stage, keys named after
// the struct fields of scene.h; a [render] table is accepted for the renderer.
#pragma once

#include <filesystem>

#include "windworn/scene.h"

namespace windworn {

/// Reads and validates a scene file. Unknown keys, wrong types, non-finite numbers and out-of-
/// range values throw InputError("FILE: field: problem"). Relative model paths are resolved
/// against the scene file's directory.
Scene readScene(const std::filesystem::path& file);

}  // namespace windworn
