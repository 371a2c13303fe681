// The one error format of scene problems, shared by the TOML reader and the validation:
// InputError("FILE: field: problem").
#pragma once

#include <string>

#include "windworn/error.h"

namespace windworn {

/// Reports problems as "FILE: field: problem".
struct SceneReporter {
  std::string file;
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(file, field.empty() ? problem : field + ": " + problem);
  }
};

}  // namespace windworn
