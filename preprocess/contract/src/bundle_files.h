// The non-image files of a bundle: the seam table (seams.bin) and the base mesh (base.obj).
// Internal to the contract library.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "windworn/bundle.h"

namespace windworn::detail {

/// seams.bin: "WWSEAM1\0", uint64 count, then per entry uint32 dst, uint32 src[4], float32
/// weight[4]; little-endian on every host.
void writeSeams(const std::filesystem::path& file, const std::vector<SeamEntry>& seams);
std::vector<SeamEntry> readSeams(const std::filesystem::path& file, size_t texels);

/// base.obj: positions, atlas uvs and normals indexed per corner (`f p/t/n`).
void writeObj(const std::filesystem::path& file, const BaseMesh& mesh);
BaseMesh readObj(const std::filesystem::path& file);

/// Writes `text` to `file` (inside a temporary bundle directory); Error when it fails.
void writeText(const std::filesystem::path& file, const std::string& text);

}  // namespace windworn::detail
