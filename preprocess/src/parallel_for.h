// Parallel loops of the preprocess stages, both on TBB. Bodies must write disjoint outputs; the
// first exception a body throws is rethrown in the caller (TBB cancels the rest).
//   parallelFor(count, workers, body): body(k) for k in [0, count) on at most `workers` threads
//     (an arena of that size; 1 runs inline), one index at a time: the parametric producer and
//     the atlas stages, whose options carry a thread count.
//   detail::parallelFor(n, body, grain): body(i) for i in [0, n) in chunks of `grain` under
//     whatever tbb::global_control the caller set: the mesh stages.
#pragma once

#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace windworn {

template <class Body>
void parallelFor(int count, int workers, const Body& body) {
  if (workers <= 1 || count <= 1) {
    for (int k = 0; k < count; ++k) body(k);
    return;
  }
  tbb::task_arena arena(workers);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, count, 1),
        [&](const tbb::blocked_range<int>& r) {
          for (int k = r.begin(); k != r.end(); ++k) body(k);
        },
        tbb::simple_partitioner());
  });
}

namespace detail {

template <class Body>
void parallelFor(size_t n, const Body& body, size_t grain = 256) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, grain),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i != r.end(); ++i) body(i);
                    });
}

}  // namespace detail
}  // namespace windworn
