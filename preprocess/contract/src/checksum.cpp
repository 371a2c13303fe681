// FNV-1a 64 checksums of bundle files and texts.
#include "windworn/checksum.h"

#include <fstream>
#include <vector>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {

std::string fileChecksum(const std::filesystem::path& file, uint64_t basis) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open");
  uint64_t hash = basis;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    hash = fnv1a64(std::string_view(buffer.data(), size_t(in.gcount())), hash);
  }
  return fmt::format("fnv1a64:{:016x}", hash);
}

std::string textChecksum(std::string_view text) {
  return fmt::format("fnv1a64:{:016x}", fnv1a64(text));
}

}  // namespace windworn
