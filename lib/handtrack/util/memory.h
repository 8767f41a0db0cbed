#pragma once

#include <cstdint>
#include <string>

namespace handtrack {

// Peak resident set size of this process so far, in bytes (getrusage);
// training tools report it so memory needs are known before a large run.
int64_t PeakResidentBytes();
// Current resident set size in bytes (/proc/self/statm), 0 if unknown.
int64_t CurrentResidentBytes();

// "12.3 MB"-style text (decimal units).
std::string FormatBytes(double bytes);

}  // namespace handtrack
