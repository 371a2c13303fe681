// parallelRows: a loop over image rows split across the hardware threads (the per-texel
// appearance maps of atlas_shading.cpp).
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace windworn::render_detail {

/// Runs body(y0, y1) over [0, rows) split across the hardware threads (rows are independent).
template <class Body>
void parallelRows(int rows, const Body& body) {
  const int workers = std::clamp(int(std::thread::hardware_concurrency()), 1, 16);
  if (workers == 1 || rows < 64) {
    body(0, rows);
    return;
  }
  std::vector<std::thread> pool;
  const int chunk = (rows + workers - 1) / workers;
  for (int w = 1; w < workers; ++w) {
    const int y0 = w * chunk, y1 = std::min(rows, y0 + chunk);
    if (y0 < y1) pool.emplace_back([&body, y0, y1] { body(y0, y1); });
  }
  body(0, std::min(rows, chunk));
  for (auto& t : pool) t.join();
}

}  // namespace windworn::render_detail
