// Scene files: the TOML form of a Scene (docs/scene.md). One table per stage, keys named after
// the struct fields of scene.h; a [render] table is accepted for the renderer.
#pragma once

#include <filesystem>
#include <string>

#include "windworn/scene.h"

namespace windworn {

/// Reads and validates a scene file. Unknown keys, wrong types, non-finite numbers and out-of-
/// range values throw InputError("FILE: field: problem"). Relative model paths are resolved
/// against the scene file's directory.
Scene readScene(const std::filesystem::path& file);

/// The same for scene text that is not (yet) a file, e.g. a sweep's resolved scene: errors
/// name `origin`; relative model paths are resolved against `base_dir`.
Scene parseScene(const std::string& text, const std::filesystem::path& origin,
                 const std::filesystem::path& base_dir);

}  // namespace windworn
