#include "handtrack/util/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "handtrack/util/error.h"

namespace handtrack {

int NumThreads(int requested) {
  HT_CHECK(requested >= 0, "num_threads must be >= 0 (0 = all cores), got ",
           requested);
  // More threads than cores only oversubscribes (and TBB warns); results
  // never depend on the count, so clamp.
  const int cores = std::max(1, tbb::this_task_arena::max_concurrency());
  return requested > 0 ? std::min(requested, cores) : cores;
}

void ParallelFor(long begin, long end, int num_threads,
                 const std::function<void(long, int)>& fn, long grain) {
  if (end <= begin) return;
  const int threads = NumThreads(num_threads);
  if (threads == 1 || end - begin == 1) {
    for (long i = begin; i < end; ++i) fn(i, 0);
    return;
  }
  auto run = [&] {
    // Threads of an arena have distinct slot indices in [0, threads).
    tbb::parallel_for(tbb::blocked_range<long>(begin, end, std::max(1L, grain)),
                      [&](const tbb::blocked_range<long>& range) {
                        const int slot = std::clamp(
                            tbb::this_task_arena::current_thread_index(), 0,
                            threads - 1);
                        for (long i = range.begin(); i != range.end(); ++i) {
                          fn(i, slot);
                        }
                      });
  };
  // The calling arena already has the right size when all cores are asked
  // for; creating an arena per call costs tens of microseconds.
  if (threads == tbb::this_task_arena::max_concurrency()) {
    run();
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute(run);
}

}  // namespace handtrack
