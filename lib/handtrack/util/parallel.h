#pragma once

#include <functional>

namespace handtrack {

// Number of worker threads ParallelFor uses for `requested` (0 = all cores).
int NumThreads(int requested);

// Runs fn(i, thread_index) for i in [begin, end) on up to `num_threads`
// threads (0 = all cores). thread_index is in [0, NumThreads(num_threads))
// and is stable within one call, so callers can index per-thread scratch
// buffers with it. Work is split into contiguous chunks of at least `grain`
// items. Results must not depend on which thread ran an item.
void ParallelFor(long begin, long end, int num_threads,
                 const std::function<void(long i, int thread_index)>& fn,
                 long grain = 1);

}  // namespace handtrack
