// Kernel source lookup: embedded copies or, with WINDWORN_KERNEL_DIR, files on disk; and the
// resolution of #include "..." lines so each stage is one self-contained OpenCL C string.
#include "windworn/kernel_sources.h"

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <stdexcept>

namespace windworn {
namespace {

std::string rawSource(const std::string& name) {
  if (const char* dir = std::getenv("WINDWORN_KERNEL_DIR"); dir && *dir) {
    const std::string path = std::string(dir) + "/" + name;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("WINDWORN_KERNEL_DIR: cannot read " + path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  for (const EmbeddedSource& s : embeddedKernelSources())
    if (s.name == name) return std::string(s.source);
  throw std::runtime_error("no embedded kernel source named " + name);
}

void resolve(const std::string& name, std::set<std::string>& seen, std::string& out) {
  if (!seen.insert(name).second) return;
  std::istringstream in(rawSource(name));
  std::string line;
  int line_no = 0;
  out += "#line 1 \"" + name + "\"\n";
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, 8, "#include") == 0) {
      const auto open = line.find('"');
      const auto close = line.rfind('"');
      if (open != std::string::npos && close > open) {
        resolve(line.substr(open + 1, close - open - 1), seen, out);
        out += "#line " + std::to_string(line_no + 1) + " \"" + name + "\"\n";
        continue;
      }
    }
    out += line;
    out += '\n';
  }
}

}  // namespace

std::vector<std::string> kernelStageNames() {
  return {"erosion_height",   "write_erosion",  "lowpass",
          "add_erosion",      "update_normals", "update_curvature",
          "restrict_to_base", "smooth_base",    "prolong_from_base",
          "refresh_gutters",  "triad"};
}

std::string resolvedKernelSource(const std::string& name) {
  std::set<std::string> seen;
  std::string out;
  resolve(name, seen, out);
  return out;
}

}  // namespace windworn
