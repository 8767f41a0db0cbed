#pragma once

#include <functional>
#include <string>

namespace handtrack {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

// Logs to stderr with a level prefix. Library code logs sparingly; long
// algorithms report progress through callbacks instead (see ProgressFn).
void Log(LogLevel level, const std::string& message);
void SetMinLogLevel(LogLevel level);

// Progress callback: done out of total units of work.
using ProgressFn = std::function<void(long done, long total)>;

// A ProgressFn that prints "label: 42% (420/1000) 350.2/s, 2 s left" to
// stderr at most every `min_interval_s` seconds and once at the end.
ProgressFn MakeConsoleProgress(const std::string& label,
                               double min_interval_s = 1.0);

}  // namespace handtrack
