// Checksums of bundle files: FNV-1a 64 (http://www.isthe.com/chongo/tech/comp/fnv/), written as
// "fnv1a64:<16 lowercase hex digits>", reproducible with any standard FNV-1a 64 tool.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace windworn {

inline constexpr uint64_t kFnv1a64OffsetBasis = 14695981039346656037ull;
inline constexpr uint64_t kFnv1a64Prime = 1099511628211ull;
/// The offset basis of bundle format version 1, a digit short of the standard one. Read only.
inline constexpr uint64_t kLegacyFnvOffsetBasis = 1469598103934665603ull;

/// FNV-1a 64 of `bytes`, continuing from `hash`.
constexpr uint64_t fnv1a64(std::string_view bytes, uint64_t hash = kFnv1a64OffsetBasis) {
  for (const char c : bytes) {
    hash ^= uint8_t(c);
    hash *= kFnv1a64Prime;
  }
  return hash;
}

/// "fnv1a64:<hex>" of a file's bytes (with `basis`: the legacy one for format version 1).
std::string fileChecksum(const std::filesystem::path& file, uint64_t basis = kFnv1a64OffsetBasis);

/// "fnv1a64:<hex>" of a string.
std::string textChecksum(std::string_view text);

}  // namespace windworn
