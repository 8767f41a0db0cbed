#pragma once

// Running a piece of work in a child process, so that a crash, a hang or a
// sanitizer report there becomes an error of the caller instead of its end.
// For work that drives a library which is not robust against hostile
// input (HDF5 1.10 reading a damaged file: util/hdf5_check.h).

#include <functional>
#include <string>

namespace handtrack {

struct IsolatedResult {
  enum class Status {
    kOk,        // the work returned
    kFailed,    // it threw; message is what()
    kCrashed,   // a signal, a sanitizer report or an unexpected exit
    kTimedOut,  // killed after the time limit
  };
  Status status = Status::kOk;
  std::string message;  // kFailed: the exception's; else what happened
};

// Forks; the child runs `work` with stdout and stderr on /dev/null and the
// default handlers for SIGINT / SIGTERM / SIGHUP (the parent's clean-up
// handlers are the parent's), then leaves with _exit (no atexit handlers,
// no flushing of the parent's buffers); it is killed if the parent dies
// first. The parent waits at most
// `timeout_s` seconds (<= 0: no limit), then kills it. What the child
// changes in memory is lost: `work` can only check, not compute results.
// The child must not use locks another thread may hold at the fork (it
// runs on one thread): plain library calls and malloc are fine, TBB is not.
// Throws Error if the child cannot be started.
IsolatedResult RunIsolated(const std::function<void()>& work, double timeout_s);

}  // namespace handtrack
