#pragma once

// Reading an HDF5 file that may be damaged or hostile. HDF5 1.10 (Debian
// 12's) crashes, loops or allocates gigabytes on some damaged files inside
// its own structures (global heaps, object headers), before any value
// reaches our readers (docs/reliability.md, "Findings"). So every reader
// of a file a user gives first has the whole file read, through HDF5, in a
// child process (util/isolate.h): every object reachable from the root,
// every attribute, every dataset in bounded slabs. A crash or hang there
// is an error naming the file; only then does the reader open it.

#include <filesystem>

namespace handtrack {

// Throws Error (no path in the message: callers add theirs) if `path` is
// not an HDF5 file, if reading it all fails, or if HDF5 crashes or does
// not finish within the time limit there. Skipped when the environment
// variable HANDTRACK_HDF5_CHECK is "off" (files you trust; saves a read).
void CheckHdf5File(const std::filesystem::path& path);

// The time limit of CheckHdf5File in seconds; <= 0 (the default): 60 s
// plus 1 s per 5 MB of file.
void SetHdf5CheckTimeout(double seconds);

// The reading itself, in this process (what the child runs): throws Error
// naming the object that cannot be read. For tests.
void ReadWholeHdf5File(const std::filesystem::path& path);

}  // namespace handtrack
