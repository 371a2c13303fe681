// Argument values, flag and path checks, progress lines (see arguments.h).
#include "arguments.h"

#include <cmath>
#include <cstdio>
#include <iostream>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

std::array<double, 3> parseVector(const std::string& text, const std::string& flag) {
  std::array<double, 3> v{};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3)
    throw InputError(flag + ": expected X,Y,Z (three comma-separated numbers), got '" + text + "'");
  for (double c : v)
    if (!std::isfinite(c)) throw InputError(flag + ": components must be finite");
  if (std::hypot(v[0], v[1], v[2]) < 1e-12) throw InputError(flag + ": must be a non-zero vector");
  return v;
}

void rejectFlags(const CLI::App& command, const std::vector<std::string>& flags,
                 const std::string& problem) {
  for (const std::string& flag : flags)
    if (command.count(flag) > 0) throw InputError(flag, problem);
}

bool sameLocation(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec)) return true;
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) return false;
  return ca.lexically_normal() == cb.lexically_normal();
}

void progress(bool quiet, const std::string& line) {
  if (!quiet) std::cerr << line << std::endl;
}

}  // namespace windworn
