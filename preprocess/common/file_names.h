// File-name helpers shared by the stages that read and write files (mesh readers, export).
#pragma once

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace windworn {

/// The file's extension in lower case, with its dot (".obj"); empty when it has none.
inline std::string lowerExtension(const std::filesystem::path& file) {
  std::string e = file.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(tolower(c)); });
  return e;
}

}  // namespace windworn
