#include "shader_sources.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "windworn/error.h"

namespace windworn::render_detail {

std::string shaderSource(const std::string& name) {
  if (const char* dir = std::getenv("WINDWORN_SHADER_DIR"); dir && *dir) {
    const std::filesystem::path file = std::filesystem::path(dir) / name;
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file.string() + ": cannot read shader (WINDWORN_SHADER_DIR)");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  for (const auto& [n, source] : embeddedShaders())
    if (n == name) return std::string(source);
  throw Error("no embedded shader named " + name);
}

}  // namespace windworn::render_detail
