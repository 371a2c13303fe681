// WINDWORN_RENDER_PROFILE=1: milliseconds per phase of setDisplacement and render on stderr,
// each reading after glFinish, measured from the previous reading of the same timer.
#pragma once

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "gl_api.h"

namespace windworn::render_detail {

class PhaseTimer {
 public:
  explicit PhaseTimer(const char* prefix) : prefix_(prefix) {}
  void operator()(const gl::Api& gl, const char* what) {
    static const bool enabled = std::getenv("WINDWORN_RENDER_PROFILE") != nullptr;
    if (!enabled) return;
    gl.Finish();
    const auto now = std::chrono::steady_clock::now();
    std::fprintf(stderr, "%s%s %.1f ms\n", prefix_, what,
                 std::chrono::duration<double, std::milli>(now - last_).count());
    last_ = now;
  }

 private:
  const char* prefix_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace windworn::render_detail
