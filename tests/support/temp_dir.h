// Temporary directories and CLI runs for the tests: one place instead of a copy per test file.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace windworn::test {

/// An empty directory under the system temp dir, named after `name`, this process and a counter
/// (so parallel ctest runs and repeated fixtures never share one). Removed on destruction unless
/// WINDWORN_KEEP_TEST_DIRS is set, so a failing test's files can be inspected.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    static std::atomic<int> counter{0};
    path_ =
        std::filesystem::temp_directory_path() /
        ("windworn-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    if (!std::getenv("WINDWORN_KEEP_TEST_DIRS")) {
      std::error_code ec;
      std::filesystem::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& child) const { return path_ / child; }
  operator const std::filesystem::path&() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Runs a shell command; returns its exit status (-1 when it did not exit normally).
inline int runShell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

#ifdef WINDWORN_EXE
/// Runs `windworn ARGS` with stdout and stderr in `log`; returns the exit status.
inline int runWindworn(const std::string& args, const std::filesystem::path& log) {
  return runShell(std::string(WINDWORN_EXE) + " " + args + " > '" + log.string() + "' 2>&1");
}
#endif

}  // namespace windworn::test
