// Frame files through OpenImageIO (PNG, or EXR with Z and N channels), written atomically
// (temporary sibling, then rename), their names, and contact sheets.
//
// File names (1-based, 4 digits, as render farms and ffmpeg expect):
//   step.NNNN.png     the frame of simulation step N (a state at step k writes step.000k.png;
//                     a model bundle, step 0, writes step.0000.png)
//   turntable.NNNN.png  N = 1..frames, the camera orbiting the up (+y) axis by 360/frames
//   contact_sheet.png   thumbnails of every frame a command wrote, in order
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "windworn/renderer.h"

namespace windworn {

enum class FrameFormat { kPng, kExr };

/// "png" | "exr"; InputError naming `origin` otherwise.
FrameFormat parseFrameFormat(const std::string& name, const std::string& origin);
std::string frameExtension(FrameFormat format);  // ".png" | ".exr"

/// "WxH" or "N" (square). InputError naming `origin` for 0, > 8192 or malformed sizes.
std::pair<int, int> parseFrameSize(const std::string& text, const std::string& origin);

/// "step.0007.png" for step 7.
std::string stepFrameName(int step, FrameFormat format = FrameFormat::kPng);
/// "turntable.0001.png" for index 1.
std::string turntableFrameName(int index, FrameFormat format = FrameFormat::kPng);

/// Creates `dir` (and missing parents) and checks that files can be created in it. InputError
/// "DIR: ..." when it exists as a file or is not writable.
void prepareOutputDirectory(const std::filesystem::path& dir);

/// Writes a frame atomically. PNG: 8-bit sRGB RGBA. EXR: RGBA half (linear when the frame was
/// rendered with RenderOutputs::linear, else the sRGB values decoded), plus Z (float, eye depth)
/// and N.X N.Y N.Z (half, world normals) when the frame carries them.
void writeFrame(const std::filesystem::path& file, const RenderResult& frame, FrameFormat format);

/// Writes frames on a background thread (PNG encoding overlaps the next frame's rendering), at
/// most `max_pending` queued; each file is written atomically as by writeFrame. An error of a
/// write is rethrown by the next write() or by finish().
class AsyncFrameWriter {
 public:
  explicit AsyncFrameWriter(size_t max_pending = 2);
  ~AsyncFrameWriter();  // waits; errors are dropped here (call finish() to see them)
  AsyncFrameWriter(const AsyncFrameWriter&) = delete;
  AsyncFrameWriter& operator=(const AsyncFrameWriter&) = delete;
  /// Queues a frame; `then`, when given, runs on the writer thread after the file is written
  /// (e.g. adding the frame to a contact sheet), in queue order.
  void write(const std::filesystem::path& file, RenderResult frame, FrameFormat format,
             std::function<void(const RenderResult&)> then = {});
  /// Waits until everything queued is on disk; rethrows the first error.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// A grid of thumbnails (OIIO ImageBufAlgo::resize + paste), columns = ceil(sqrt(count)).
class ContactSheet {
 public:
  explicit ContactSheet(int thumb_width = 200) : thumb_width_(thumb_width) {}
  void add(const RenderResult& frame);
  size_t size() const { return thumbs_.size(); }
  /// Writes the sheet as PNG, atomically. Nothing is written when no frame was added.
  void write(const std::filesystem::path& file, const std::vector<std::string>& labels = {}) const;

 private:
  int thumb_width_;
  int thumb_height_ = 0;
  std::vector<std::vector<uint8_t>> thumbs_;  // RGBA8 thumb_width_ x thumb_height_
};

/// Contact sheet from frame files already on disk (e.g. the step frames of `windworn run`);
/// `labels`, when given (one per frame), are written on the tiles where a font is found
/// (DejaVu Sans, or OpenImageIO's default).
void writeContactSheet(const std::vector<std::filesystem::path>& frames,
                       const std::filesystem::path& file, int thumb_width = 200,
                       const std::vector<std::string>& labels = {});

}  // namespace windworn
