// Frame ranges and shards (see frame_range.h).
#include "windworn/frame_range.h"

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {

std::vector<int> FrameRange::frames() const {
  std::vector<int> out;
  for (int f = first; f <= last; f += step) out.push_back(f);
  return out;
}

std::string FrameRange::toString() const {
  if (first == last) return fmt::format("{}", first);
  return step == 1 ? fmt::format("{}-{}", first, last) : fmt::format("{}-{}:{}", first, last, step);
}

namespace {

/// sscanf with a trailing-character probe: true when `format` consumed all of `text`.
template <class... Ints>
bool scanAll(const std::string& text, const char* format, int expected, Ints*... values) {
  char tail = 0;
  return std::sscanf(text.c_str(), format, values..., &tail) == expected;
}

}  // namespace

FrameRange parseFrameRange(const std::string& text, const std::string& flag) {
  FrameRange r;
  const bool ok = scanAll(text, "%d-%d:%d%c", 3, &r.first, &r.last, &r.step) ||
                  (r.step = 1, scanAll(text, "%d-%d%c", 2, &r.first, &r.last)) ||
                  (scanAll(text, "%d%c", 1, &r.first) && (r.last = r.first, true));
  // sscanf's %d skips blanks and takes signs; the convention has neither.
  if (!ok || text.find_first_not_of("0123456789-:") != std::string::npos)
    throw InputError(flag, fmt::format("expected A-B[:STEP] (1-based, inclusive), got '{}'", text));
  if (r.first < 1 || r.last < r.first || r.step < 1)
    throw InputError(flag, fmt::format("'{}': need 1 <= A <= B and STEP >= 1", text));
  return r;
}

void checkFrameRange(const FrameRange& range, int first, int last, const std::string& what,
                     const std::string& flag) {
  if (last < first)
    throw InputError(flag, fmt::format("{}: there are no {}", range.toString(), what));
  if (range.first < first || range.last > last)
    throw InputError(flag,
                     fmt::format("{} outside the {} {}-{}", range.toString(), what, first, last));
}

std::vector<FrameRange> splitFrames(int count, int tasks) {
  std::vector<FrameRange> out;
  if (count < 1 || tasks < 1) return out;
  const int n = std::min(count, tasks);
  int first = 1;
  for (int i = 0; i < n; ++i) {
    const int size = count / n + (i < count % n ? 1 : 0);
    out.push_back({first, first + size - 1, 1});
    first += size;
  }
  return out;
}

Shard parseShard(const std::string& text, const std::string& flag) {
  Shard s;
  if (!scanAll(text, "%d/%d%c", 2, &s.index, &s.count) ||
      text.find_first_not_of("0123456789/") != std::string::npos)
    throw InputError(flag, fmt::format("expected I/N (0 <= I < N), got '{}'", text));
  if (s.count < 1 || s.index < 0 || s.index >= s.count)
    throw InputError(flag, fmt::format("'{}': need 0 <= I < N", text));
  return s;
}

}  // namespace windworn
