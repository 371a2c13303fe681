// windworn's small error vocabulary (after pbrt-v4 util/error.h): every failure a user can cause
// is an InputError naming the file and the problem (exit code 2); failures of the machinery are
// Error (exit code 1). Exceptions are caught only in main().
#pragma once

#include <stdexcept>
#include <string>

namespace windworn {

/// An internal failure (exit code 1): a library call failed, an invariant broke.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input or usage (exit code 2). `what()` is one line: "FILE: problem" when a file is known.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  InputError(const std::string& file, const std::string& problem)
      : std::runtime_error(file.empty() ? problem : file + ": " + problem) {}
};

/// Aborts with a message when an internal invariant does not hold (a bug, not bad input).
#define WINDWORN_CHECK(cond)                                                                     \
  do {                                                                                           \
    if (!(cond))                                                                                 \
      throw ::windworn::Error(std::string("internal check failed: ") + #cond + " (" + __FILE__ + \
                              ":" + std::to_string(__LINE__) + ")");                             \
  } while (0)

}  // namespace windworn
