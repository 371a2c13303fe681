// Atomic files and directories: temporary siblings, exchange-rename commits, and the clean-up of
// temporaries left by killed runs.
#include "windworn/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>  // renameat2 (glibc >= 2.28)
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

fs::path finalName(const fs::path& final_path) {
  fs::path name = final_path.filename();
  if (name.empty()) name = final_path.parent_path().filename();
  return name;
}

fs::path parentOf(const fs::path& path) {
  fs::path p = path.filename().empty() ? path.parent_path().parent_path() : path.parent_path();
  return p.empty() ? fs::path(".") : p;
}

/// True when `pid` names a live process (or one we may not signal: assume alive).
bool processAlive(long pid) {
  if (pid <= 0) return false;
  if (::kill(pid_t(pid), 0) == 0) return true;
  return errno != ESRCH;
}

}  // namespace

fs::path temporarySibling(const fs::path& final_path) {
  static std::atomic<unsigned> counter{0};
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return parentOf(final_path) / fmt::format(".{}.tmp-{}-{}-{}", finalName(final_path).string(),
                                            getpid(), counter++, now % 1000000);
}

int removeStaleTemporaries(const fs::path& final_path) {
  const std::string prefix = fmt::format(".{}.tmp-", finalName(final_path).string());
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(parentOf(final_path), ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // PID-COUNTER-TIME
    char* stop = nullptr;
    const long pid = std::strtol(rest.c_str(), &stop, 10);
    if (stop == rest.c_str() || *stop != '-' || processAlive(pid)) continue;
    std::error_code rm;
    fs::remove_all(it->path(), rm);
    if (!rm) ++removed;
  }
  return removed;
}

void writeFileAtomic(const fs::path& file, const std::string& text) {
  const fs::path parent = parentOf(file);
  if (!fs::is_directory(parent)) throw InputError(file.string(), "directory does not exist");
  removeStaleTemporaries(file);
  const fs::path tmp = temporarySibling(file);
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(file.string(), "cannot write (permission denied?)");
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(file.string(), "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(file.string(), "cannot write: " + ec.message());
  }
}

void commitDirectory(const fs::path& tmp, const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir)) {
    fs::rename(tmp, dir, ec);
    if (ec) throw InputError(dir.string(), "cannot write output: " + ec.message());
    return;
  }
  // One step: the new bundle takes the final name and the old one takes the temporary's.
  if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(tmp, ec);
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP)
    throw InputError(dir.string(),
                     std::string("cannot replace existing output: ") + std::strerror(errno));
  // No exchange on this file system: move the old bundle aside, then the new one in.
  const fs::path old = temporarySibling(dir);
  fs::rename(dir, old, ec);
  if (ec) throw InputError(dir.string(), "cannot replace existing output: " + ec.message());
  fs::rename(tmp, dir, ec);
  if (ec) {
    fs::rename(old, dir);
    throw InputError(dir.string(), "cannot write output: " + ec.message());
  }
  fs::remove_all(old, ec);
}

}  // namespace windworn
