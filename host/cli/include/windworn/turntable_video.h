// The optional turntable video: DIR/turntable.NNNN.png encoded into DIR/turntable.mp4 by ffmpeg
// when it is on the PATH.
#pragma once

#include <filesystem>

namespace windworn {

/// Encodes DIR/turntable.%04d.png into DIR/turntable.mp4 with ffmpeg when it is on the PATH.
/// Returns false (and does nothing) without ffmpeg; a failing ffmpeg, or a turntable.mp4 that
/// cannot be put in place, prints a one-line warning on stderr (naming the file and the reason)
/// and returns false. Never leaves a partial turntable.mp4.
bool encodeTurntableVideo(const std::filesystem::path& dir, int frames, double fps = 24.0);

}  // namespace windworn
