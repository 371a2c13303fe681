// The parallel loop of every preprocess stage, on TBB. Bodies must write disjoint outputs, so
// results do not depend on the schedule; the first exception a body throws is rethrown in the
// caller (TBB cancels the rest).
#pragma once

#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace windworn {

/// body(i) for every i in [0, count), in chunks of about `grain` indices. `workers` > 1 runs on
/// an arena of that many threads, 1 runs inline in index order, 0 uses the threads TBB allows
/// (the mesh pipeline limits them with tbb::global_control from --threads).
template <class Index, class Body>
void parallelFor(Index count, const Body& body, size_t grain = 1, int workers = 0) {
  if (workers == 1 || count <= 1) {
    for (Index i = 0; i < count; ++i) body(i);
    return;
  }
  auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<Index>(0, count, grain),
                      [&](const tbb::blocked_range<Index>& r) {
                        for (Index i = r.begin(); i != r.end(); ++i) body(i);
                      });
  };
  if (workers > 1) {
    tbb::task_arena arena(workers);
    arena.execute(run);
  } else {
    run();
  }
}

}  // namespace windworn
