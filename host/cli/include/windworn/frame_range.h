// How work is split for schedulers and render farms (docs/cluster.md): frame ranges in the
// render-farm convention (A-B[:STEP], 1-based, inclusive) and shards (I/N, run k goes to
// shard k mod N).
#pragma once

#include <string>
#include <vector>

namespace windworn {

/// Frames first, first+step, ... up to last (1-based, inclusive).
struct FrameRange {
  int first = 1;
  int last = 1;
  int step = 1;
  bool contains(int frame) const {
    return frame >= first && frame <= last && (frame - first) % step == 0;
  }
  std::vector<int> frames() const;
  std::string toString() const;  // "A-B", "A-B:STEP" or "A" (one frame)
};

/// "A-B", "A-B:STEP" or "A" (one frame), A <= B, all >= 1. InputError naming `flag` otherwise.
FrameRange parseFrameRange(const std::string& text, const std::string& flag);

/// InputError naming `flag` when `range` reaches outside the frames first..last a run makes
/// (`what` names them, e.g. "turntable frames").
void checkFrameRange(const FrameRange& range, int first, int last, const std::string& what,
                     const std::string& flag);

/// `count` frames split into at most `tasks` contiguous ranges of nearly equal size, in order.
std::vector<FrameRange> splitFrames(int count, int tasks);

/// Shard `index` of `count` (0-based: the Slurm array task id), run k belongs to it when
/// k mod count == index.
struct Shard {
  int index = 0;
  int count = 1;
  bool owns(int run) const { return run % count == index; }
};

/// "I/N" with 0 <= I < N. InputError naming `flag` otherwise.
Shard parseShard(const std::string& text, const std::string& flag);

}  // namespace windworn
