// The turntable video without a real encoder: a stand-in `ffmpeg` on the PATH writes its output
// file, so the search on the PATH, the temporary file and the final rename are exercised.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "temp_dir.h"
#include "windworn/turntable_video.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

/// Puts `dir` first on the PATH for the lifetime of the object.
class PathPrefix {
 public:
  explicit PathPrefix(const fs::path& dir) {
    const char* path = std::getenv("PATH");
    saved_ = path ? path : "";
    setenv("PATH", (dir.string() + ":" + saved_).c_str(), 1);
  }
  ~PathPrefix() { setenv("PATH", saved_.c_str(), 1); }

 private:
  std::string saved_;
};

/// A stand-in ffmpeg that writes "video" into its last argument.
void installFakeFfmpeg(const fs::path& bin) {
  fs::create_directories(bin);
  const fs::path script = bin / "ffmpeg";
  std::ofstream(script) << "#!/bin/sh\nfor a in \"$@\"; do last=\"$a\"; done\necho video > "
                           "\"$last\"\n";
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
}

TEST(TurntableVideo, EncodedVideoIsMovedIntoPlace) {
  const test::TempDir tmp("video");
  installFakeFfmpeg(tmp / "bin");
  const PathPrefix path(tmp / "bin");
  EXPECT_TRUE(encodeTurntableVideo(tmp.path(), 4));
  EXPECT_TRUE(fs::is_regular_file(tmp / "turntable.mp4"));
}

TEST(TurntableVideo, FailedRenameNamesTheFileAndTheReason) {
  const test::TempDir tmp("video-rename");
  installFakeFfmpeg(tmp / "bin");
  const PathPrefix path(tmp / "bin");
  // A non-empty directory where the video goes: the rename fails with EISDIR / ENOTEMPTY.
  fs::create_directories(tmp / "turntable.mp4" / "occupied");
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(encodeTurntableVideo(tmp.path(), 4));
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find((tmp / "turntable.mp4").string()), std::string::npos) << err;
  EXPECT_NE(err.find(std::error_code(EISDIR, std::generic_category()).message()), std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  // Nothing is left behind but the frames' directory contents.
  for (const auto& e : fs::directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace windworn
