// The optional turntable video through ffmpeg (see turntable_video.h): found on the PATH, run on
// the turntable frames into a temporary sibling, renamed onto turntable.mp4.
#include "windworn/turntable_video.h"

#include <unistd.h>

#include <cstdlib>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "arguments.h"
#include "windworn/bundle.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

std::optional<fs::path> findOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) return candidate;
  }
  return std::nullopt;
}

}  // namespace

bool encodeTurntableVideo(const fs::path& dir, int frames, double fps) {
  if (frames <= 0) return false;
  const auto ffmpeg = findOnPath("ffmpeg");
  if (!ffmpeg) return false;
  const fs::path final_file = dir / "turntable.mp4";
  const fs::path tmp = temporarySibling(final_file);
  const std::string command = fmt::format(
      "{} -nostdin -y -loglevel error -framerate {} -i {} -frames:v {} -c:v libx264 -pix_fmt "
      "yuv420p -movflags +faststart -f mp4 {}",
      shellQuote(ffmpeg->string()), fps, shellQuote((dir / "turntable.%04d.png").string()), frames,
      shellQuote(tmp.string()));
  const int rc = std::system(command.c_str());
  std::error_code ec;
  if (rc != 0 || !fs::exists(tmp)) {
    fs::remove(tmp, ec);
    std::cerr << "windworn: warning: ffmpeg failed to encode " << final_file.string() << " (exit "
              << rc << "); frames are kept" << std::endl;
    return false;
  }
  fs::rename(tmp, final_file, ec);
  if (ec) {
    std::cerr << "windworn: warning: cannot move the encoded video onto " << final_file.string()
              << ": " << ec.message() << "; frames are kept" << std::endl;
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

}  // namespace windworn
